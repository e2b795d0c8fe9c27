#pragma once
/// \file Checks on an output path before any work starts: it must not name
/// one of the command's inputs (a plan written over its cache, a cache over
/// its problem file), nor an existing device, FIFO or socket (every output is
/// written to a temporary file and renamed over the path), and its folder must
/// exist and be a writable folder.
#include <string>
#include <vector>

namespace teamgrasp::formats {

/// Throws InputError naming `output` (and the input it would overwrite, or
/// the folder that is missing) when the output cannot be written safely.
void check_output_path(const std::string& output, const std::vector<std::string>& inputs);

}  // namespace teamgrasp::formats
