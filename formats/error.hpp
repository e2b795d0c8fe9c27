#pragma once
/// \file Errors raised for bad user input (problem files, robot files, caches).
///
/// Every InputError names the file, the JSON pointer of the offending field
/// (empty when the error is about the file as a whole) and a message that
/// quotes the offending value. The command-line tool maps InputError to exit
/// code 2.
#include <stdexcept>
#include <string>

namespace teamgrasp::formats {

/// Bad user input: a file that cannot be read, parsed or validated.
class InputError : public std::runtime_error {
 public:
  /// \param file    path of the file as the user gave it (or as resolved)
  /// \param pointer RFC 6901 JSON pointer of the field, "" for the whole file
  /// \param message what is wrong, quoting the value
  InputError(std::string file, std::string pointer, std::string message);

  const std::string& file() const noexcept { return file_; }
  const std::string& pointer() const noexcept { return pointer_; }
  const std::string& message() const noexcept { return message_; }

 private:
  std::string file_, pointer_, message_;
};

/// Formats "file: pointer: message" (the pointer part omitted when empty).
std::string format_input_error(const std::string& file, const std::string& pointer,
                               const std::string& message);

}  // namespace teamgrasp::formats
