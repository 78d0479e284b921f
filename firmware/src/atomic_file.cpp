#include "firmware/atomic_file.hpp"

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <vector>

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
  const mode_t mask = umask(0);
  umask(mask);
  (void)fchmod(fd, 0666 & ~mask);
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
  return true;
}

}  // namespace sf::fw
