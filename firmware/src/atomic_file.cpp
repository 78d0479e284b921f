#include "firmware/atomic_file.hpp"

#include <cerrno>
#include <cstring>
#include <filesystem>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "hal/quote.hpp"

namespace sf::fw {
namespace {

// Where the bytes really go: through a symlink to its target, so that renaming over the path
// replaces the file the link points at, not the link.
std::string resolved_target(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_symlink(path, ec)) return path;
  const std::filesystem::path target = std::filesystem::weakly_canonical(path, ec);
  return ec ? path : target.string();
}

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
      if (replacing) (void)::fchmod(fd, existing.st_mode & 07777);
      return fd;
    }
    if (errno != EEXIST) return -1;
  }
  errno = EEXIST;
  return -1;
}

}  // namespace

bool write_file_atomic(const std::string& path, const char* what,
                       const std::function<bool(std::FILE*)>& writer, std::string& error) {
  auto fail = [&](int err) {
    error = std::string("cannot write ") + what + " " + hal::escape_text(path) + ": " + std::strerror(err);
    return false;
  };
  const std::string target = resolved_target(path);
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
  bool ok = writer(file) && std::fflush(file) == 0 && fsync(fileno(file)) == 0;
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

}  // namespace sf::fw
