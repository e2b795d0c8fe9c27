#pragma once
/// \file Temporary files of writers (PATH.tmp.PID, renamed over PATH when
/// done) and the leftovers of killed ones. Standard library and POSIX only,
/// so that the cache writer (teamgrasp_cache) can use it.
///
/// A writer holds an exclusive advisory lock (flock) on its temporary file
/// from its creation to its rename; the sweeper removes a temporary only when
/// it can take that lock, so a live writer's file is never removed, whether
/// its process is in another PID namespace (a container) or, on a file system
/// whose locks reach across hosts (NFS with lockd), on another host.
#include <string>

namespace teamgrasp::formats {

/// Opens `tmp` for writing (O_WRONLY, or O_RDWR with `read_too`), creating it,
/// with the writer's lock taken before it is emptied. Returns the descriptor,
/// or -1 with errno set (EWOULDBLOCK: another live writer holds this very
/// name, a process of the same PID in another PID namespace).
int open_temporary(const std::string& tmp, bool read_too = false);

/// Removes the files PATH.tmp.PID in the folder of `path` (exactly that
/// name: PATH's file name, ".tmp.", then decimal digits only) whose writer is
/// gone: no process of that PID on this host (no /proc/PID), not this
/// process, and no lock held on the file (open_temporary). Never removes
/// anything else (folders, links, other names); errors are ignored. Returns
/// the number removed. Every writer of PATH.tmp.PID files calls it before
/// writing.
int remove_stale_temporaries(const std::string& path);

}  // namespace teamgrasp::formats
