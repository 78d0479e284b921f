#include "base/atomic_file.hpp"

#include <cerrno>
#include <cstring>
#include <filesystem>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "base/quote.hpp"

namespace sf {
namespace {

std::string directory_of(const std::string& path) {
  const std::string::size_type slash = path.find_last_of('/');
  return slash == std::string::npos ? "." : (slash == 0 ? "/" : path.substr(0, slash));
}

// A new temporary beside target. Created with mode 0666, so the umask applies as for any new
// file (mkstemp would force 0600); a file being replaced keeps its own mode instead.
int create_temporary(const std::string& target, std::string& temp_name) {
  struct stat existing {};
  const bool replacing = ::stat(target.c_str(), &existing) == 0;
  for (unsigned attempt = 0; attempt < 100; ++attempt) {
    temp_name = target + ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(attempt);
    const int fd = ::open(temp_name.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd >= 0) {
      if (replacing) (void)::fchmod(fd, existing.st_mode & 0777);  // not setuid/setgid/sticky
      return fd;
    }
    if (errno != EEXIST) return -1;
  }
  errno = EEXIST;
  return -1;
}

}  // namespace

std::string output_target(const std::string& path) {
  namespace fs = std::filesystem;
  fs::path current = path;
  for (int hop = 0; hop < 40; ++hop) {  // 40: the kernel's own limit on nested links
    std::error_code ec;
    if (!fs::is_symlink(fs::symlink_status(current, ec))) return current.string();
    const fs::path target = fs::read_symlink(current, ec);
    if (ec) return current.string();
    current = target.is_absolute() ? target : current.parent_path() / target;  // relative to the link
  }
  return current.string();
}

std::string cannot_write_prefix(const char* what, const std::string& path, const std::string& target) {
  const std::string via = target == path ? "" : " (-> " + escape_text(target) + ")";
  return std::string("cannot write ") + what + " " + escape_text(path) + via + ": ";
}

bool write_file_atomic(const std::string& path, const char* what, const std::function<bool(std::FILE*)>& writer,
                       std::string& error) {
  const std::string target = output_target(path);
  auto fail = [&](int err) {
    error = cannot_write_prefix(what, path, target) + std::strerror(err);
    return false;
  };
  std::string temp;
  const int fd = create_temporary(target, temp);
  if (fd < 0) return fail(errno);
  std::FILE* file = fdopen(fd, "wb");
  if (!file) {
    const int err = errno;
    close(fd);
    unlink(temp.c_str());
    return fail(err);
  }
  errno = 0;
  bool ok = false;
  try {
    ok = writer(file) && std::fflush(file) == 0 && fsync(fileno(file)) == 0;
  } catch (...) {  // out of memory, say: no temporary may be left behind
    std::fclose(file);
    unlink(temp.c_str());
    throw;
  }
  int err = errno != 0 ? errno : EIO;
  if (std::fclose(file) != 0 && ok) {
    ok = false;
    err = errno;
  }
  if (ok && std::rename(temp.c_str(), target.c_str()) != 0) {
    ok = false;
    err = errno;
  }
  if (!ok) {
    unlink(temp.c_str());
    return fail(err);
  }
  // The rename lives in the directory: sync it too, or a power cut right after STOP may lose
  // the new name.
  const int dir_fd = open(directory_of(target).c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir_fd >= 0) {
    (void)fsync(dir_fd);
    close(dir_fd);
  }
  return true;
}

std::string partial_path(const std::string& path) {
  const std::filesystem::path p(path);
  std::filesystem::path out = p;
  out.replace_filename(p.stem().string() + ".partial" + p.extension().string());
  return out.string();
}

Status create_output_directory(const std::string& dir, const char* what) {
  std::error_code ec;
  if (std::filesystem::is_directory(dir, ec)) return Status::ok();
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir))
    return {StatusCode::io_error, std::string("cannot create ") + what + " " + quote_text(dir) + ": " +
                                      (ec ? ec.message() : "it is not a directory")};
  return Status::ok();
}

}  // namespace sf
