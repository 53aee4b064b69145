// 2D marks over a rendered image (render/image_annotation.h): compositing, discs, FreeType text.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <optional>
#include <string>

#include "render/errors.h"
#include "render/image_annotation.h"

using namespace dqpose;

namespace {

using ::testing::HasSubstr;

render::Image blank(int w, int h) {
  render::Image img;
  img.width = w;
  img.height = h;
  img.rgba.assign(4 * static_cast<std::size_t>(w) * static_cast<std::size_t>(h), 0.0f);
  return img;
}

TEST(ImageAnnotation, RectanglesCompositeOverAndClip) {
  render::Image img = blank(8, 6);
  render::fillRect(img, -2, 1, 3, 3, Eigen::Vector3f(1, 0.5f, 0), 0.5f);
  EXPECT_TRUE(img.pixel(0, 1).isApprox(Eigen::Vector4f(0.5f, 0.25f, 0, 0.5f)));
  EXPECT_TRUE(img.pixel(2, 2).isApprox(Eigen::Vector4f(0.5f, 0.25f, 0, 0.5f)));
  EXPECT_EQ(img.pixel(3, 2), Eigen::Vector4f::Zero()) << "x1 is exclusive";
  EXPECT_EQ(img.pixel(0, 0), Eigen::Vector4f::Zero());
  // Over again: alpha = a + (1 - a) alpha.
  render::fillRect(img, 0, 1, 1, 2, Eigen::Vector3f(0, 0, 1), 0.5f);
  EXPECT_TRUE(img.pixel(0, 1).isApprox(Eigen::Vector4f(0.25f, 0.125f, 0.5f, 0.75f)));
  render::fillRect(img, 6, 4, 100, 100, Eigen::Vector3f(1, 1, 1));  // clipped, opaque
  EXPECT_EQ(img.pixel(7, 5), Eigen::Vector4f(1, 1, 1, 1));
}

TEST(ImageAnnotation, DiscsAreCoveredInsideAndRampOverOnePixel) {
  render::Image img = blank(21, 21);
  render::fillDisc(img, 10.5, 10.5, 5.0, Eigen::Vector3f(0, 1, 0));
  EXPECT_FLOAT_EQ(img.pixel(10, 10).w(), 1.0f);
  EXPECT_FLOAT_EQ(img.pixel(13, 10).w(), 1.0f);
  EXPECT_FLOAT_EQ(img.pixel(18, 10).w(), 0.0f);
  EXPECT_FLOAT_EQ(img.pixel(10, 15).w(), 0.5f) << "the pixel centre is on the edge";
  render::fillDisc(img, std::nan(""), 1, 1, Eigen::Vector3f(1, 0, 0));  // ignored
}

class Text : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::optional<std::string> f = render::defaultFontPath();
    if (!f) GTEST_SKIP() << "no DejaVu Sans (fonts-dejavu-core)";
    font_ = *f;
  }
  std::string font_;
};

TEST_F(Text, WidthsAndMetricsAreSane) {
  const render::TextPainter p(font_, 14);
  EXPECT_GT(p.ascent(), 8);
  EXPECT_GT(p.descent(), 1);
  EXPECT_GE(p.lineHeight(), p.ascent() + p.descent() - 1);
  EXPECT_EQ(p.width(""), 0);
  EXPECT_GT(p.width("a"), 3);
  EXPECT_GT(p.width("ab"), p.width("a"));
  EXPECT_GT(p.width("grid 5\u00b0"), p.width("grid 5")) << "UTF-8 degree sign";
  EXPECT_GT(p.width("\xff\xfe"), 0) << "invalid UTF-8 draws the missing-glyph box, no crash";
}

TEST_F(Text, DrawsInsideItsBoxOnly) {
  const render::TextPainter p(font_, 16);
  render::Image img = blank(80, 40);
  const std::string text = "Keys 0.1 s";
  const int x = 5, baseline = 25;
  p.draw(img, x, baseline, text, Eigen::Vector3f(1, 1, 1));
  int inside = 0, outside = 0;
  for (int j = 0; j < img.height; ++j) {
    for (int i = 0; i < img.width; ++i) {
      if (!(img.alpha(i, j) > 0)) continue;
      const bool in_box = i >= x - 1 && i <= x + p.width(text) + 1 &&
                          j >= baseline - p.ascent() - 1 && j <= baseline + p.descent() + 1;
      ++(in_box ? inside : outside);
    }
  }
  EXPECT_GT(inside, 60);
  EXPECT_EQ(outside, 0);
  // Half opacity: no pixel above 0.5.
  render::Image faint = blank(80, 40);
  p.draw(faint, x, baseline, text, Eigen::Vector3f(1, 1, 1), 0.5f);
  float most = 0;
  for (std::size_t i = 3; i < faint.rgba.size(); i += 4) most = std::max(most, faint.rgba[i]);
  EXPECT_GT(most, 0.4f);
  EXPECT_LE(most, 0.5f + 1e-6f);
  // Off the image: clipped, no crash.
  p.draw(img, -30, 2, text, Eigen::Vector3f(1, 0, 0));
  p.draw(img, 70, 60, text, Eigen::Vector3f(1, 0, 0));
}

TEST(ImageAnnotation, BadFontsAreInputErrorsNamingTheFile) {
  auto message = [](const std::string& path, int size) -> std::string {
    try {
      render::TextPainter p(path, size);
    } catch (const render::InputError& e) {
      return e.what();
    }
    return "no error";
  };
  EXPECT_THAT(message("/nonexistent/DejaVuSans.ttf", 12),
              HasSubstr("/nonexistent/DejaVuSans.ttf: cannot read"));
  EXPECT_THAT(message(__FILE__, 12), HasSubstr("cannot read this file as a font"));
  if (const auto f = render::defaultFontPath()) {
    EXPECT_THAT(message(*f, 3), HasSubstr("6..512"));
  }
}

TEST(ImageAnnotation, DqposeFontOverridesTheDefaultFont) {
  const char* old = std::getenv("DQPOSE_FONT");
  const std::string saved = old ? old : "";
  ::setenv("DQPOSE_FONT", "/some/where/font.ttf", 1);
  EXPECT_EQ(render::defaultFontPath(), std::optional<std::string>("/some/where/font.ttf"));
  if (old) {
    ::setenv("DQPOSE_FONT", saved.c_str(), 1);
  } else {
    ::unsetenv("DQPOSE_FONT");
  }
}

}  // namespace
