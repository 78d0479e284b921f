#pragma once
// The TSDF volume: passive data. Voxel (i,j,k) has its centre at ((i,j,k) + 0.5) * voxel_size in
// the volume frame, whose origin is the volume's corner. Storage is structure-of-arrays:
// int16 TSDF (scaled so that +-32767 is +-truncation) and a uint8 weight, 3 bytes a voxel.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "pipeline/config.hpp"

namespace sf::pipe {

struct Voxel {
  static constexpr int kMaxRaw = 32767;
  // tsdf is the signed distance divided by the truncation, in [-1, 1]. Rounds and clamps.
  static std::int16_t from_tsdf(float tsdf) {
    const float scaled = std::nearbyint(tsdf * static_cast<float>(kMaxRaw));
    const float clamped = scaled > kMaxRaw ? kMaxRaw : (scaled < -kMaxRaw ? -kMaxRaw : scaled);
    return static_cast<std::int16_t>(clamped);
  }
  static float to_tsdf(std::int16_t raw) { return static_cast<float>(raw) / static_cast<float>(kMaxRaw); }
};

class TsdfVolume {
 public:
  // Allocates; call once, from init().
  void init(const VolumeConfig& config);
  // Empties the model without reallocating: every voxel unobserved, TSDF +1.
  void reset();

  const VolumeConfig& config() const { return config_; }
  const Eigen::Vector3i& resolution() const { return config_.resolution; }
  const Eigen::Vector3f& voxel_size() const { return voxel_size_; }
  float truncation() const { return config_.truncation_m; }
  std::size_t voxel_count() const { return sdf_.size(); }
  std::size_t bytes() const { return sdf_.size() * sizeof(std::int16_t) + weight_.size(); }

  std::size_t index(int x, int y, int z) const {
    return (static_cast<std::size_t>(z) * static_cast<std::size_t>(config_.resolution.y()) +
            static_cast<std::size_t>(y)) *
               static_cast<std::size_t>(config_.resolution.x()) +
           static_cast<std::size_t>(x);
  }
  bool contains(int x, int y, int z) const {
    return x >= 0 && y >= 0 && z >= 0 && x < config_.resolution.x() && y < config_.resolution.y() &&
           z < config_.resolution.z();
  }

  std::int16_t& sdf_raw(int x, int y, int z) { return sdf_[index(x, y, z)]; }
  std::int16_t sdf_raw(int x, int y, int z) const { return sdf_[index(x, y, z)]; }
  std::uint8_t& weight(int x, int y, int z) { return weight_[index(x, y, z)]; }
  std::uint8_t weight(int x, int y, int z) const { return weight_[index(x, y, z)]; }
  float tsdf(int x, int y, int z) const { return Voxel::to_tsdf(sdf_raw(x, y, z)); }

  Eigen::Vector3f voxel_center(int x, int y, int z) const {
    return (Eigen::Vector3f(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z)) +
            Eigen::Vector3f::Constant(0.5f))
        .cwiseProduct(voxel_size_);
  }

  // Trilinear TSDF at a point of the volume frame. False where the 8 neighbours are not all
  // inside and observed (weight > 0).
  bool interpolate(const Eigen::Vector3f& p_volume, float& tsdf_out) const;

  std::int16_t* sdf_data() { return sdf_.data(); }
  std::uint8_t* weight_data() { return weight_.data(); }
  const std::int16_t* sdf_data() const { return sdf_.data(); }
  const std::uint8_t* weight_data() const { return weight_.data(); }

 private:
  VolumeConfig config_;
  Eigen::Vector3f voxel_size_ = Eigen::Vector3f::Zero();
  std::vector<std::int16_t> sdf_;
  std::vector<std::uint8_t> weight_;
};

}  // namespace sf::pipe
