#include "firmware/atomic_file.hpp"

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <vector>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace sf::fw {

bool write_file_atomic(const std::string& path, const char* what,
                       const std::function<bool(std::FILE*)>& writer, std::string& error) {
  auto fail = [&](int err) {
    error = std::string("cannot write ") + what + " " + path + ": " + std::strerror(err);
    return false;
  };
  std::string temp_name = path + ".tmp-XXXXXX";
  std::vector<char> temp(temp_name.begin(), temp_name.end());
  temp.push_back('\0');
  const int fd = mkstemp(temp.data());
  if (fd < 0) return fail(errno);
  // mkstemp makes the file 0600; a mesh is meant to be copied off by other users too.
  (void)fchmod(fd, 0644);
  std::FILE* file = fdopen(fd, "wb");
  if (!file) {
    const int err = errno;
    close(fd);
    unlink(temp.data());
    return fail(err);
  }
  errno = 0;
  bool ok = writer(file) && std::fflush(file) == 0 && fsync(fileno(file)) == 0;
  int err = errno != 0 ? errno : EIO;
  if (std::fclose(file) != 0 && ok) {
    ok = false;
    err = errno;
  }
  if (ok && std::rename(temp.data(), path.c_str()) != 0) {
    ok = false;
    err = errno;
  }
  if (!ok) {
    unlink(temp.data());
    return fail(err);
  }
  // The rename lives in the directory: sync it too, or a power cut right after STOP may lose
  // the new name.
  const std::string::size_type slash = path.find_last_of('/');
  const std::string dir = slash == std::string::npos ? "." : (slash == 0 ? "/" : path.substr(0, slash));
  const int dir_fd = open(dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (dir_fd >= 0) {
    (void)fsync(dir_fd);
    close(dir_fd);
  }
  return true;
}

}  // namespace sf::fw
