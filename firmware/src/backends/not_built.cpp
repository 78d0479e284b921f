#include <cctype>

#include "firmware/backends.hpp"

namespace sf::fw::backends {

Status not_built(const std::string& backend) {
  std::string option = "SCANFORGE_WITH_";
  for (const char c : backend) option += static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return {StatusCode::unsupported,
          "this scanforge was built without the " + backend + " backend (configure with -D" + option + "=ON)"};
}

}  // namespace sf::fw::backends
