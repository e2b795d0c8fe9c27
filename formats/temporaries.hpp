#pragma once
/// \file Leftover temporary files of killed writers. Standard library only,
/// so that the cache writer (teamgrasp_cache) can use it.
#include <string>

namespace teamgrasp::formats {

/// Removes the files PATH.tmp.PID in the folder of `path` (exactly that
/// name: PATH's file name, ".tmp.", then decimal digits only) whose PID is not
/// a running process on this host (no /proc/PID) and is not this process: the
/// leftovers of writers that were killed. Never removes anything else (folders,
/// links, other names); errors are ignored. Returns the number removed.
/// Every writer of PATH.tmp.PID files (this one, the cache writer) should
/// call it before writing.
int remove_stale_temporaries(const std::string& path);

}  // namespace teamgrasp::formats
