#pragma once
/// \file Internal: typed access to a parsed JSON document that reports every
/// error as an InputError naming the file and the JSON pointer of the field.
/// Not API; nlohmann-json stays inside the few .cpp files that include this.
#include <nlohmann/json.hpp>

#include <array>
#include <cstdint>
#include <initializer_list>
#include <optional>
#include <string>
#include <vector>

#include "formats/error.hpp"
#include "formats/input_file.hpp"

namespace teamgrasp::formats::detail {

/// Structural limits checked before a document is built (formats/README.md, "Limits").
struct JsonLimits {
  std::size_t max_depth = limits::kJsonDepth;
  std::size_t max_array = limits::kJsonArray;
  std::size_t max_object_keys = limits::kJsonObjectKeys;
};

/// Parses JSON text: UTF-8, nesting depth, array and object sizes and
/// duplicate keys are checked first by a SAX pass (no recursion, nothing built);
/// throws InputError naming `path`, the pointer and the line and column.
nlohmann::json parse_json_text(const std::string& text, const std::string& path, const JsonLimits& limits = {});

/// Reads a whole JSON file (check_input_file's checks, at most max_bytes) and
/// parses it as above; throws InputError on I/O, limit or syntax errors.
nlohmann::json read_json_file(const std::string& path, const std::string& what = "a problem file",
                              std::uint64_t max_bytes = limits::kProblemFileBytes, const JsonLimits& limits = {});

/// A view of one JSON value at a known pointer inside a known file.
class JsonReader {
 public:
  JsonReader(const nlohmann::json& value, std::string file, std::string pointer)
      : v_(&value), file_(std::move(file)), ptr_(std::move(pointer)) {}

  const std::string& file() const { return file_; }
  const std::string& pointer() const { return ptr_; }
  const nlohmann::json& raw() const { return *v_; }

  [[noreturn]] void fail(const std::string& message) const;
  /// The value as JSON text, shortened for messages.
  std::string quoted() const;

  bool is_object() const { return v_->is_object(); }
  bool has(const std::string& key) const { return v_->is_object() && v_->contains(key); }
  /// Required member of an object.
  JsonReader at(const std::string& key) const;
  /// Optional member of an object.
  std::optional<JsonReader> find(const std::string& key) const;
  /// Element of an array.
  JsonReader at(std::size_t i) const;
  /// Requires an object whose keys are all in `allowed`.
  void expect_object(std::initializer_list<const char*> allowed) const;
  /// Requires an array (optionally of an exact size) and returns its size.
  std::size_t array_size(std::optional<std::size_t> exact = std::nullopt) const;
  /// Keys of an object in document order of nlohmann (sorted).
  std::vector<std::string> keys() const;

  std::string as_string() const;
  bool as_bool() const;
  double as_number() const;
  /// A number > 0.
  double as_positive() const;
  /// A number >= 0.
  double as_nonnegative() const;
  std::int64_t as_int() const;
  /// An integer 0..2^64-1 (a seed: every value the writer may have written).
  std::uint64_t as_uint64() const;
  template <std::size_t N>
  std::array<double, N> as_numbers() const {
    array_size(N);
    std::array<double, N> out{};
    for (std::size_t i = 0; i < N; ++i) out[i] = at(i).as_number();
    return out;
  }

 private:
  const nlohmann::json* v_;
  std::string file_, ptr_;
};

/// Escapes a key for use in a JSON pointer (RFC 6901).
std::string escape_pointer_token(const std::string& key);

}  // namespace teamgrasp::formats::detail
