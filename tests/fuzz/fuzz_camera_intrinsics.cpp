// Fuzzes sf::hal::replay::read_camera_intrinsics (7-Scenes camera-intrinsics.txt) on a scratch
// file. Invariants: a success gives finite values with fx, fy > 0; a failure is corrupt_data
// with one line naming the file, and leaves the output as it was.
#include <cmath>
#include <cstdint>
#include <cstring>

#include "fuzz_common.hpp"
#include "hal/replay/replay_files.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace sf;
  using namespace sf::hal;
  const auto file = sf::fuzz::ScratchDir::get().write("camera-intrinsics.txt", data, size);
  replay::CameraMatrix m{-1.0f, -2.0f, -3.0f, -4.0f};
  const Status s = replay::read_camera_intrinsics(file, m);
  if (!s) {
    sf::fuzz::check(s.code() == StatusCode::corrupt_data, "intrinsics error is not corrupt_data", s.message());
    sf::fuzz::check_one_line(s.message(), "intrinsics error is not one line");
    sf::fuzz::check(s.message().starts_with(file.string()), "intrinsics error does not name the file", s.message());
    sf::fuzz::check(m.fx == -1.0f && m.fy == -2.0f && m.cx == -3.0f && m.cy == -4.0f,
                    "failed read_camera_intrinsics changed its output");
    return 0;
  }
  const bool finite = std::isfinite(m.fx) && std::isfinite(m.fy) && std::isfinite(m.cx) && std::isfinite(m.cy);
  sf::fuzz::check(finite, "intrinsics accepted with a non-finite value (as float)");
  sf::fuzz::check(m.fx > 0 && m.fy > 0, "intrinsics accepted with fx or fy <= 0 (as float)");
  return 0;
}
