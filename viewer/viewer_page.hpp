#pragma once
/// \file The self-contained viewer page of `teamgrasp view` (viewer/README.md):
/// viewer/template.html with the three.js bundle (built from viewer/src with
/// npm's esbuild at build time), the plan's .glb (base64) and the viewer
/// metadata (render::viewer_metadata) inlined. The page opens from the file
/// system and needs no network.
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace teamgrasp::viewer {

/// The whole HTML page. `title` is HTML-escaped into <title>; `metadata_json`
/// must be JSON text (it is inlined as-is, with '<' written as \u003c);
/// `glb` goes in base64 into a non-executed <script type="application/octet-stream">.
/// Every inlined text has "</script" and "<!--" escaped.
std::string page(const std::string& title, const std::vector<std::uint8_t>& glb, const std::string& metadata_json);

/// The three.js version the page bundles ("0.187.0").
std::string_view three_version();
/// The bundled script and the template, as built in (for tests and sizes).
std::string_view bundle_script();
std::string_view page_template();

/// Helpers of page(), exposed for the tests.
std::string base64(const std::uint8_t* data, std::size_t size);
/// Text safe to inline in a <script> element: "</script" (any case) becomes
/// "<\/script" and "<!--" becomes "\x3C!--" (same meaning in JS strings,
/// templates and regular expressions).
std::string escape_script_text(std::string_view text);
/// JSON text safe to inline: every '<' as \u003c (it can only occur in strings).
std::string escape_json_text(std::string_view json);
/// &, <, >, " as entities.
std::string escape_html(std::string_view text);

}  // namespace teamgrasp::viewer
