// Fuzzes the TOML pipeline config (sf::fw::parse_config). Invariants:
// - failure: the error is one line starting with the source name, and the config is untouched;
// - success: no error, and the config written back out as TOML parses again to the same values
//   (so a loaded config always passes its own range and consistency rules).
#include <algorithm>
#include <charconv>
#include <cstddef>
#include <cstdint>
#include <string>
#include <type_traits>

#include "firmware/config.hpp"
#include "fuzz_common.hpp"

namespace {

using sf::pipe::PipelineConfig;

constexpr const char* kSource = "fuzz.toml";

// Shortest text that reads back as the same float: a value loaded from exactly a range bound
// (0.0001) then writes as that bound again, not as 9.99999975e-05, which would be out of range.
std::string number(float value) {
  char text[64];
  const auto [end, ec] = std::to_chars(text, text + sizeof text, value);
  if (ec != std::errc{}) sf::fuzz::fail("to_chars(float) failed");
  return std::string(text, end);
}

template <typename Vec>
std::string triple(const Vec& v) {
  std::string out = "[";
  for (int i = 0; i < 3; ++i) {
    if constexpr (std::is_integral_v<typename Vec::Scalar>) {
      out += std::to_string(v[i]);
    } else {
      out += number(v[i]);
    }
    out += i < 2 ? ", " : "]";
  }
  return out;
}

std::string to_toml(const PipelineConfig& c) {
  const auto& p = c.preprocess;
  const auto& i = c.icp;
  const auto& v = c.volume;
  std::string t;
  t += "[compute]\nwidth = " + std::to_string(c.compute_width) + "\nheight = " + std::to_string(c.compute_height);
  t += "\n[preprocess]\nmin_depth_m = " + number(p.min_depth_m) + "\nmax_depth_m = " + number(p.max_depth_m);
  t += "\nroi_left = " + std::to_string(p.roi_left) + "\nroi_top = " + std::to_string(p.roi_top);
  t += "\nroi_right = " + std::to_string(p.roi_right) + "\nroi_bottom = " + std::to_string(p.roi_bottom);
  t += "\nmorph_close_radius = " + std::to_string(p.morph_close_radius);
  t += "\nerode_radius = " + std::to_string(p.erode_radius);
  t += "\nbilateral_radius = " + std::to_string(p.bilateral_radius);
  t += "\nbilateral_sigma_space_px = " + number(p.bilateral_sigma_space_px);
  t += "\nbilateral_sigma_depth_m = " + number(p.bilateral_sigma_depth_m);
  t += "\n[icp]\niterations = [" + std::to_string(i.iterations_coarse_to_fine[0]) + ", " +
       std::to_string(i.iterations_coarse_to_fine[1]) + ", " + std::to_string(i.iterations_coarse_to_fine[2]) + "]";
  t += "\ndistance_threshold_m = " + number(i.distance_threshold_m);
  t += "\nangle_threshold_deg = " + number(i.angle_threshold_deg);
  t += "\nmax_residual_m = " + number(i.max_residual_m);
  t += "\nmin_inlier_fraction = " + number(i.min_inlier_fraction);
  t += std::string("\nweight_by_depth_noise = ") + (i.weight_by_depth_noise ? "true" : "false");
  t += "\nmax_translation_per_frame_m = " + number(i.max_translation_per_frame_m);
  t += "\nmax_rotation_per_frame_deg = " + number(i.max_rotation_per_frame_deg);
  t += "\n[volume]\nresolution = " + triple(v.resolution) + "\nsize_m = " + triple(v.size_m);
  t += "\ntruncation_m = " + number(v.truncation_m) + "\nmax_weight = " + std::to_string(int{v.max_weight});
  t += "\nfirst_camera_at = " + triple(v.first_camera_at);
  t += "\n[raycast]\nstep_fraction_of_truncation = " + number(c.raycast.step_fraction_of_truncation) + "\n";
  return t;
}

// Every field to_toml() writes; float fields compare with == (a loaded value is never NaN).
bool same(const PipelineConfig& a, const PipelineConfig& b) {
  const auto &pa = a.preprocess, &pb = b.preprocess;
  const auto &ia = a.icp, &ib = b.icp;
  const auto &va = a.volume, &vb = b.volume;
  return a.compute_width == b.compute_width && a.compute_height == b.compute_height &&
         pa.min_depth_m == pb.min_depth_m && pa.max_depth_m == pb.max_depth_m && pa.roi_left == pb.roi_left &&
         pa.roi_top == pb.roi_top && pa.roi_right == pb.roi_right && pa.roi_bottom == pb.roi_bottom &&
         pa.morph_close_radius == pb.morph_close_radius && pa.erode_radius == pb.erode_radius &&
         pa.bilateral_radius == pb.bilateral_radius && pa.bilateral_sigma_space_px == pb.bilateral_sigma_space_px &&
         pa.bilateral_sigma_depth_m == pb.bilateral_sigma_depth_m &&
         ia.iterations_coarse_to_fine == ib.iterations_coarse_to_fine &&
         ia.distance_threshold_m == ib.distance_threshold_m && ia.angle_threshold_deg == ib.angle_threshold_deg &&
         ia.max_residual_m == ib.max_residual_m && ia.min_inlier_fraction == ib.min_inlier_fraction &&
         ia.weight_by_depth_noise == ib.weight_by_depth_noise &&
         ia.max_translation_per_frame_m == ib.max_translation_per_frame_m &&
         ia.max_rotation_per_frame_deg == ib.max_rotation_per_frame_deg && va.resolution == vb.resolution &&
         va.size_m == vb.size_m && va.truncation_m == vb.truncation_m && va.max_weight == vb.max_weight &&
         va.first_camera_at == vb.first_camera_at &&
         a.raycast.step_fraction_of_truncation == b.raycast.step_fraction_of_truncation;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  // Tag "toml-non-ascii": toml++ 3.3 reaches __builtin_unreachable on some non-ASCII characters
  // in keys (upstream marzer/tomlplusplus#295), which UBSan reports before any check here.
  if (sf::fuzz::skipped("toml-non-ascii") &&
      std::any_of(text.begin(), text.end(), [](char c) { return static_cast<unsigned char>(c) >= 0x80; })) {
    return 0;
  }
  const PipelineConfig defaults;
  PipelineConfig config;
  std::string error = "stale text that parse_config must clear";
  const bool ok = sf::fw::parse_config(text, kSource, config, error);

  if (!ok) {
    sf::fuzz::check_one_line(error, "config error is not one line");
    sf::fuzz::check(error.starts_with(kSource), "config error does not name the file", error);
    sf::fuzz::check(same(config, defaults), "failed parse_config changed the config");
    return 0;
  }
  sf::fuzz::check(error.empty(), "parse_config succeeded but left an error", error);

  const std::string written = to_toml(config);
  PipelineConfig reread;
  std::string reread_error;
  if (!sf::fw::parse_config(written, "rewritten.toml", reread, reread_error)) {
    sf::fuzz::fail("a loaded config does not load again when written back", reread_error + " | " + written);
  }
  sf::fuzz::check(same(config, reread), "a loaded config reads back different", written);
  return 0;
}
