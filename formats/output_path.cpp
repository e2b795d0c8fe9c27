#include "formats/output_path.hpp"

#include "formats/input_file.hpp"

#include <unistd.h>

#include <filesystem>
#include <system_error>

#include "formats/error.hpp"

namespace fs = std::filesystem;

namespace teamgrasp::formats {

void check_output_path(const std::string& output, const std::vector<std::string>& inputs) {
  std::error_code ec;
  const fs::path out(output);
  if (fs::is_directory(out, ec)) throw InputError(output, "", "is a folder, not a file to write");
  // Outputs are written to a temporary file and renamed over the path: that
  // would put a regular file where a device, a FIFO or a socket was (as
  // root, /dev/null itself). Such an output is refused, never replaced.
  if (const std::string kind = not_a_regular_file(output); !kind.empty())
    throw InputError(output, "", kind + "; outputs are written to a temporary file and renamed over the path, "
                                        "which would replace it: name a regular file");
  for (const auto& in : inputs) {
    if (in.empty()) continue;
    std::error_code e1, e2;
    if (fs::exists(out, e1) && fs::equivalent(out, fs::path(in), e2))
      throw InputError(output, "", "is an input of this command (" + in + "); refusing to write over it");
    if (fs::weakly_canonical(out, e1) == fs::weakly_canonical(fs::path(in), e2) && !e1 && !e2)
      throw InputError(output, "", "is an input of this command (" + in + "); refusing to write over it");
  }
  fs::path dir = out.parent_path();
  if (dir.empty()) dir = ".";
  if (!fs::exists(dir, ec)) throw InputError(output, "", "its folder " + dir.string() + " does not exist");
  if (!fs::is_directory(dir, ec)) throw InputError(output, "", dir.string() + " is not a folder");
  if (::access(dir.c_str(), W_OK) != 0) throw InputError(output, "", "its folder " + dir.string() + " is not writable");
}

}  // namespace teamgrasp::formats
