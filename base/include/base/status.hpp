#pragma once
// What every call that can fail returns (hal, bus, firmware): a code and one line for the user,
// which the caller must look at.
#include <string>
#include <utility>

namespace sf {

enum class StatusCode {
  ok,
  end_of_stream,     // a finite source has no more frames
  not_found,         // no such device, directory or file
  invalid_argument,  // a malformed URI, mode or parameter
  corrupt_data,      // input that cannot be decoded (bad PNG, truncated file, size mismatch)
  io_error,          // the operating system refused (permissions, disk full)
  unsupported,       // the backend cannot do this at all
  disconnected,      // a live device went away (unplugged); open() again when it is back
  timeout,
  not_started,  // read() before start()
};

const char* to_string(StatusCode code);

class [[nodiscard]] Status {
 public:
  Status() = default;
  Status(StatusCode code, std::string message) : code_(code), message_(std::move(message)) {}
  static Status ok() { return {}; }

  bool is_ok() const { return code_ == StatusCode::ok; }
  explicit operator bool() const { return is_ok(); }
  StatusCode code() const { return code_; }
  // One line for the user, naming the file, field or value at fault.
  const std::string& message() const { return message_; }

 private:
  StatusCode code_ = StatusCode::ok;
  std::string message_;
};

}  // namespace sf
