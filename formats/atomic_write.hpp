#pragma once
/// \file Writing a file so that a crash never leaves it half-written: the text
/// goes to PATH.tmp.PID in the same folder, which is then renamed over PATH.
#include <string>

namespace teamgrasp::formats {

/// Throws InputError naming `path` when the file cannot be written or renamed.
/// Removes stale temporaries of `path` first (remove_stale_temporaries).
void write_file_atomically(const std::string& path, const std::string& text);

/// Removes the files PATH.tmp.PID in the folder of `path` (exactly that
/// name: PATH's file name, ".tmp.", then decimal digits only) whose PID is not
/// a running process on this host (no /proc/PID) and is not this process: the
/// leftovers of writers that were killed. Never removes anything else (folders,
/// links, other names); errors are ignored. Returns the number removed.
/// Every writer of PATH.tmp.PID files (this one, the cache writer) should
/// call it before writing.
int remove_stale_temporaries(const std::string& path);

}  // namespace teamgrasp::formats
