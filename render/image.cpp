// PNG encoding and decoding (libpng) and text labels (FreeType, DejaVu Sans).
#include <ft2build.h>
#include FT_FREETYPE_H
#include <png.h>

#include <algorithm>
#include <csetjmp>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <stdexcept>

#include "render/raytrace.hpp"

namespace teamgrasp::render {

// ---- PNG -------------------------------------------------------------------

namespace {
void png_append(png_structp png, png_bytep data, png_size_t n) {
  auto* out = static_cast<std::vector<std::uint8_t>*>(png_get_io_ptr(png));
  out->insert(out->end(), data, data + n);
}
void png_flush_nothing(png_structp) {}

struct ReadCursor {
  const std::vector<std::uint8_t>* bytes;
  std::size_t at = 0;
};
void png_take(png_structp png, png_bytep data, png_size_t n) {
  auto* c = static_cast<ReadCursor*>(png_get_io_ptr(png));
  if (c->at + n > c->bytes->size()) png_error(png, "truncated PNG");
  std::memcpy(data, c->bytes->data() + c->at, n);
  c->at += n;
}
}  // namespace

std::vector<std::uint8_t> encode_png(const Image& img) {
  std::vector<std::uint8_t> out;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info) throw std::runtime_error("libpng: out of memory");
  std::vector<png_bytep> rows(img.height);
  for (int y = 0; y < img.height; ++y) rows[y] = const_cast<png_bytep>(img.at(0, y));
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    throw std::runtime_error("libpng: cannot encode the picture");
  }
  png_set_write_fn(png, &out, png_append, png_flush_nothing);
  png_set_IHDR(png, info, img.width, img.height, 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_set_compression_level(png, 6);
  png_write_info(png, info);
  png_write_image(png, rows.data());
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return out;
}

Image decode_png(const std::vector<std::uint8_t>& bytes) {
  if (bytes.size() < 8 || png_sig_cmp(bytes.data(), 0, 8)) throw std::runtime_error("not a PNG file");
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info) throw std::runtime_error("libpng: out of memory");
  ReadCursor cursor{&bytes, 0};
  Image* img = new Image();
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    delete img;
    throw std::runtime_error("libpng: cannot decode the PNG");
  }
  png_set_read_fn(png, &cursor, png_take);
  png_read_png(png, info,
               PNG_TRANSFORM_STRIP_16 | PNG_TRANSFORM_PACKING | PNG_TRANSFORM_EXPAND | PNG_TRANSFORM_STRIP_ALPHA |
                   PNG_TRANSFORM_GRAY_TO_RGB,
               nullptr);
  const int w = static_cast<int>(png_get_image_width(png, info)), h = static_cast<int>(png_get_image_height(png, info));
  png_bytepp rows = png_get_rows(png, info);
  *img = Image(w, h);
  for (int y = 0; y < h; ++y) std::memcpy(img->at(0, y), rows[y], 3 * static_cast<std::size_t>(w));
  png_destroy_read_struct(&png, &info, nullptr);
  Image out = std::move(*img);
  delete img;
  return out;
}

// ---- text --------------------------------------------------------------------

namespace {

std::mutex font_mutex;

std::string find_font() {
  if (const char* env = std::getenv("TEAMGRASP_FONT"); env && *env && std::filesystem::is_regular_file(env)) return env;
  for (const char* p : {"/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf", "/usr/share/fonts/dejavu/DejaVuSans.ttf",
                        "/usr/share/fonts/TTF/DejaVuSans.ttf"})
    if (std::filesystem::is_regular_file(p)) return p;
  return "";
}

struct Font {
  FT_Library lib = nullptr;
  FT_Face face = nullptr;
  std::string path;
  Font() {
    path = find_font();
    if (path.empty() || FT_Init_FreeType(&lib)) return;
    if (FT_New_Face(lib, path.c_str(), 0, &face)) face = nullptr;
  }
  ~Font() {
    if (face) FT_Done_Face(face);
    if (lib) FT_Done_FreeType(lib);
  }
};

Font& font() {
  static Font f;
  return f;
}

/// Unicode code points of UTF-8 text (invalid bytes become '?').
std::vector<char32_t> decode_utf8(const std::string& s) {
  std::vector<char32_t> out;
  for (std::size_t i = 0; i < s.size();) {
    const unsigned char c = s[i];
    int n = c < 0x80 ? 0 : (c >> 5) == 6 ? 1 : (c >> 4) == 14 ? 2 : (c >> 3) == 30 ? 3 : -1;
    if (n < 0 || i + n >= s.size() + (n == 0 ? 1 : 0)) {
      out.push_back('?');
      ++i;
      continue;
    }
    char32_t cp = n == 0 ? c : c & (0x3F >> n);
    bool ok = true;
    for (int k = 1; k <= n; ++k) {
      if (i + k >= s.size() || (static_cast<unsigned char>(s[i + k]) >> 6) != 2) {
        ok = false;
        break;
      }
      cp = (cp << 6) | (static_cast<unsigned char>(s[i + k]) & 0x3F);
    }
    out.push_back(ok ? cp : U'?');
    i += ok ? n + 1 : 1;
  }
  return out;
}

/// Walks the glyphs of `text`; draw(bitmap, left, top) for each when `draw` is set.
template <class F>
int layout(const std::string& text, int px, F&& draw) {
  Font& f = font();
  if (!f.face) return 0;
  FT_Set_Pixel_Sizes(f.face, 0, static_cast<FT_UInt>(px));
  int pen = 0;
  for (char32_t cp : decode_utf8(text)) {
    if (FT_Load_Char(f.face, cp, FT_LOAD_RENDER)) continue;
    const FT_GlyphSlot g = f.face->glyph;
    draw(g->bitmap, pen + g->bitmap_left, static_cast<int>(f.face->size->metrics.ascender >> 6) - g->bitmap_top);
    pen += static_cast<int>(g->advance.x >> 6);
  }
  return pen;
}

}  // namespace

std::string label_font() {
  std::lock_guard<std::mutex> lock(font_mutex);
  return font().face ? font().path : "";
}

int text_width(const std::string& text, int px) {
  std::lock_guard<std::mutex> lock(font_mutex);
  return layout(text, px, [](const FT_Bitmap&, int, int) {});
}

int draw_text(Image& img, int x, int y, const std::string& text, int px, const Colour& colour, bool boxed) {
  std::lock_guard<std::mutex> lock(font_mutex);
  const int w = layout(text, px, [](const FT_Bitmap&, int, int) {});
  if (w == 0) return 0;
  if (boxed) {
    for (int yy = std::max(0, y); yy < std::min(img.height, y + px + 6); ++yy)
      for (int xx = std::max(0, x); xx < std::min(img.width, x + w + 8); ++xx) {
        std::uint8_t* p = img.at(xx, yy);
        for (int k = 0; k < 3; ++k) p[k] = static_cast<std::uint8_t>((p[k] * 64 + 255 * 192) / 256);
      }
  }
  const int ox = x + (boxed ? 4 : 0), oy = y + (boxed ? 2 : 0);
  const std::uint8_t ink[3] = {static_cast<std::uint8_t>(colour.r * 255), static_cast<std::uint8_t>(colour.g * 255),
                               static_cast<std::uint8_t>(colour.b * 255)};
  layout(text, px, [&](const FT_Bitmap& b, int left, int top) {
    for (unsigned r = 0; r < b.rows; ++r)
      for (unsigned c = 0; c < b.width; ++c) {
        const int xx = ox + left + static_cast<int>(c), yy = oy + top + static_cast<int>(r);
        if (xx < 0 || yy < 0 || xx >= img.width || yy >= img.height) continue;
        const unsigned a = b.buffer[r * b.pitch + c];
        std::uint8_t* p = img.at(xx, yy);
        for (int k = 0; k < 3; ++k) p[k] = static_cast<std::uint8_t>((p[k] * (255 - a) + ink[k] * a) / 255);
      }
  });
  return w + (boxed ? 8 : 0);
}

}  // namespace teamgrasp::render
