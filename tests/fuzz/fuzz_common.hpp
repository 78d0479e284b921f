#pragma once
// Shared by the libFuzzer targets: a per-process scratch directory for parsers that only take
// paths, and invariant checks that abort() so that libFuzzer records the input as a crash.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

namespace sf::fuzz {

namespace fs = std::filesystem;

[[noreturn]] inline void fail(std::string_view what, std::string_view detail = {}) {
  std::fprintf(stderr, "\n*** fuzz invariant violated: %.*s\n", static_cast<int>(what.size()), what.data());
  if (!detail.empty()) {
    std::fprintf(stderr, "*** detail: '%.*s'\n", static_cast<int>(detail.size()), detail.data());
  }
  std::abort();
}

inline void check(bool ok, std::string_view what, std::string_view detail = {}) {
  if (!ok) fail(what, detail);
}

// SF_FUZZ_SKIP=tag,tag,... turns off the checks with those tags, to fuzz past a known finding
// while it is being fixed (see run-fuzzers.sh). Off by default: every check counts.
inline bool skipped(std::string_view tag) {
  static const std::string skip = [] {
    const char* env = std::getenv("SF_FUZZ_SKIP");
    return "," + std::string(env != nullptr ? env : "") + ",";
  }();
  return skip.find("," + std::string(tag) + ",") != std::string::npos;
}

// Every error is one line for the user (STYLE: "one clear line naming the file, field or value").
// Tag "one-line".
inline void check_one_line(std::string_view message, std::string_view what) {
  check(!message.empty(), what, "(empty message)");
  if (skipped("one-line")) return;
  check(message.find_first_of("\n\r") == std::string_view::npos, what, message);
}

// A directory of its own under $TMPDIR for this process (libFuzzer's fork mode runs several), so
// that fuzz inputs never land in the repository. Removed at normal exit; a crash leaves it for
// run-fuzzers.sh, which points TMPDIR at a directory it deletes.
class ScratchDir {
 public:
  static ScratchDir& get() {
    static ScratchDir dir;
    return dir;
  }
  const fs::path& path() const { return path_; }

  // Overwrites dir/name with the fuzz bytes; aborts if the disk refuses (not the parser's fault).
  fs::path write(std::string_view name, const std::uint8_t* data, std::size_t size) const {
    const fs::path file = path_ / name;
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
    out.close();
    if (!out) fail("scratch file could not be written", file.string());
    return file;
  }

 private:
  ScratchDir() {
    std::error_code ec;
    fs::path base = fs::temp_directory_path(ec);
    if (ec) base = "/tmp";
    std::string pattern = (base / "sf-fuzz-XXXXXX").string();
    if (::mkdtemp(pattern.data()) == nullptr) fail("mkdtemp failed", pattern);
    path_ = pattern;
  }
  ~ScratchDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  fs::path path_;
};

}  // namespace sf::fuzz
