#pragma once
/// \file Writing a file so that a crash never leaves it half-written: the text
/// goes to PATH.tmp.PID in the same folder, which is then renamed over PATH.
#include <string>

#include "formats/temporaries.hpp"

namespace teamgrasp::formats {

/// How far a finished file is pushed before the rename: a crash of the
/// program never leaves a half-written file either way (the rename is
/// atomic); `ToDisk` also flushes the temporary file to the disk first
/// (fsync) and the folder after the rename, so that a crash of the whole
/// machine (power loss) leaves the old file or the new one, whole. Without
/// it, a power loss right after the write may leave the old file, an empty
/// one or the new one, depending on the file system.
enum class Flush { ToDisk, Rename };

/// Throws InputError naming `path` when the file cannot be written or renamed.
/// Removes stale temporaries of `path` first (remove_stale_temporaries).
void write_file_atomically(const std::string& path, const std::string& text, Flush flush = Flush::ToDisk);


}  // namespace teamgrasp::formats
