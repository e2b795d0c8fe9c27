#include "formats/detail/json_reader.hpp"

#include <cmath>
#include <cstdint>
#include <fstream>
#include <set>
#include <sstream>

#include "formats/input_file.hpp"

namespace teamgrasp::formats::detail {

namespace {

// A SAX pass over the text before the document is built: it stops at the
// first value nested deeper than the limit (so that nothing deep is ever
// built, destroyed or dumped recursively), an array or object over its size
// limit, a duplicate key (nlohmann would keep the last silently) or a syntax
// error, and knows the JSON pointer of each.
class LimitSax {
 public:
  using json = nlohmann::json;
  using number_integer_t = json::number_integer_t;
  using number_unsigned_t = json::number_unsigned_t;
  using number_float_t = json::number_float_t;
  using string_t = json::string_t;
  using binary_t = json::binary_t;

  explicit LimitSax(const JsonLimits& l) : limits_(l) {}

  bool null() { return value(); }
  bool boolean(bool) { return value(); }
  bool number_integer(number_integer_t) { return value(); }
  bool number_unsigned(number_unsigned_t) { return value(); }
  bool number_float(number_float_t, const string_t&) { return value(); }
  bool string(string_t&) { return value(); }
  bool binary(binary_t&) { return value(); }
  bool start_object(std::size_t) { return open(false); }
  bool key(string_t& k) {
    Frame& f = stack_.back();
    f.key = k;
    if (!f.keys.insert(k).second) return error(pointer(), "duplicate key \"" + printable(k) + "\" (each key may appear once in an object)");
    if (f.keys.size() > limits_.max_object_keys)
      return error(pointer(), "an object with more than " + std::to_string(limits_.max_object_keys) + " members");
    return true;
  }
  bool end_object() {
    stack_.pop_back();
    return true;
  }
  bool start_array(std::size_t) { return open(true); }
  bool end_array() {
    stack_.pop_back();
    return true;
  }
  bool parse_error(std::size_t byte, const std::string&, const nlohmann::detail::exception& e) {
    syntax_ = true;
    byte_ = byte;
    std::string m = e.what();
    // "[json.exception.parse_error.101] parse error at line 1, column 2: syntax error ..."
    if (const auto c = m.find("]"); c != std::string::npos) m = m.substr(c + 1);
    if (const auto c = m.find(": "); c != std::string::npos && m.find("parse error") != std::string::npos) m = m.substr(c + 2);
    while (!m.empty() && m.front() == ' ') m.erase(0, 1);
    message_ = printable(m, 300);
    if (e.id == 406) message_ = "a number out of range (" + message_ + "; numbers are finite, |x| < 1.8e308)";
    pointer_ = pointer(true);
    return false;
  }

  bool syntax() const { return syntax_; }
  std::size_t byte() const { return byte_; }
  const std::string& message() const { return message_; }
  const std::string& where() const { return pointer_; }

 private:
  struct Frame {
    bool array = false;
    std::size_t count = 0;  // arrays: elements begun so far
    std::string key;        // objects: the current key
    std::set<std::string> keys;
  };

  // Every value begins an element of the enclosing array, if any.
  bool value() {
    if (!stack_.empty() && stack_.back().array) {
      Frame& f = stack_.back();
      if (++f.count > limits_.max_array) {
        std::string p = pointer();
        return error(p.substr(0, p.rfind('/')), "an array of more than " + std::to_string(limits_.max_array) + " elements");
      }
    }
    return true;
  }
  bool open(bool array) {
    if (!value()) return false;
    if (stack_.size() >= limits_.max_depth)
      return error(pointer(), "arrays and objects nested deeper than " + std::to_string(limits_.max_depth) + " levels");
    stack_.push_back(Frame{array, 0, {}, {}});
    return true;
  }
  // The pointer of the value being read (of the last element begun in an array).
  // With `next`, an array's next element (a syntax error comes before the value begins).
  std::string pointer(bool next = false) const {
    std::string p;
    for (std::size_t i = 0; i < stack_.size(); ++i) {
      const Frame& f = stack_[i];
      if (p.size() > 200) return p + "/...";
      const bool last = i + 1 == stack_.size();
      p += '/';
      if (f.array) p += std::to_string(next && last ? f.count : (f.count == 0 ? 0 : f.count - 1));
      else p += escape_pointer_token(f.key);
    }
    return p;
  }
  bool error(std::string where, std::string message) {
    pointer_ = std::move(where);
    message_ = std::move(message);
    return false;
  }

  JsonLimits limits_;
  std::vector<Frame> stack_;
  bool syntax_ = false;
  std::size_t byte_ = 0;
  std::string message_, pointer_;
};

}  // namespace

nlohmann::json parse_json_text(const std::string& text, const std::string& path, const JsonLimits& limits) {
  LimitSax sax(limits);
  bool ok = false;
  try {
    ok = nlohmann::json::sax_parse(text, &sax, nlohmann::json::input_format_t::json, true, false);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path, "", std::string("invalid JSON: ") + printable(e.what(), 300));
  }
  if (!ok) {
    if (sax.syntax()) {
      // The byte is 1-based, one past the offending character.
      const std::size_t at = sax.byte() > 0 ? sax.byte() - 1 : 0;
      // The pointer goes after the position: the value at it could not be read.
      throw InputError(path, "", "invalid JSON at " + line_column(text, at) +
                                     (sax.where().empty() ? std::string() : " (in " + sax.where() + ")") + ": " + sax.message());
    }
    throw InputError(path, sax.where(), sax.message());
  }
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path, "", std::string("invalid JSON: ") + printable(e.what(), 300));
  }
}

nlohmann::json read_json_file(const std::string& path, const std::string& what, std::uint64_t max_bytes,
                              const JsonLimits& limits) {
  return parse_json_text(read_input_file(path, what, max_bytes), path, limits);
}

std::string escape_pointer_token(const std::string& key) {
  std::string out;
  for (char c : key) {
    if (c == '~') out += "~0";
    else if (c == '/') out += "~1";
    else out += c;
  }
  return out;
}

void JsonReader::fail(const std::string& message) const { throw InputError(file_, ptr_, message); }

std::string JsonReader::quoted() const {
  std::string s = v_->dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  if (s.size() > 80) s = s.substr(0, 77) + "...";
  return s;
}

namespace {
const char* type_name(const nlohmann::json& j) {
  if (j.is_null()) return "null";
  if (j.is_boolean()) return "a boolean";
  if (j.is_number()) return "a number";
  if (j.is_string()) return "a string";
  if (j.is_array()) return "an array";
  return "an object";
}
}  // namespace

JsonReader JsonReader::at(const std::string& key) const {
  if (!v_->is_object()) fail("expected an object, got " + std::string(type_name(*v_)) + " " + quoted());
  auto it = v_->find(key);
  if (it == v_->end()) fail("missing required field \"" + key + "\"");
  return JsonReader(*it, file_, ptr_ + "/" + escape_pointer_token(key));
}

std::optional<JsonReader> JsonReader::find(const std::string& key) const {
  if (!v_->is_object()) fail("expected an object, got " + std::string(type_name(*v_)) + " " + quoted());
  auto it = v_->find(key);
  if (it == v_->end()) return std::nullopt;
  return JsonReader(*it, file_, ptr_ + "/" + escape_pointer_token(key));
}

JsonReader JsonReader::at(std::size_t i) const {
  if (!v_->is_array() || i >= v_->size()) fail("missing array element " + std::to_string(i));
  return JsonReader((*v_)[i], file_, ptr_ + "/" + std::to_string(i));
}

void JsonReader::expect_object(std::initializer_list<const char*> allowed) const {
  if (!v_->is_object()) fail("expected an object, got " + std::string(type_name(*v_)) + " " + quoted());
  for (auto it = v_->begin(); it != v_->end(); ++it) {
    bool ok = false;
    for (const char* a : allowed) ok = ok || it.key() == a;
    if (!ok) {
      std::string list;
      for (const char* a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
      throw InputError(file_, ptr_ + "/" + escape_pointer_token(it.key()),
                       "unknown field \"" + it.key() + "\" (expected one of: " + list + ")");
    }
  }
}

std::size_t JsonReader::array_size(std::optional<std::size_t> exact) const {
  if (!v_->is_array()) fail("expected an array, got " + std::string(type_name(*v_)) + " " + quoted());
  if (exact && v_->size() != *exact)
    fail("expected an array of " + std::to_string(*exact) + " elements, got " +
         std::to_string(v_->size()) + ": " + quoted());
  return v_->size();
}

std::vector<std::string> JsonReader::keys() const {
  if (!v_->is_object()) fail("expected an object, got " + std::string(type_name(*v_)) + " " + quoted());
  std::vector<std::string> out;
  for (auto it = v_->begin(); it != v_->end(); ++it) out.push_back(it.key());
  return out;
}

std::string JsonReader::as_string() const {
  if (!v_->is_string()) fail("expected a string, got " + std::string(type_name(*v_)) + " " + quoted());
  return v_->get<std::string>();
}

bool JsonReader::as_bool() const {
  if (!v_->is_boolean()) fail("expected true or false, got " + std::string(type_name(*v_)) + " " + quoted());
  return v_->get<bool>();
}

double JsonReader::as_number() const {
  if (!v_->is_number()) fail("expected a number, got " + std::string(type_name(*v_)) + " " + quoted());
  const double d = v_->get<double>();
  if (!std::isfinite(d)) fail("expected a finite number, got " + quoted());
  return d;
}

double JsonReader::as_positive() const {
  const double d = as_number();
  if (!(d > 0)) fail("expected a number > 0, got " + quoted());
  return d;
}

double JsonReader::as_nonnegative() const {
  const double d = as_number();
  if (!(d >= 0)) fail("expected a number >= 0, got " + quoted());
  return d;
}

std::int64_t JsonReader::as_int() const {
  if (!v_->is_number_integer() && !v_->is_number_unsigned())
    fail("expected an integer, got " + std::string(type_name(*v_)) + " " + quoted());
  if (v_->is_number_unsigned() && v_->get<std::uint64_t>() > static_cast<std::uint64_t>(INT64_MAX))
    fail("integer out of range: " + quoted());
  return v_->get<std::int64_t>();
}

std::uint64_t JsonReader::as_uint64() const {
  if (!v_->is_number_integer() && !v_->is_number_unsigned())
    fail("expected an integer, got " + std::string(type_name(*v_)) + " " + quoted());
  if (!v_->is_number_unsigned() && v_->get<std::int64_t>() < 0) fail("expected an integer >= 0, got " + quoted());
  return v_->get<std::uint64_t>();
}

}  // namespace teamgrasp::formats::detail
