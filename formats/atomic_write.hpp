#pragma once
/// \file Writing a file so that a crash never leaves it half-written: the text
/// goes to PATH.tmp.PID in the same folder, which is then renamed over PATH.
#include <string>

#include "formats/temporaries.hpp"

namespace teamgrasp::formats {

/// Throws InputError naming `path` when the file cannot be written or renamed.
/// Removes stale temporaries of `path` first (remove_stale_temporaries).
void write_file_atomically(const std::string& path, const std::string& text);


}  // namespace teamgrasp::formats
