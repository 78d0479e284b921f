#include "firmware/backends.hpp"

#include <string>

namespace sf::fw::backends {
namespace {

// SCANFORGE_HAVE_<NAME> comes from firmware/CMakeLists.txt, one per configure option.
constexpr BackendInfo kBackends[] = {
    {"openni2", "SCANFORGE_WITH_OPENNI2", SCANFORGE_HAVE_OPENNI2},
    {"freenect", "SCANFORGE_WITH_FREENECT", SCANFORGE_HAVE_FREENECT},
    {"v4l2", "SCANFORGE_WITH_V4L2", SCANFORGE_HAVE_V4L2},
    {"usb", "SCANFORGE_WITH_USB", SCANFORGE_HAVE_USB},
    {"gpiod", "SCANFORGE_WITH_GPIOD", SCANFORGE_HAVE_GPIOD},
};

}  // namespace

std::span<const BackendInfo> optional_backends() { return kBackends; }

Status not_built(const char* backend) {
  for (const BackendInfo& info : kBackends) {
    if (std::string(info.name) == backend)
      return {StatusCode::unsupported, std::string("this scanforge was built without the ") + backend +
                                           " backend (configure with -D" + info.option + "=ON)"};
  }
  return {StatusCode::unsupported, std::string("this scanforge was built without the ") + backend + " backend"};
}

}  // namespace sf::fw::backends
