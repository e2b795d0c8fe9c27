#include "formats/temporaries.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>

#include <filesystem>
#include <system_error>

namespace fs = std::filesystem;

namespace teamgrasp::formats {

int open_temporary(const std::string& tmp, bool read_too) {
  const int fd = ::open(tmp.c_str(), (read_too ? O_RDWR : O_WRONLY) | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0644);
  if (fd < 0) return -1;
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0 || ::ftruncate(fd, 0) != 0) {
    const int e = errno;
    ::close(fd);
    errno = e;
    return -1;
  }
  return fd;
}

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
    // A running process of this PID namespace has /proc/PID; one of another
    // namespace or host holds its file's lock (below).
    if (fs::exists(fs::path("/proc") / pid, ec) || ec) continue;
    if (!it->is_regular_file(ec) || it->is_symlink(ec)) continue;
    // Its writer's lock: held by a live writer, wherever its process runs.
    const int fd = ::open(it->path().c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW | O_NONBLOCK);
    if (fd < 0) continue;
    if (::flock(fd, LOCK_EX | LOCK_NB) == 0 && fs::remove(it->path(), ec)) ++removed;
    ::close(fd);
  }
  return removed;
}

}  // namespace teamgrasp::formats
