#include "formats/error.hpp"

namespace teamgrasp::formats {

std::string format_input_error(const std::string& file, const std::string& pointer,
                               const std::string& message) {
  std::string s = file;
  if (!pointer.empty()) s += ": " + pointer;
  s += ": " + message;
  return s;
}

InputError::InputError(std::string file, std::string pointer, std::string message)
    : std::runtime_error(format_input_error(file, pointer, message)),
      file_(std::move(file)),
      pointer_(std::move(pointer)),
      message_(std::move(message)) {}

}  // namespace teamgrasp::formats
