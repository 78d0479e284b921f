// Fuzzes sf::hal::synthetic::parse_synthetic_uri. Invariants: a failure is invalid_argument, one
// line starting "synthetic: ", and leaves the output as it was; a success has the URI's scene
// name and in-range numbers, and the options written back as a URI parse to the same options.
#include <cstdint>
#include <string>
#include <string_view>

#include "fuzz_common.hpp"
#include "hal/synthetic/depth_sensor_synthetic.hpp"

namespace {

using namespace sf;
using namespace sf::hal;
using synthetic::SyntheticOptions;

std::string on_off(bool on) { return on ? "on" : "off"; }

std::string to_uri(const SyntheticOptions& o) {
  std::string uri = std::string(synthetic::kScheme) + o.scene + "?axial=" + on_off(o.noise.axial) +
                    "&quantise=" + on_off(o.noise.quantise) + "&grazing=" + on_off(o.noise.grazing_dropout) +
                    "&edges=" + on_off(o.noise.edge_dropout) + "&seed=" + std::to_string(o.seed);
  if (o.frames != 0) uri += "&frames=" + std::to_string(o.frames);
  return uri;
}

bool same(const SyntheticOptions& a, const SyntheticOptions& b) {
  return a.scene == b.scene && a.seed == b.seed && a.frames == b.frames && a.noise.axial == b.noise.axial &&
         a.noise.quantise == b.noise.quantise && a.noise.grazing_dropout == b.noise.grazing_dropout &&
         a.noise.edge_dropout == b.noise.edge_dropout && a.noise.range_limits == b.noise.range_limits;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view uri(reinterpret_cast<const char*>(data), size);
  SyntheticOptions sentinel;
  sentinel.scene = "sentinel";
  sentinel.seed = 12345;
  sentinel.frames = 77;
  sentinel.noise.axial = false;
  SyntheticOptions out = sentinel;

  const Status s = synthetic::parse_synthetic_uri(uri, out);
  if (!s) {
    sf::fuzz::check(s.code() == StatusCode::invalid_argument, "URI error is not invalid_argument", s.message());
    sf::fuzz::check_one_line(s.message(), "URI error is not one line");
    sf::fuzz::check(s.message().starts_with("synthetic: "), "URI error does not start with 'synthetic: '");
    sf::fuzz::check(same(out, sentinel), "failed parse_synthetic_uri changed its output");
    return 0;
  }
  sf::fuzz::check(uri.starts_with(synthetic::kScheme), "accepted a URI without the synthetic: scheme");
  const std::string_view rest = uri.substr(synthetic::kScheme.size());
  sf::fuzz::check(!out.scene.empty() && out.scene == rest.substr(0, rest.find('?')), "scene is not the URI's name part",
                  out.scene);
  sf::fuzz::check(out.frames <= 1000000, "frames above 1000000");
  sf::fuzz::check(out.noise.range_limits, "a URI switched the range limits off");

  const std::string again = to_uri(out);
  SyntheticOptions reread;
  const Status r = synthetic::parse_synthetic_uri(again, reread);
  sf::fuzz::check(r.is_ok(), "options written back as a URI do not parse", again + " | " + r.message());
  sf::fuzz::check(same(out, reread), "options written back as a URI parse differently", again);
  return 0;
}
