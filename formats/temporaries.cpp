#include "formats/temporaries.hpp"

#include <unistd.h>

#include <filesystem>
#include <system_error>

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

}  // namespace teamgrasp::formats
