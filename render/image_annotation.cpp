#include "render/image_annotation.h"

#include <ft2build.h>
#include FT_FREETYPE_H

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <vector>

#include "render/errors.h"

namespace dqpose::render {
namespace {

/// "Over" onto one premultiplied pixel.
inline void blend(float* px, const Eigen::Vector3f& rgb, float a) {
  if (!(a > 0.0f)) return;
  a = std::min(a, 1.0f);
  const float keep = 1.0f - a;
  px[0] = a * rgb.x() + keep * px[0];
  px[1] = a * rgb.y() + keep * px[1];
  px[2] = a * rgb.z() + keep * px[2];
  px[3] = a + keep * px[3];
}

inline float* pixelAt(Image& image, int i, int j) {
  return &image.rgba[4 * (static_cast<std::size_t>(j) * static_cast<std::size_t>(image.width) +
                          static_cast<std::size_t>(i))];
}

/// Next code point of a UTF-8 string (advances `i`); U+FFFD for a malformed sequence.
char32_t nextCodePoint(std::string_view s, std::size_t& i) {
  const auto byte = [&](std::size_t k) { return static_cast<unsigned char>(s[k]); };
  const unsigned char b0 = byte(i++);
  if (b0 < 0x80) return b0;
  int extra = 0;
  char32_t cp = 0;
  if ((b0 & 0xE0) == 0xC0) {
    extra = 1;
    cp = b0 & 0x1F;
  } else if ((b0 & 0xF0) == 0xE0) {
    extra = 2;
    cp = b0 & 0x0F;
  } else if ((b0 & 0xF8) == 0xF0) {
    extra = 3;
    cp = b0 & 0x07;
  } else {
    return 0xFFFD;
  }
  for (int k = 0; k < extra; ++k) {
    if (i >= s.size() || (byte(i) & 0xC0) != 0x80) return 0xFFFD;
    cp = (cp << 6) | (byte(i++) & 0x3F);
  }
  return cp;
}

}  // namespace

std::optional<std::string> defaultFontPath() {
  if (const char* env = std::getenv("DQPOSE_FONT"); env && *env) return std::string(env);
  for (const char* candidate :
       {"/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf", "/usr/share/fonts/TTF/DejaVuSans.ttf",
        "/usr/share/fonts/dejavu/DejaVuSans.ttf",
        "/usr/share/fonts/dejavu-sans-fonts/DejaVuSans.ttf"}) {
    std::error_code ec;
    if (std::filesystem::is_regular_file(candidate, ec)) return std::string(candidate);
  }
  return std::nullopt;
}

void fillRect(Image& image, int x0, int y0, int x1, int y1, const Eigen::Vector3f& linear_rgb,
              float opacity) {
  x0 = std::max(x0, 0);
  y0 = std::max(y0, 0);
  x1 = std::min(x1, image.width);
  y1 = std::min(y1, image.height);
  for (int j = y0; j < y1; ++j) {
    for (int i = x0; i < x1; ++i) blend(pixelAt(image, i, j), linear_rgb, opacity);
  }
}

void fillDisc(Image& image, double cx, double cy, double r, const Eigen::Vector3f& linear_rgb,
              float opacity) {
  if (!(r > 0) || !std::isfinite(cx) || !std::isfinite(cy)) return;
  const int i0 = std::max(0, static_cast<int>(std::floor(cx - r - 1)));
  const int i1 = std::min(image.width, static_cast<int>(std::ceil(cx + r + 1)));
  const int j0 = std::max(0, static_cast<int>(std::floor(cy - r - 1)));
  const int j1 = std::min(image.height, static_cast<int>(std::ceil(cy + r + 1)));
  for (int j = j0; j < j1; ++j) {
    for (int i = i0; i < i1; ++i) {
      // Coverage from the distance of the pixel centre to the edge (a one-pixel ramp).
      const double d = std::hypot(i + 0.5 - cx, j + 0.5 - cy);
      const double coverage = std::clamp(r - d + 0.5, 0.0, 1.0);
      if (coverage > 0)
        blend(pixelAt(image, i, j), linear_rgb, opacity * static_cast<float>(coverage));
    }
  }
}

struct TextPainter::Impl {
  FT_Library library = nullptr;
  FT_Face face = nullptr;
  std::string path;

  ~Impl() {
    if (face) FT_Done_Face(face);
    if (library) FT_Done_FreeType(library);
  }

  /// Calls f(glyph slot, pen x in pixels) for each character, pen advanced by the advances
  /// and kerning; returns the final pen position.
  template <typename F>
  int layout(std::string_view utf8, bool render, F&& f) const {
    int pen = 0;
    FT_UInt previous = 0;
    for (std::size_t i = 0; i < utf8.size();) {
      const char32_t cp = nextCodePoint(utf8, i);
      const FT_UInt index = FT_Get_Char_Index(face, static_cast<FT_ULong>(cp));
      if (previous && index && FT_HAS_KERNING(face)) {
        FT_Vector delta{};
        if (FT_Get_Kerning(face, previous, index, FT_KERNING_DEFAULT, &delta) == 0)
          pen += static_cast<int>(delta.x >> 6);
      }
      if (FT_Load_Glyph(face, index, render ? FT_LOAD_RENDER : FT_LOAD_DEFAULT) != 0) continue;
      f(face->glyph, pen);
      pen += static_cast<int>(face->glyph->advance.x >> 6);
      previous = index;
    }
    return pen;
  }
};

TextPainter::TextPainter(const std::string& font_path, int pixel_size)
    : impl_(std::make_unique<Impl>()) {
  impl_->path = font_path;
  if (pixel_size < 6 || pixel_size > 512)
    throw InputError(font_path + ": font size must be 6..512 pixels");
  if (FT_Init_FreeType(&impl_->library) != 0)
    throw RenderError("freetype: cannot initialise the library");
  if (FT_New_Face(impl_->library, font_path.c_str(), 0, &impl_->face) != 0) {
    impl_->face = nullptr;
    throw InputError(font_path + ": cannot read this file as a font");
  }
  if (FT_Set_Pixel_Sizes(impl_->face, 0, static_cast<FT_UInt>(pixel_size)) != 0) {
    throw InputError(font_path + ": the font has no size of " + std::to_string(pixel_size) +
                     " pixels");
  }
}

TextPainter::~TextPainter() = default;

int TextPainter::ascent() const {
  return static_cast<int>((impl_->face->size->metrics.ascender + 63) >> 6);
}
int TextPainter::descent() const {
  return static_cast<int>((-impl_->face->size->metrics.descender + 63) >> 6);
}
int TextPainter::lineHeight() const {
  return static_cast<int>((impl_->face->size->metrics.height + 63) >> 6);
}

int TextPainter::width(std::string_view utf8) const {
  return impl_->layout(utf8, false, [](FT_GlyphSlot, int) {});
}

void TextPainter::draw(Image& image, int x, int y_baseline, std::string_view utf8,
                       const Eigen::Vector3f& linear_rgb, float opacity) const {
  impl_->layout(utf8, true, [&](FT_GlyphSlot glyph, int pen) {
    const FT_Bitmap& bitmap = glyph->bitmap;
    if (bitmap.pixel_mode != FT_PIXEL_MODE_GRAY || bitmap.num_grays < 2) return;
    const int left = x + pen + glyph->bitmap_left;
    const int top = y_baseline - glyph->bitmap_top;
    const float scale = opacity / static_cast<float>(bitmap.num_grays - 1);
    for (unsigned r = 0; r < bitmap.rows; ++r) {
      const int j = top + static_cast<int>(r);
      if (j < 0 || j >= image.height) continue;
      const unsigned char* row = bitmap.buffer + static_cast<std::ptrdiff_t>(r) * bitmap.pitch;
      for (unsigned c = 0; c < bitmap.width; ++c) {
        const int i = left + static_cast<int>(c);
        if (i < 0 || i >= image.width || row[c] == 0) continue;
        blend(pixelAt(image, i, j), linear_rgb, scale * static_cast<float>(row[c]));
      }
    }
  });
}

}  // namespace dqpose::render
