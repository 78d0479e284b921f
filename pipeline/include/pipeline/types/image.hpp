#pragma once
// Plain image types shared by hal/ and pipeline/. An Image owns its pixels and is sized once,
// at init(); an ImageView borrows them. Nothing here allocates after allocate().
#include <algorithm>
#include <cassert>
#include <cstddef>
#include <cstdint>
#include <type_traits>
#include <vector>

namespace sf::pipe {

template <typename T>
struct ImageView {
  T* data = nullptr;
  int width = 0;
  int height = 0;
  int stride = 0;  // elements between the starts of two rows

  T& at(int x, int y) const {
    assert(x >= 0 && x < width && y >= 0 && y < height);
    return data[static_cast<std::ptrdiff_t>(y) * stride + x];
  }
  T* row(int y) const { return data + static_cast<std::ptrdiff_t>(y) * stride; }
  bool empty() const { return data == nullptr || width == 0 || height == 0; }
  // A writable view is also a read-only one.
  operator ImageView<const T>() const requires(!std::is_const_v<T>) { return {data, width, height, stride}; }
};

// The default pixel: T{}, or T::Zero() for Eigen vectors, whose T{} leaves them uninitialised.
template <typename T>
T zero_pixel() {
  if constexpr (requires { T::Zero(); }) {
    return T::Zero();
  } else {
    return T{};
  }
}

template <typename T>
class Image {
 public:
  Image() = default;
  Image(int width, int height, T fill = zero_pixel<T>()) { allocate(width, height, fill); }

  // The only call that allocates. Call it from init(), never per frame.
  void allocate(int width, int height, T fill = zero_pixel<T>()) {
    width_ = width;
    height_ = height;
    pixels_.assign(static_cast<std::size_t>(width) * static_cast<std::size_t>(height), fill);
  }
  void fill(T value) { std::fill(pixels_.begin(), pixels_.end(), value); }

  int width() const { return width_; }
  int height() const { return height_; }
  std::size_t size() const { return pixels_.size(); }
  T* data() { return pixels_.data(); }
  const T* data() const { return pixels_.data(); }

  T& at(int x, int y) { return pixels_[index(x, y)]; }
  const T& at(int x, int y) const { return pixels_[index(x, y)]; }

  ImageView<T> view() { return {pixels_.data(), width_, height_, width_}; }
  ImageView<const T> view() const { return {pixels_.data(), width_, height_, width_}; }

 private:
  std::size_t index(int x, int y) const {
    assert(x >= 0 && x < width_ && y >= 0 && y < height_);
    return static_cast<std::size_t>(y) * static_cast<std::size_t>(width_) + static_cast<std::size_t>(x);
  }
  std::vector<T> pixels_;
  int width_ = 0;
  int height_ = 0;
};

// One colour pixel, 8 bits a channel.
struct Rgb8 {
  std::uint8_t r = 0, g = 0, b = 0;
  bool operator==(const Rgb8&) const = default;
};
using ColorImage = Image<Rgb8>;

// Depth in millimetres; 0 means no measurement.
using DepthView = ImageView<const std::uint16_t>;
using DepthImage = Image<std::uint16_t>;

}  // namespace sf::pipe
