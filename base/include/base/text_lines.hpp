#pragma once
// Line-by-line reading of the replay datasets' small text files, at open() only (allocates).
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <system_error>

#include "base/quote.hpp"
#include "base/status.hpp"

namespace sf {

// Splits on spaces, tabs and stray '\r' (files written on Windows).
inline bool next_token(std::string_view line, std::size_t& pos, std::string_view& token) {
  constexpr std::string_view kSpace = " \t\r\v\f";
  const std::size_t begin = line.find_first_not_of(kSpace, pos);
  if (begin == std::string_view::npos) {
    pos = line.size();
    return false;
  }
  std::size_t end = line.find_first_of(kSpace, begin);
  if (end == std::string_view::npos) end = line.size();
  token = line.substr(begin, end - begin);
  pos = end;
  return true;
}

inline bool is_blank_or_comment(std::string_view line) {
  const std::size_t first = line.find_first_not_of(" \t\r\v\f");
  return first == std::string_view::npos || line[first] == '#';
}

// A line or token of a file, for a one-line message: control characters escaped (\t, \xNN),
// cut at 60 characters.
inline std::string printable(std::string_view text) { return escape_text(text, 60); }

class TextLines {
 public:
  Status open(const std::filesystem::path& file) {
    name_ = escape_text(file.string());  // for messages only
    std::error_code ec;
    if (!std::filesystem::is_regular_file(file, ec)) {
      if (std::filesystem::exists(file, ec)) return {StatusCode::io_error, name_ + ": not a regular file"};
      return {StatusCode::not_found, name_ + ": no such file"};
    }
    in_.open(file);
    if (!in_) return {StatusCode::io_error, name_ + ": cannot open: " + std::strerror(errno)};
    return Status::ok();
  }
  bool next(std::string_view& line) {
    if (!std::getline(in_, line_)) return false;
    if (!line_.empty() && line_.back() == '\r') line_.pop_back();  // written on Windows
    ++number_;
    line = line_;
    return true;
  }
  // True when reading stopped on an error rather than at the end of the file.
  bool failed() const { return in_.bad(); }
  // "path:line" of the line last returned, the path escaped for a one-line message.
  std::string where() const { return name_ + ":" + std::to_string(number_); }
  const std::string& name() const { return name_; }  // escaped, as in where()

 private:
  std::ifstream in_;
  std::string name_;
  std::string line_;
  int number_ = 0;
};

}  // namespace sf
