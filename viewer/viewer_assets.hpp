#pragma once
/// \file Internal: the files built into teamgrasp_viewer (viewer_assets.cpp.in,
/// generated into the build folder; the bytes are included with .incbin).
#include <string_view>

namespace teamgrasp::viewer::assets {

extern const char* const three_version;
/// viewer/template.html.
std::string_view page_template();
/// The minified IIFE bundle of viewer/src/viewer.js with three.js.
std::string_view bundle();

}  // namespace teamgrasp::viewer::assets
