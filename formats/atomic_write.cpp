#include "formats/atomic_write.hpp"

#include "formats/error.hpp"

namespace teamgrasp::formats {

void write_file_atomically(const std::string& path, const std::string& text, Flush flush) {
  try {
    TemporaryFile f(path);
    f.write(text.data(), text.size());
    f.commit(flush);
  } catch (const WriteError& e) {
    throw InputError(path, "", e.file == path ? e.reason : e.reason + " (" + e.file + ")");
  }
}

}  // namespace teamgrasp::formats
