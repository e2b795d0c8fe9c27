#include "formats/atomic_write.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <system_error>

#include "formats/error.hpp"

namespace fs = std::filesystem;

namespace teamgrasp::formats {


void write_file_atomically(const std::string& path, const std::string& text, Flush flush) {
  remove_stale_temporaries(path);
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  // POSIX calls, so that every failure (a full disk, a read-only folder, an
  // I/O error, also one that only shows at fsync or close) has its errno.
  auto fail = [&](const std::string& what, int fd) {
    const std::string why = std::strerror(errno);
    if (fd >= 0) ::close(fd);
    ::unlink(tmp.c_str());
    throw InputError(path, "", what + ": " + why);
  };
  const int fd = open_temporary(tmp);
  if (fd < 0) {
    const std::string why = errno == EWOULDBLOCK ? "another writer holds it (a process of the same PID in another PID namespace)"
                                                 : std::strerror(errno);
    throw InputError(path, "", "cannot create the temporary file " + tmp + ": " + why);
  }
  const char* p = text.data();
  std::size_t left = text.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail("cannot write", fd);
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  if (flush == Flush::ToDisk && ::fsync(fd) != 0 && errno != EINVAL && errno != EROFS) fail("cannot flush to disk", fd);
  if (::close(fd) != 0) fail("cannot close", -1);
  if (std::rename(tmp.c_str(), path.c_str()) != 0) fail("cannot rename the temporary file into place", -1);
  if (flush == Flush::ToDisk) {
    // The rename itself reaches the disk with the folder's own flush.
    fs::path dir = fs::path(path).parent_path();
    if (dir.empty()) dir = ".";
    const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (dfd >= 0) {
      const int rc = ::fsync(dfd);
      const int e = errno;
      ::close(dfd);
      if (rc != 0 && e != EINVAL && e != EROFS)
        throw InputError(path, "", std::string("cannot flush its folder to disk: ") + std::strerror(e));
    }
  }
}

}  // namespace teamgrasp::formats
