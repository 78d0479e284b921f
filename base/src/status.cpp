#include "base/status.hpp"

namespace sf {

const char* to_string(StatusCode code) {
  switch (code) {
    case StatusCode::ok: return "ok";
    case StatusCode::end_of_stream: return "end of stream";
    case StatusCode::not_found: return "not found";
    case StatusCode::invalid_argument: return "invalid argument";
    case StatusCode::corrupt_data: return "corrupt data";
    case StatusCode::io_error: return "I/O error";
    case StatusCode::unsupported: return "unsupported";
    case StatusCode::disconnected: return "disconnected";
    case StatusCode::timeout: return "timeout";
    case StatusCode::not_started: return "not started";
  }
  return "unknown";
}

}  // namespace sf
