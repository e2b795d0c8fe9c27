#pragma once
/// \file Writing a text file so that a crash never leaves it half-written,
/// through TemporaryFile (formats/temporaries.hpp): PATH.tmp.PID in the same
/// folder, renamed over PATH.
#include <string>

#include "formats/temporaries.hpp"

namespace teamgrasp::formats {

/// Throws InputError naming `path` when the file cannot be written or renamed.
/// Removes stale temporaries of `path` first (remove_stale_temporaries).
void write_file_atomically(const std::string& path, const std::string& text, Flush flush = Flush::ToDisk);

}  // namespace teamgrasp::formats
