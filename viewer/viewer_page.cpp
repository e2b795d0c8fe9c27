#include "viewer/viewer_page.hpp"

#include <stdexcept>

#include "viewer/viewer_assets.hpp"

namespace teamgrasp::viewer {

std::string_view three_version() { return assets::three_version; }
std::string_view bundle_script() { return assets::bundle(); }
std::string_view page_template() { return assets::page_template(); }

std::string base64(const std::uint8_t* data, std::size_t size) {
  static constexpr char kDigits[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((size + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 3 <= size; i += 3) {
    const std::uint32_t v = std::uint32_t(data[i]) << 16 | std::uint32_t(data[i + 1]) << 8 | data[i + 2];
    out += kDigits[v >> 18 & 63];
    out += kDigits[v >> 12 & 63];
    out += kDigits[v >> 6 & 63];
    out += kDigits[v & 63];
  }
  if (size - i == 1) {
    const std::uint32_t v = std::uint32_t(data[i]) << 16;
    out += kDigits[v >> 18 & 63];
    out += kDigits[v >> 12 & 63];
    out += "==";
  } else if (size - i == 2) {
    const std::uint32_t v = std::uint32_t(data[i]) << 16 | std::uint32_t(data[i + 1]) << 8;
    out += kDigits[v >> 18 & 63];
    out += kDigits[v >> 12 & 63];
    out += kDigits[v >> 6 & 63];
    out += '=';
  }
  return out;
}

namespace {
bool starts_with_icase(std::string_view text, std::size_t at, std::string_view lower) {
  if (text.size() - at < lower.size()) return false;
  for (std::size_t k = 0; k < lower.size(); ++k) {
    char c = text[at + k];
    if (c >= 'A' && c <= 'Z') c = char(c - 'A' + 'a');
    if (c != lower[k]) return false;
  }
  return true;
}
}  // namespace

std::string escape_script_text(std::string_view text) {
  std::string out;
  out.reserve(text.size() + 64);
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '<' && starts_with_icase(text, i, "</script")) {
      out += "<\\/";
      ++i;  // the '/' is written above; the name follows as it is
    } else if (c == '<' && starts_with_icase(text, i, "<!--")) {
      out += "\\x3C";
    } else {
      out += c;
    }
  }
  return out;
}

std::string escape_json_text(std::string_view json) {
  std::string out;
  out.reserve(json.size() + 16);
  for (const char c : json) {
    if (c == '<') out += "\\u003c";
    else out += c;
  }
  return out;
}

std::string escape_html(std::string_view text) {
  std::string out;
  out.reserve(text.size() + 16);
  for (const char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string page(const std::string& title, const std::vector<std::uint8_t>& glb, const std::string& metadata_json) {
  const std::string_view tpl = assets::page_template();
  const std::string html_title = escape_html(title);
  const std::string meta = escape_script_text(escape_json_text(metadata_json));
  const std::string data = base64(glb.data(), glb.size());
  const std::string script = escape_script_text(assets::bundle());
  struct Slot {
    std::string_view marker;
    const std::string* text;
    int seen = 0;
  };
  Slot slots[] = {{"@@TEAMGRASP_TITLE@@", &html_title},
                  {"@@TEAMGRASP_METADATA@@", &meta},
                  {"@@TEAMGRASP_GLB@@", &data},
                  {"@@TEAMGRASP_SCRIPT@@", &script}};
  std::string out;
  out.reserve(tpl.size() + meta.size() + data.size() + script.size() + 2 * html_title.size());
  // One pass over the template only: inlined texts are never scanned for markers.
  std::size_t pos = 0;
  while (pos < tpl.size()) {
    const std::size_t at = tpl.find("@@TEAMGRASP_", pos);
    if (at == std::string_view::npos) {
      out.append(tpl.substr(pos));
      break;
    }
    out.append(tpl.substr(pos, at - pos));
    bool matched = false;
    for (auto& s : slots)
      if (tpl.substr(at, s.marker.size()) == s.marker) {
        out += *s.text;
        ++s.seen;
        pos = at + s.marker.size();
        matched = true;
        break;
      }
    if (!matched) throw std::logic_error("viewer template: unknown marker at byte " + std::to_string(at));
  }
  for (const auto& s : slots)
    if (s.seen == 0) throw std::logic_error("viewer template: no " + std::string(s.marker));
  return out;
}

}  // namespace teamgrasp::viewer
