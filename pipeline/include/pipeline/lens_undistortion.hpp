#pragma once
// LensUndistortion is defined in preprocess.cpp, beside the stage functions it runs.
#include <cstddef>
#include <cstdint>
#include <string>

#include "pipeline/kernels/undistort_shared.hpp"
#include "pipeline/types/image.hpp"
#include "pipeline/types/intrinsics.hpp"

namespace sf::pipe {

// The undistortion step both preprocessors start with: a source-pixel map of the lens and the
// frame it makes, both the input size, or empty when there is nothing to undo.
class LensUndistortion {
 public:
  // At init time (allocates). Builds the map when enabled and the lens is distorted, else
  // clears it. False, with a one-line reason, when the lens is not width x height or not valid.
  [[nodiscard]] bool set_lens(bool enabled, const Intrinsics& lens, int width, int height, std::string* error);
  void clear();
  bool active() const { return map_.size() > 0; }
  // input_mm undistorted into this object's frame when active, else input_mm itself. Never
  // allocates; false only when input_mm is not the lens' size.
  [[nodiscard]] bool apply(DepthView& input_mm);
  // The map and the buffer apply() writes, for an engine's own undistortion kernel
  // (undistort_depth_u16): the map is build_undistort_map's at the lens' size.
  ImageView<const SourcePixel> map() const { return map_.view(); }
  ImageView<std::uint16_t> output() { return undistorted_.view(); }
  std::size_t memory_bytes() const;

 private:
  Image<SourcePixel> map_;
  Image<std::uint16_t> undistorted_;
};

}  // namespace sf::pipe
