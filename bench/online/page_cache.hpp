// The page cache of one file, for cold and warm measurements (bench/README.md,
// "online"): evict() hands a file's cached pages back to the kernel with
// posix_fadvise(POSIX_FADV_DONTNEED), which needs no root (a cold read, as
// after a reboot or a fresh copy to the robot); resident() says how much of
// it is in the page cache (mincore), so that a run can show the eviction held.
#pragma once

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

namespace teamgrasp::bench {

inline void evict(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw std::runtime_error("cannot open " + path + ": " + std::strerror(errno));
  ::fdatasync(fd);  // dirty pages are not dropped: write them first
  const int rc = ::posix_fadvise(fd, 0, 0, POSIX_FADV_DONTNEED);
  ::close(fd);
  if (rc != 0) throw std::runtime_error("posix_fadvise on " + path + ": " + std::strerror(rc));
}

/// The fraction of the file's pages in the page cache, 0..1.
inline double resident(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw std::runtime_error("cannot open " + path + ": " + std::strerror(errno));
  struct stat st;
  ::fstat(fd, &st);
  const std::size_t size = static_cast<std::size_t>(st.st_size);
  if (size == 0) {
    ::close(fd);
    return 1;
  }
  void* m = ::mmap(nullptr, size, PROT_READ, MAP_SHARED, fd, 0);
  ::close(fd);
  if (m == MAP_FAILED) throw std::runtime_error("cannot map " + path);
  const std::size_t page = static_cast<std::size_t>(::sysconf(_SC_PAGESIZE)), pages = (size + page - 1) / page;
  std::vector<unsigned char> in(pages);
  ::mincore(m, size, in.data());
  ::munmap(m, size);
  std::size_t n = 0;
  for (unsigned char c : in) n += c & 1;
  return static_cast<double>(n) / static_cast<double>(pages);
}

}  // namespace teamgrasp::bench
