#pragma once
// A SCANFORGE_PREVIEW image as an 8-bit grey PNG, written atomically.
#include <scanforge/preview_t.hpp>
#include <string>

#include "base/status.hpp"

namespace sf::scanmon {

// preview as decode_preview() returned it (width and height checked). io_error naming the path.
Status write_preview_png(const std::string& path, const scanforge::preview_t& preview);
// DIR/preview-NNNNNN.png
std::string preview_path(const std::string& dir, long long number);

}  // namespace sf::scanmon
