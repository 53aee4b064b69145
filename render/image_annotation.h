// 2D marks drawn over a rendered Image (linear RGB premultiplied by alpha, see renderer.h):
// filled rectangles, anti-aliased discs and text, each composited "over" what is there
// (c = a c_src + (1 - a) c, alpha = a + (1 - a) alpha). Text is rasterized by FreeType
// (anti-aliased coverage, the font's own hinting) from a TrueType font: DejaVu Sans of Debian's
// fonts-dejavu-core unless another file is named. Pixel (i, j) covers [i, i+1) x [j, j+1).
#pragma once

#include <Eigen/Core>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "render/renderer.h"

namespace dqpose::render {

/// The font for annotations: $DQPOSE_FONT when set, else the first of DejaVu Sans' usual
/// locations (Debian's /usr/share/fonts/truetype/dejavu/DejaVuSans.ttf first) that exists;
/// nullopt when there is none.
std::optional<std::string> defaultFontPath();

/// Composites `linear_rgb` at `opacity` over the pixels of [x0, x1) x [y0, y1), clipped to the
/// image.
void fillRect(Image& image, int x0, int y0, int x1, int y1, const Eigen::Vector3f& linear_rgb,
              float opacity = 1.0f);

/// Composites a disc of radius r (pixels) centred at (cx, cy), its edge anti-aliased over one
/// pixel.
void fillDisc(Image& image, double cx, double cy, double r, const Eigen::Vector3f& linear_rgb,
              float opacity = 1.0f);

/// Text of one font at one pixel size (FreeType). Not thread-safe; cheap to keep.
class TextPainter {
 public:
  /// Loads `font_path` at `pixel_size` (6..512 px em height). Throws InputError when FreeType
  /// cannot read the file as a font.
  TextPainter(const std::string& font_path, int pixel_size);
  ~TextPainter();
  TextPainter(const TextPainter&) = delete;
  TextPainter& operator=(const TextPainter&) = delete;

  int ascent() const;      ///< pixels above the baseline (the font's ascender)
  int descent() const;     ///< pixels below the baseline (positive)
  int lineHeight() const;  ///< baseline-to-baseline distance in pixels

  /// Advance width of a UTF-8 string in pixels (kerning included). Invalid UTF-8 bytes and
  /// characters the font lacks count as the font's missing-glyph box.
  int width(std::string_view utf8) const;

  /// Draws a UTF-8 string with its baseline starting at pixel position (x, y_baseline).
  void draw(Image& image, int x, int y_baseline, std::string_view utf8,
            const Eigen::Vector3f& linear_rgb, float opacity = 1.0f) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace dqpose::render
