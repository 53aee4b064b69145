// Golden images: small references in tests/data/golden for a mesh (spot), a point cloud, motion
// blur and the trajectory overlay, and the harness itself (golden_compare.h: tolerances per
// channel and per image, diff images, DQPOSE_UPDATE_GOLDEN=1 / DQPOSE_GOLDEN_DIR).
// The renders are deterministic: on one machine the regenerated files are byte-identical.
#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "golden_compare.h"
#include "render/image_output.h"
#include "render/point_cloud.h"
#include "render/renderer.h"
#include "render_testing.h"

using namespace dqpose;

namespace {

using test::compareWithReference;
using test::Comparison;
using test::expectMatchesGolden;

/// A 64x48 8-bit RGBA test card: a gradient with a square, opaque but for the transparent
/// columns x >= 48.
OIIO::ImageBuf testCard() {
  OIIO::ImageBuf buf(OIIO::ImageSpec(64, 48, 4, OIIO::TypeDesc::UINT8));
  for (int y = 0; y < 48; ++y) {
    for (int x = 0; x < 64; ++x) {
      const bool square = x >= 20 && x < 40 && y >= 12 && y < 32;
      const float px[4] = {x / 63.0f, y / 47.0f, square ? 0.8f : 0.2f, x < 48 ? 1.0f : 0.0f};
      buf.setpixel(x, y, px);
    }
  }
  return buf;
}

/// testCard with `count` pixels (x0 + k, k), k < count, changed by `delta_255` / 255 in green.
std::string writeCard(const test::ScratchDir& dir, const std::string& name, int count,
                      int delta_255, int x0 = 0) {
  OIIO::ImageBuf buf = testCard();
  for (int k = 0; k < count; ++k) {
    float px[4];
    buf.getpixel(x0 + k, k, px);
    px[1] = std::min(1.0f, px[1] + static_cast<float>(delta_255) / 255.0f);
    if (px[1] == 1.0f) px[1] = 1.0f - static_cast<float>(delta_255) / 255.0f;
    buf.setpixel(x0 + k, k, px);
  }
  const std::string path = dir.file(name + ".png");
  EXPECT_TRUE(buf.write(path)) << buf.geterror();
  return path;
}

TEST(GoldenHarness, ToleranceIsPerChannelAndPerImage) {
  // 64 x 48 = 3072 pixels: 0.1 % allows 3 failing pixels; a channel fails above 0.016 (4.08 / 255).
  test::ScratchDir dir;
  const std::string reference = writeCard(dir, "reference", 0, 0);
  const std::string diff = dir.file("diff.png");
  EXPECT_TRUE(compareWithReference(writeCard(dir, "same", 0, 0), reference, diff).ok);
  const Comparison small =
      compareWithReference(writeCard(dir, "small", 40, 4), reference, diff);  // 4 / 255 < 0.016
  EXPECT_TRUE(small.ok) << small.error;
  EXPECT_EQ(small.nfail, 0u);
  const Comparison three =
      compareWithReference(writeCard(dir, "three", 3, 5), reference, diff);  // 5 / 255 > 0.016
  EXPECT_TRUE(three.ok) << three.error;
  EXPECT_EQ(three.nfail, 3u);
  EXPECT_FALSE(std::filesystem::exists(diff)) << "no diff image when the comparison passes";
  const Comparison four = compareWithReference(writeCard(dir, "four", 4, 5), reference, diff);
  EXPECT_FALSE(four.ok);
  EXPECT_EQ(four.error, "");
  EXPECT_EQ(four.nfail, 4u);
  // Colour where alpha is 0 is invisible: OpenImageIO reads PNG premultiplied, so it never counts.
  const Comparison hidden =
      compareWithReference(writeCard(dir, "hidden", 10, 60, 50), reference, diff);
  EXPECT_TRUE(hidden.ok) << hidden.error;
  EXPECT_EQ(hidden.nfail, 0u);
}

TEST(GoldenHarness, FailureWritesAnAmplifiedDiffImage) {
  test::ScratchDir dir;
  const std::string reference = writeCard(dir, "reference", 0, 0);
  const std::string diff = dir.file("diff.png");
  const Comparison c = compareWithReference(writeCard(dir, "bad", 10, 8), reference, diff);
  ASSERT_FALSE(c.ok);
  ASSERT_TRUE(std::filesystem::exists(diff));
  OIIO::ImageBuf d(diff);
  ASSERT_TRUE(d.read()) << d.geterror();
  EXPECT_EQ(d.spec().width, 64);
  EXPECT_EQ(d.spec().height, 48);
  EXPECT_EQ(d.spec().nchannels, 4);
  // The changed pixels show 16 x 8 / 255 in green, the others nothing; alpha is opaque.
  for (int y = 0; y < 48; ++y) {
    for (int x = 0; x < 64; ++x) {
      float px[4];
      d.getpixel(x, y, px);
      const bool changed = x < 10 && y == x;
      EXPECT_NEAR(px[1], changed ? 16.0f * 8.0f / 255.0f : 0.0f, 1.5f / 255.0f) << x << "," << y;
      EXPECT_EQ(px[0], 0.0f);
      EXPECT_EQ(px[3], 1.0f);
    }
  }
  // A size mismatch is an error, not a diff.
  OIIO::ImageBuf small(OIIO::ImageSpec(8, 8, 4, OIIO::TypeDesc::UINT8));
  ASSERT_TRUE(small.write(dir.file("small.png")));
  const Comparison shape =
      compareWithReference(dir.file("small.png"), reference, dir.file("shape_diff.png"));
  EXPECT_FALSE(shape.ok);
  EXPECT_NE(shape.error, "");
}

/// Spot turning and travelling along a bent path in front of a camera that looks down at it.
render::PoseSampler spotPath() {
  return [](double t) {
    render::Pose p;
    p.position =
        Eigen::Vector3d(1.2 * std::sin(1.3 * t), 0.25 * std::sin(2.6 * t), 0.6 * std::cos(1.3 * t));
    p.rotation =
        Eigen::Quaterniond(Eigen::AngleAxisd(1.4 * t, Eigen::Vector3d::UnitY())) *
        Eigen::Quaterniond(Eigen::AngleAxisd(0.3 * std::sin(3 * t), Eigen::Vector3d::UnitX()));
    return p;
  };
}

render::PinholeCamera goldenCamera(int w, int h) {
  render::PinholeCamera c;
  c.width = w;
  c.height = h;
  render::setVerticalFieldOfView(c, 40.0);
  c.world_p_camera = Eigen::Vector3d(0.4, 1.6, 4.6);
  c.world_R_camera = render::lookAtRotation(c.world_p_camera, Eigen::Vector3d(0, 0.1, 0),
                                            Eigen::Vector3d(0, 1, 0));
  return c;
}

double coverage(const render::Image& img) {
  double sum = 0;
  for (std::size_t i = 3; i < img.rgba.size(); i += 4) sum += img.rgba[i];
  return sum / (img.width * img.height);
}

TEST(Golden, SpotMeshShadowsAndAmbientOcclusion) {
  render::RenderSettings s;
  s.camera = goldenCamera(192, 144);
  s.spp = 4;
  s.shading.shadows = true;
  s.shading.ao_samples = 4;
  render::Renderer r(render::loadMesh(test::spotPath()), spotPath(), test::timeline(0, 2, 10), s);
  const render::Image img = r.renderFrame(3);
  EXPECT_GT(coverage(img), 0.05);
  render::OutputOptions out;
  out.background_srgb = Eigen::Vector3f(0.15f, 0.17f, 0.2f);
  expectMatchesGolden("spot_mesh", img, out);
}

TEST(Golden, PointCloudFromXyzText) {
  // A trefoil-knot tube sampled on a regular (u, v) grid, written as XYZ text and read back
  // through the loader; the default radius comes from the point spacing.
  test::ScratchDir dir;
  std::string text = "# trefoil tube\n";
  for (int i = 0; i < 360; ++i) {
    for (int j = 0; j < 12; ++j) {
      const double u = 2 * M_PI * i / 360.0, v = 2 * M_PI * j / 12.0;
      const Eigen::Vector3d c(std::sin(u) + 2 * std::sin(2 * u), std::cos(u) - 2 * std::cos(2 * u),
                              -std::sin(3 * u));
      const Eigen::Vector3d dc(std::cos(u) + 4 * std::cos(2 * u),
                               -std::sin(u) + 4 * std::sin(2 * u), -3 * std::cos(3 * u));
      const Eigen::Vector3d t = dc.normalized();
      const Eigen::Vector3d n = t.cross(Eigen::Vector3d(0, 0, 1)).normalized();
      const Eigen::Vector3d b = t.cross(n);
      const Eigen::Vector3d p = 0.3 * (c + 0.35 * (std::cos(v) * n + std::sin(v) * b));
      char line[96];
      std::snprintf(line, sizeof(line), "%.6f %.6f %.6f\n", p.x(), p.y(), p.z());
      text += line;
    }
  }
  render::PointBody body;
  body.cloud = render::loadPointCloud(dir.write("trefoil.xyz", text));
  ASSERT_EQ(body.cloud.size(), 360u * 12u);
  body.radius = render::defaultPointRadius(body.cloud);
  EXPECT_GT(body.radius, 0.005f);
  EXPECT_LT(body.radius, 0.05f);
  render::RenderSettings s;
  s.camera = goldenCamera(160, 120);
  s.spp = 2;
  render::Renderer r(body,
                     test::constantPose(test::makePose(
                         Eigen::Quaterniond(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitX())),
                         Eigen::Vector3d(0, 0.1, 0))),
                     test::timeline(0, 0, 30), s);
  const render::Image img = r.renderFrame(0);
  EXPECT_GT(coverage(img), 0.05);
  expectMatchesGolden("point_cloud", img, {});
}

TEST(Golden, MotionBlur) {
  render::RenderSettings s;
  s.camera = goldenCamera(160, 120);
  s.spp = 16;
  s.shutter = 1.0;
  const render::PoseSampler fast = [](double t) { return spotPath()(3.0 * t); };
  render::Renderer r(render::loadMesh(test::spotPath()), fast, test::timeline(0, 1, 10), s);
  render::FrameStats stats;
  const render::Image img = r.renderFrame(4, &stats);
  EXPECT_GE(stats.motion_keys, 3);
  // Blur makes partial coverage.
  int partial = 0;
  for (std::size_t i = 3; i < img.rgba.size(); i += 4)
    partial += (img.rgba[i] > 0.05f && img.rgba[i] < 0.95f) ? 1 : 0;
  EXPECT_GT(partial, 300);
  expectMatchesGolden("motion_blur", img, {});
}

TEST(Golden, TrajectoryOverlayAndGhosts) {
  render::RenderSettings s;
  s.camera = goldenCamera(192, 144);
  s.spp = 4;
  s.draw_trajectory = true;
  s.ghosts = 3;
  s.ghost_spacing_s = 0.35;
  s.shading.shadows = true;
  render::Renderer r(render::loadMesh(test::spotPath()), spotPath(), test::timeline(0, 4, 5), s);
  const render::Image img = r.renderFrame(12);
  EXPECT_GT(coverage(img), 0.05);
  render::OutputOptions out;
  out.background_srgb = Eigen::Vector3f(0.95f, 0.95f, 0.95f);
  expectMatchesGolden("trajectory_overlay", img, out);
}

TEST(GoldenDocs, ReadmePicturesAreCopiesOfTheReferences) {
  // README.md shows docs/images/*.png (plots are in docs/images/plots/): each must be the reference
  // of the same name, byte for byte (after regenerating, copy them as the README's "Pictures"
  // section says).
  if (test::updatingGolden()) GTEST_SKIP() << "references are being rewritten";
  const std::filesystem::path docs = test::sourceDir() + "/docs/images";
  int pictures = 0;
  for (const auto& entry : std::filesystem::directory_iterator(docs)) {
    if (entry.path().extension() != ".png") continue;
    ++pictures;
    const std::string name = entry.path().stem().string();
    EXPECT_EQ(test::readBytes(entry.path().string()), test::readBytes(test::goldenPath(name)))
        << entry.path() << " differs from " << test::goldenPath(name) << ": copy the new reference";
  }
  EXPECT_GE(pictures, 6);
}

}  // namespace
