#pragma once
/// \file The one way teamgrasp writes a file (TemporaryFile): to PATH.tmp.PID,
/// renamed over PATH when done, and the sweeping of killed writers'
/// leftovers. Standard library and POSIX only, so that the cache writer
/// (teamgrasp_cache) can use it; every writer of the project (plan files and
/// other text through write_file_atomically, caches, shards) goes through it.
///
/// A writer holds an exclusive advisory lock (flock) on its temporary file
/// from its creation to its rename; the sweeper removes a temporary only when
/// it can take that lock, so a live writer's file is never removed, whether
/// its process is in another PID namespace (a container) or, on a file system
/// whose locks reach across hosts (NFS with lockd), on another host.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <stdexcept>
#include <string>

namespace teamgrasp::formats {

/// How far a finished file is pushed before the rename: a crash of the
/// program never leaves a half-written file either way (the rename is
/// atomic); `ToDisk` also flushes the temporary file to the disk first
/// (fsync) and the folder after the rename, so that a crash of the whole
/// machine (power loss) leaves the old file or the new one, whole. Without
/// it, a power loss right after the write may leave the old file, an empty
/// one or the new one, depending on the file system.
enum class Flush { ToDisk, Rename };

/// A failure of TemporaryFile: `file` is the temporary (or, for the rename
/// and the folder's flush, the path), `reason` says what failed and why
/// (strerror). what() is "FILE: REASON".
struct WriteError : std::runtime_error {
  WriteError(std::string file, std::string reason);
  std::string file, reason;
};

/// A file being written: PATH.tmp.PID in PATH's folder, created (after the
/// stale temporaries of PATH are swept) with the writer's lock held until
/// the rename, so that no sweeper removes it while it lives. commit() makes
/// it PATH; a TemporaryFile destroyed without commit() (an exception, a
/// refused check) removes its file. Every call throws WriteError.
class TemporaryFile {
 public:
  explicit TemporaryFile(std::string path, bool read_too = false);
  ~TemporaryFile();
  TemporaryFile(const TemporaryFile&) = delete;
  TemporaryFile& operator=(const TemporaryFile&) = delete;

  /// The temporary's name for `path` in this process (for a signal handler
  /// that must remove it: a handler cannot build strings).
  static std::string name_for(const std::string& path);

  const std::string& path() const { return path_; }
  const std::string& temporary() const { return tmp_; }
  int fd() const { return fd_; }
  /// Appends (at the file offset) / writes at `offset`, the whole of it.
  void write(const void* data, std::size_t size);
  void write_at(const void* data, std::size_t size, std::uint64_t offset);
  void truncate(std::uint64_t size);
  /// Flushes (Flush::ToDisk), closes, runs `check` on the closed temporary
  /// (it throws to refuse the file, which is then removed), renames it over
  /// the path and, with ToDisk, flushes the folder.
  void commit(Flush flush = Flush::ToDisk, const std::function<void(const std::string&)>& check = {});

 private:
  [[noreturn]] void fail(const std::string& what, int err);
  std::string path_, tmp_;
  int fd_ = -1;
  bool done_ = false;  // renamed, or removed after a failure
};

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
