#pragma once
// raycast_q15's march of one ray (private to the kernel; see raycast_q15.hpp): the state of a
// resumable march, one step of it (advance), and the hint window around a depth.
#include <algorithm>
#include <cmath>

#include <Eigen/Core>

#include "pipeline/config.hpp"
#include "pipeline/fixed/brick_grid.hpp"
#include "pipeline/volume.hpp"
#include "raycast_q15_volume.hpp"

namespace sf::pipe::raycast_q15_detail {

struct Ray {
  Eigen::Vector3f g0;      // origin in grid units
  Eigen::Vector3f dg;      // grid units per metre along the ray
  Eigen::Vector3f inv_dg;  // metres per grid unit
};

// t (metres) where the ray leaves the block of 2^kShift voxels holding cell c, a little past
// its boundary.
template <int kShift>
inline float block_exit(const Ray& ray, const Cell& c, float nudge) {
  constexpr int kB = 1 << kShift;
  const int bx = (c.x >> kShift) * kB, by = (c.y >> kShift) * kB, bz = (c.z >> kShift) * kB;
  const float ex = static_cast<float>(ray.dg.x() > 0.0f ? bx + kB : bx);
  const float ey = static_cast<float>(ray.dg.y() > 0.0f ? by + kB : by);
  const float ez = static_cast<float>(ray.dg.z() > 0.0f ? bz + kB : bz);
  const float tx = (ex - ray.g0.x()) * ray.inv_dg.x();
  const float ty = (ey - ray.g0.y()) * ray.inv_dg.y();
  const float tz = (ez - ray.g0.z()) * ray.inv_dg.z();
  return std::min(tx, std::min(ty, tz)) + nudge;
}

struct MarchParams {
  float far_step, near_step, nudge;
};

// The steps of raycast()'s march: the far step a fraction of the truncation, the near step half
// a voxel, and the nudge past a block's exit a thousandth of a voxel.
inline MarchParams march_params(const TsdfVolume& volume, const RaycastConfig& config) {
  const float voxel = volume.voxel_size().minCoeff();
  return {volume.truncation() * config.step_fraction_of_truncation, 0.5f * voxel, 1e-3f * voxel};
}

// One ray's march, resumable: raycast()'s loop with brick skips and lazy weight checks, one
// iteration per advance(), so that several rays can be interleaved (each step waits on its own
// sample's loads; independent rays overlap those waits).
struct March {
  enum State { kRunning, kHit, kMiss };
  Ray ray;
  Eigen::Vector3f dir;
  int u = 0, v = 0;
  float t = 0, t_max = 0, t_previous = 0, t_hit = 0;
  int previous = 0;
  bool have_previous = false;
  bool previous_checked = false;  // negative samples are checked when taken, positive ones when needed
  std::size_t previous_base = 0;  // the previous sample's cell (Cell::base), for its weight check
  State state = kMiss;
};

inline void restart(March& m, float t_min, float t_max) {
  m.t = t_min;
  m.t_max = t_max;
  m.have_previous = false;
  m.previous_checked = false;
  m.previous = 0;
  m.state = March::kRunning;
}

// A hinted window around depth d (metres) reaches, on both sides, the depth noise of a
// structured-light sensor (about 3 sigma of the Kinect model, 0.0057 d^2) between the live frame
// and the fused model. Behind d it also spans two voxels, room for the march's step past the
// crossing (a fused surface behind the measured one is found by marching through positive
// samples, whose steps shrink to half a voxel near it). In front it needs only room for one
// positive sample before the crossing: a voxel and a quarter of the truncation (with none of the
// truncation, tracking was measurably worse). The window is [d - (front + noise), d + (back + noise)]:
// window_front_base and window_back_base hold the parts that do not depend on d.
inline float window_front_base(float truncation, float voxel) { return 0.25f * truncation + voxel; }
inline float window_back_base(float voxel) { return 2.0f * voxel; }
template <class F>  // float, or a vector of floats
F window_noise(F d) {
  return 0.006f * d * d;
}

// One step of the march; raycast_q15_lanes.hpp's step_lanes is the same for a vector of rays.
// kVector: samples through Volume::sample_vector (the x86 SIMD paths), else Volume::sample.
template <bool kVector>
inline void advance(const Volume& vol, const MarchParams& mp, March& m) {
  constexpr float kInvRaw = 1.0f / static_cast<float>(Voxel::kMaxRaw);
  if (!(m.t < m.t_max)) {
    m.state = March::kMiss;
    return;
  }
  const Eigen::Vector3f g = m.ray.g0 + m.t * m.ray.dg;
  Cell c;
  if (!vol.cell(g, c)) {
    m.have_previous = false;
    m.t += mp.far_step;
    return;
  }
  if (vol.skippable(c)) {
    if (m.have_previous && m.previous < 0) {  // a valid positive sample comes next in raycast()
      m.state = March::kMiss;
      return;
    }
    m.have_previous = false;
    const float exit = vol.super_skippable(c)
                           ? block_exit<BrickGrid::kShift + BrickGrid::kSuperShift>(m.ray, c, mp.nudge)
                           : block_exit<BrickGrid::kShift>(m.ray, c, mp.nudge);
    m.t = std::max(exit, m.t + mp.nudge);
    return;
  }
  const int f = kVector ? vol.sample_vector(c) : vol.sample(c);
  if (f <= 0) {
    if (!vol.observed(c)) {
      m.have_previous = false;
      m.t += mp.far_step;
      return;
    }
    if (m.have_previous && m.previous > 0 && (m.previous_checked || vol.observed_at(m.previous_base))) {
      m.t_hit = m.t - (m.t - m.t_previous) * static_cast<float>(f) / static_cast<float>(f - m.previous);
      m.state = March::kHit;
      return;
    }
    m.previous_checked = true;
  } else {
    if (m.have_previous && m.previous < 0) {
      if (vol.observed(c)) {  // left a surface from behind
        m.state = March::kMiss;
        return;
      }
      m.have_previous = false;
      m.t += mp.far_step;
      return;
    }
    m.previous_checked = false;
  }
  m.previous = f;
  m.previous_base = c.base;
  m.have_previous = true;
  m.t_previous = m.t;
  m.t += std::max(mp.near_step, static_cast<float>(std::abs(f)) * kInvRaw * mp.far_step);
}

}  // namespace sf::pipe::raycast_q15_detail
