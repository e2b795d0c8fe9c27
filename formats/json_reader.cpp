#include "formats/detail/json_reader.hpp"

#include <cmath>
#include <fstream>
#include <sstream>

namespace teamgrasp::formats::detail {

nlohmann::json read_json_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "", "cannot open file");
  std::stringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw InputError(path, "", "read error");
  try {
    return nlohmann::json::parse(ss.str());
  } catch (const nlohmann::json::parse_error& e) {
    // e.byte is the 1-based offset of the error; turn it into line:column.
    const std::string text = ss.str();
    std::size_t line = 1, col = 1;
    for (std::size_t i = 0; i + 1 < e.byte && i < text.size(); ++i) {
      if (text[i] == '\n') { ++line; col = 1; } else { ++col; }
    }
    throw InputError(path, "", "invalid JSON at line " + std::to_string(line) + ", column " +
                                   std::to_string(col));
  }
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
  std::string s = v_->dump();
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
  return v_->get<std::int64_t>();
}

}  // namespace teamgrasp::formats::detail
