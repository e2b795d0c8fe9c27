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

int remove_stale_temporaries(const std::string& path) {
  int removed = 0;
  std::error_code ec;
  const fs::path target(path);
  const std::string prefix = target.filename().string() + ".tmp.";
  if (target.filename().empty()) return 0;
  fs::path dir = target.parent_path();
  if (dir.empty()) dir = ".";
  fs::directory_iterator it(dir, ec), end;
  if (ec) return 0;
  const std::string self = std::to_string(::getpid());
  for (; it != end; it.increment(ec)) {
    if (ec) break;
    const std::string name = it->path().filename().string();
    if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) continue;
    const std::string pid = name.substr(prefix.size());
    if (pid.size() > 10 || pid.find_first_not_of("0123456789") != std::string::npos || pid[0] == '0') continue;
    if (pid == self) continue;
    // A running process on this host has /proc/PID (a file written from
    // another host of a shared folder looks stale here: documented).
    if (fs::exists(fs::path("/proc") / pid, ec) || ec) continue;
    if (!it->is_regular_file(ec) || it->is_symlink(ec)) continue;
    if (fs::remove(it->path(), ec)) ++removed;
  }
  return removed;
}

void write_file_atomically(const std::string& path, const std::string& text) {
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
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    const std::string why = std::strerror(errno);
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
  if (::fsync(fd) != 0 && errno != EINVAL && errno != EROFS) fail("cannot flush to disk", fd);
  if (::close(fd) != 0) fail("cannot close", -1);
  if (std::rename(tmp.c_str(), path.c_str()) != 0) fail("cannot rename the temporary file into place", -1);
}

}  // namespace teamgrasp::formats
