// Fuzzes sf::hal::sim::parse_flaky_uri (the flaky: test source's URI). Invariants: a failure is
// invalid_argument, one line starting "flaky: ", and leaves both outputs as they were; a success
// has values in range and an inner URI that is the text after the first '@', and the options
// written back as a URI parse to the same options.
#include <cstdint>
#include <string>
#include <string_view>

#include "fuzz_common.hpp"
#include "hal/sim/depth_sensor_flaky.hpp"

namespace {

using namespace sf;
using namespace sf::hal;

std::string to_uri(const sim::FlakyOptions& o, const std::string& inner) {
  std::string query;
  auto add = [&](const char* key, std::uint64_t value) {
    query += (query.empty() ? "" : "&") + std::string(key) + "=" + std::to_string(value);
  };
  if (o.disconnect_at) add("disconnect_at", *o.disconnect_at);
  if (o.return_after_ms) add("return_after_ms", static_cast<std::uint64_t>(*o.return_after_ms));
  if (o.corrupt_at) add("corrupt_at", *o.corrupt_at);
  return std::string(sim::kFlakyScheme) + query + "@" + inner;
}

bool same(const sim::FlakyOptions& a, const sim::FlakyOptions& b) {
  return a.disconnect_at == b.disconnect_at && a.return_after_ms == b.return_after_ms && a.corrupt_at == b.corrupt_at;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view uri(reinterpret_cast<const char*>(data), size);
  sim::FlakyOptions sentinel;
  sentinel.disconnect_at = 77;
  sim::FlakyOptions options = sentinel;
  std::string inner = "kept";
  const Status s = sim::parse_flaky_uri(uri, options, inner);
  if (!s) {
    sf::fuzz::check(s.code() == StatusCode::invalid_argument, "flaky error is not invalid_argument", s.message());
    sf::fuzz::check_one_line(s.message(), "flaky error is not one line");
    sf::fuzz::check(s.message().starts_with("flaky: "), "flaky error does not start with 'flaky: '", s.message());
    sf::fuzz::check(same(options, sentinel) && inner == "kept", "failed parse changed its outputs");
    return 0;
  }
  const std::string_view rest = uri.substr(sim::kFlakyScheme.size());
  sf::fuzz::check(inner == rest.substr(rest.find('@') + 1), "inner URI is not the text after '@'", inner);
  sf::fuzz::check(!inner.empty() && !inner.starts_with(sim::kFlakyScheme), "empty or nested inner URI", inner);
  sf::fuzz::check(!options.disconnect_at || *options.disconnect_at <= 1000000, "disconnect_at out of range");
  sf::fuzz::check(!options.corrupt_at || *options.corrupt_at <= 1000000, "corrupt_at out of range");
  sf::fuzz::check(!options.return_after_ms || (*options.return_after_ms >= 0 && *options.return_after_ms <= 600000),
                  "return_after_ms out of range");
  const std::string again = to_uri(options, inner);
  sim::FlakyOptions reread;
  std::string reread_inner;
  const Status r = sim::parse_flaky_uri(again, reread, reread_inner);
  sf::fuzz::check(r.is_ok(), "options written back do not parse", again + " | " + r.message());
  sf::fuzz::check(same(options, reread) && reread_inner == inner, "options written back parse differently", again);
  return 0;
}
