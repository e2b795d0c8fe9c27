#include "formats/temporaries.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <system_error>

namespace fs = std::filesystem;

namespace teamgrasp::formats {

WriteError::WriteError(std::string f, std::string r)
    : std::runtime_error(f + ": " + r), file(std::move(f)), reason(std::move(r)) {}

std::string TemporaryFile::name_for(const std::string& path) { return path + ".tmp." + std::to_string(::getpid()); }

TemporaryFile::TemporaryFile(std::string path, bool read_too) : path_(std::move(path)), tmp_(name_for(path_)) {
  remove_stale_temporaries(path_);  // leftovers of killed writers
  fd_ = open_temporary(tmp_, read_too);
  if (fd_ < 0)
    throw WriteError(tmp_, std::string("cannot create the temporary file: ") +
                               (errno == EWOULDBLOCK ? "another writer holds it (a process of the same PID in another PID namespace)"
                                                     : std::strerror(errno)));
}

TemporaryFile::~TemporaryFile() {
  if (fd_ >= 0) ::close(fd_);
  if (!done_) ::unlink(tmp_.c_str());
}

void TemporaryFile::fail(const std::string& what, int err) {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  ::unlink(tmp_.c_str());
  done_ = true;  // nothing left to remove
  throw WriteError(tmp_, what + ": " + std::strerror(err));
}

void TemporaryFile::write(const void* data, std::size_t size) {
  if (fd_ < 0) throw WriteError(tmp_, "write after a failed write");
  const char* p = static_cast<const char*>(data);
  while (size > 0) {
    const ssize_t n = ::write(fd_, p, size);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) fail("write failed", n < 0 ? errno : ENOSPC);
    p += n;
    size -= static_cast<std::size_t>(n);
  }
}

void TemporaryFile::write_at(const void* data, std::size_t size, std::uint64_t offset) {
  if (fd_ < 0) throw WriteError(tmp_, "write after a failed write");
  const char* p = static_cast<const char*>(data);
  while (size > 0) {
    const ssize_t n = ::pwrite(fd_, p, size, static_cast<off_t>(offset));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) fail("write failed", n < 0 ? errno : ENOSPC);
    p += n;
    size -= static_cast<std::size_t>(n);
    offset += static_cast<std::uint64_t>(n);
  }
}

void TemporaryFile::truncate(std::uint64_t size) {
  if (fd_ < 0) throw WriteError(tmp_, "write after a failed write");
  if (::ftruncate(fd_, static_cast<off_t>(size)) != 0) fail("cannot size the file", errno);
}

void TemporaryFile::commit(Flush flush, const std::function<void(const std::string&)>& check) {
  if (fd_ < 0) throw WriteError(tmp_, "commit after a failed write");
  // fsync where the file system has it (not on some pseudo file systems).
  if (flush == Flush::ToDisk && ::fsync(fd_) != 0 && errno != EINVAL && errno != EROFS) fail("cannot flush to disk", errno);
  // The descriptor, and with it the lock, stays open through the check and
  // the rename: no sweeper takes the file meanwhile.
  if (check) check(tmp_);  // throws to refuse it; the destructor removes the file
  if (std::rename(tmp_.c_str(), path_.c_str()) != 0) {
    const int e = errno;
    ::unlink(tmp_.c_str());
    ::close(fd_);
    fd_ = -1;
    done_ = true;
    throw WriteError(path_, std::string("cannot rename the temporary file into place: ") + std::strerror(e));
  }
  done_ = true;
  const int rc = ::close(fd_);
  const int close_errno = errno;
  fd_ = -1;
  if (rc != 0) throw WriteError(path_, std::string("cannot close: ") + std::strerror(close_errno));
  if (flush == Flush::ToDisk) {
    // The rename itself reaches the disk with the folder's own flush.
    fs::path dir = fs::path(path_).parent_path();
    if (dir.empty()) dir = ".";
    const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (dfd >= 0) {
      const int r = ::fsync(dfd);
      const int e = errno;
      ::close(dfd);
      if (r != 0 && e != EINVAL && e != EROFS)
        throw WriteError(path_, std::string("cannot flush its folder to disk: ") + std::strerror(e));
    }
  }
}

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
