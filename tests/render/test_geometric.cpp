// Geometric checks that need no reference image: silhouettes against analytic projections
// (DESIGN.md pixel-centre rule), the mask centroid along the projected trajectory, motion
// blur along the true path, and determinism (frames alone vs in a sequence, split runs, thread
// counts, stationary blur).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "render/motion_blur.h"
#include "render/renderer.h"
#include "render/sequence.h"
#include "render_testing.h"

using namespace dqpose;

namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

double cross2(const Vector2d& a, const Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

/// Convex hull (counter-clockwise in a y-up sense; orientation is handled by the caller).
std::vector<Vector2d> convexHull(std::vector<Vector2d> p) {
  std::sort(p.begin(), p.end(), [](const Vector2d& a, const Vector2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  std::vector<Vector2d> h(2 * p.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && cross2(h[k - 1] - h[k - 2], p[i] - h[k - 2]) <= 0) --k;
    h[k++] = p[i];
  }
  for (std::size_t i = p.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && cross2(h[k - 1] - h[k - 2], p[i - 1] - h[k - 2]) <= 0) --k;
    h[k++] = p[i - 1];
  }
  h.resize(k - 1);
  return h;
}

/// Signed distance-like value of q to a convex polygon (CCW): > 0 inside, < 0 outside; the
/// magnitude is the distance to the nearest edge line.
double insideness(const std::vector<Vector2d>& hull, const Vector2d& q) {
  double d = 1e300;
  for (std::size_t i = 0; i < hull.size(); ++i) {
    const Vector2d a = hull[i], b = hull[(i + 1) % hull.size()];
    d = std::min(d, cross2(b - a, q - a) / (b - a).norm());
  }
  return d;
}

render::PinholeCamera offsetCamera() {
  render::PinholeCamera c;
  c.width = 160;
  c.height = 120;
  c.fx = 310;
  c.fy = 290;
  c.cx = 77.25;  // off-centre principal point
  c.cy = 63.5;
  c.world_p_camera = Vector3d(0.5, -0.3, -4.0);
  c.world_R_camera =
      render::lookAtRotation(c.world_p_camera, Vector3d(0.25, 0.05, 1.0), Vector3d(0.2, -1.0, 0.1));
  return c;
}

struct MaskCheck {
  int inside = 0, outside = 0, wrong = 0;
};

TEST(Geometric, BoxMaskEqualsItsAnalyticProjection) {
  const Eigen::Vector3f half(0.6f, 0.4f, 0.5f);
  const render::Pose pose =
      test::makePose(Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Vector3d(1, 1, 0.3).normalized())),
                     Vector3d(0.2, 0.1, 1.0));
  render::RenderSettings s;
  s.camera = offsetCamera();
  render::Renderer r(test::boxMesh(half), test::constantPose(pose), test::timeline(0, 0, 30), s);
  const render::Image img = r.renderFrame(0);

  std::vector<Vector2d> corners;
  for (int i = 0; i < 8; ++i) {
    const Vector3d b((i & 1) ? half.x() : -half.x(), (i & 2) ? half.y() : -half.y(),
                     (i & 4) ? half.z() : -half.z());
    const auto uv = s.camera.project(pose.rotation * b + pose.position);
    ASSERT_TRUE(uv.has_value());
    corners.push_back(*uv);
  }
  const std::vector<Vector2d> hull = convexHull(corners);
  ASSERT_GE(hull.size(), 4u);
  MaskCheck c;
  for (int j = 0; j < img.height; ++j) {
    for (int i = 0; i < img.width; ++i) {
      const float a = img.alpha(i, j);
      ASSERT_TRUE(a == 0.0f || a == 1.0f) << "spp 1 alpha must be 0 or 1";
      const double d = insideness(hull, Vector2d(i + 0.5, j + 0.5));  // pixel centre rule
      if (std::abs(d) < 1e-3) continue;  // within a thousandth of a pixel of an edge
      if (d > 0) {
        ++c.inside;
        c.wrong += a == 1.0f ? 0 : 1;
      } else {
        ++c.outside;
        c.wrong += a == 0.0f ? 0 : 1;
      }
    }
  }
  EXPECT_GT(c.inside, 1500);
  EXPECT_GT(c.outside, 5000);
  EXPECT_EQ(c.wrong, 0);
}

TEST(Geometric, SphereMaskEqualsRaySphereTest) {
  // One sphere (a point body) off the body origin, so the body rotation matters too.
  const float radius = 0.45f;
  const Eigen::Vector3f offset(0.3f, -0.2f, 0.1f);
  const render::Pose pose =
      test::makePose(Eigen::Quaterniond(Eigen::AngleAxisd(1.1, Vector3d(0.2, 1, 0).normalized())),
                     Vector3d(0.1, 0.2, 0.8));
  render::RenderSettings s;
  s.camera = offsetCamera();
  render::Renderer r(test::sphereBody(radius, offset), test::constantPose(pose),
                     test::timeline(0, 0, 30), s);
  const render::Image img = r.renderFrame(0);
  const Vector3d centre = pose.rotation * offset.cast<double>() + pose.position;
  MaskCheck c;
  for (int j = 0; j < img.height; ++j) {
    for (int i = 0; i < img.width; ++i) {
      const Vector3d d = s.camera.directionWorld(i + 0.5, j + 0.5);
      const Vector3d oc = centre - s.camera.world_p_camera;
      const double t = d.dot(oc);
      const double dist = std::sqrt(std::max(0.0, oc.squaredNorm() - t * t));
      if (std::abs(dist - radius) < 2e-4) continue;  // ~0.01 px from the silhouette
      const bool hit = t > 0 && dist < radius;
      const float a = img.alpha(i, j);
      (hit ? c.inside : c.outside) += 1;
      c.wrong += (a == (hit ? 1.0f : 0.0f)) ? 0 : 1;
    }
  }
  EXPECT_GT(c.inside, 2000);
  EXPECT_GT(c.outside, 5000);
  EXPECT_EQ(c.wrong, 0);
}

/// Centre of the image ellipse of a sphere (camera-frame centre C, radius r): the conic
/// x^T (C C^T - (|C|^2 - r^2) I) x = 0 on the plane z = 1, centre -A^-1 b, then to pixels.
Vector2d ellipseCentre(const render::PinholeCamera& cam, const Vector3d& c_cam, double r) {
  const Eigen::Matrix3d m =
      c_cam * c_cam.transpose() - (c_cam.squaredNorm() - r * r) * Eigen::Matrix3d::Identity();
  const Vector2d p = -m.topLeftCorner<2, 2>().inverse() * m.topRightCorner<2, 1>();
  return {cam.fx * p.x() + cam.cx, cam.fy * p.y() + cam.cy};
}

TEST(Geometric, MaskCentroidFollowsTheProjectedTrajectory) {
  const double radius = 0.3;
  render::RenderSettings s;
  s.camera = test::camera(128, 96, 120);
  s.spp = 16;
  const render::PoseSampler path = test::circlePath(0.9, 5.0, 2.0, 3.0);
  const render::Timeline tl = test::timeline(0.0, 1.5, 6.0);  // 10 frames
  render::Renderer r(test::sphereBody(static_cast<float>(radius)), path, tl, s);
  ASSERT_EQ(r.frameCount(), 10);
  Vector2d previous(-1, -1);
  for (std::int64_t k = 0; k < r.frameCount(); ++k) {
    const render::Image img = r.renderFrame(k);
    double sum = 0, sx = 0, sy = 0;
    for (int j = 0; j < img.height; ++j) {
      for (int i = 0; i < img.width; ++i) {
        const double a = img.alpha(i, j);
        sum += a;
        sx += a * (i + 0.5);
        sy += a * (j + 0.5);
      }
    }
    ASSERT_GT(sum, 0);
    const Vector2d centroid(sx / sum, sy / sum);
    const Vector3d c_world = path(tl.start_s + k / tl.fps).position;  // t_k = start + k / fps
    const Vector2d expected = ellipseCentre(s.camera, c_world, radius);
    EXPECT_NEAR(centroid.x(), expected.x(), 0.03) << "frame " << k;
    EXPECT_NEAR(centroid.y(), expected.y(), 0.03) << "frame " << k;
    // The projected circle has radius 21.6 px; consecutive frames are 1/3 rad apart.
    if (k > 0) {
      EXPECT_GT((centroid - previous).norm(), 5.0);
    }
    previous = centroid;
  }
}

TEST(Geometric, MotionBlurFollowsTheCurvedPathNotTheChord) {
  // The body origin runs half a circle (radius 20 px on screen) during the shutter of frame 0:
  // angles -90..+90 degrees. Its blur must lie on the arc (through the right-hand point), not on
  // the chord (through the image centre). Two keys would give the chord: shown as a control.
  const double omega = M_PI / 0.1;  // rad/s: 180 degrees in one 0.1 s frame interval
  render::RenderSettings s;
  s.camera = test::camera(96, 96, 100);
  s.spp = 64;
  s.shutter = 1.0;
  const render::Timeline tl = test::timeline(0.0, 1.0, 10.0);
  auto windowAlpha = [](const render::Image& img, int ci, int cj) {
    double sum = 0;
    for (int j = cj - 2; j <= cj + 2; ++j) {
      for (int i = ci - 2; i <= ci + 2; ++i) sum += img.alpha(i, j);
    }
    return sum;
  };
  const int arc_i = 48 + 20, arc_j = 48, chord_i = 48, chord_j = 48;
  {
    render::Renderer r(test::sphereBody(0.15f), test::circlePath(1.0, 5.0, omega, 0.0), tl, s);
    render::FrameStats stats;
    const render::Image img = r.renderFrame(0, &stats);
    EXPECT_GE(stats.motion_keys, 5);
    EXPECT_GT(windowAlpha(img, arc_i, arc_j), 1.0);
    EXPECT_EQ(windowAlpha(img, chord_i, chord_j), 0.0);
    // Every point of the arc inside the shutter is touched.
    for (int deg = -80; deg <= 80; deg += 20) {
      const double a = deg * M_PI / 180.0;
      EXPECT_GT(windowAlpha(img, 48 + static_cast<int>(std::lround(20 * std::cos(a))),
                            48 + static_cast<int>(std::lround(20 * std::sin(a)))),
                0.5)
          << deg << " deg";
    }
  }
  {
    s.motion_keys = 2;  // control: linear interpolation between the shutter ends
    render::Renderer r(test::sphereBody(0.15f), test::circlePath(1.0, 5.0, omega, 0.0), tl, s);
    const render::Image img = r.renderFrame(0);
    EXPECT_GT(windowAlpha(img, chord_i, chord_j), 1.0);
    EXPECT_EQ(windowAlpha(img, arc_i, arc_j), 0.0);
  }
}

TEST(Geometric, SpinningBodyBlursAroundItsAxis) {
  // A sphere 1 m off the body origin, the body spinning 180 degrees about the optical axis
  // during the shutter: the blur is a half ring (quaternion keys), never the straight segment.
  render::RenderSettings s;
  s.camera = test::camera(96, 96, 100);
  s.spp = 64;
  s.shutter = 1.0;
  const double spin = M_PI / 0.1;
  render::Renderer r(test::sphereBody(0.15f, Eigen::Vector3f(1, 0, 0)),
                     test::circlePath(0.0, 5.0, 0.0, spin), test::timeline(0.0, 1.0, 10.0), s);
  const render::Image img = r.renderFrame(0);
  double centre = 0, ring = 0;
  for (int j = 46; j <= 50; ++j) {
    for (int i = 46; i <= 50; ++i) centre += img.alpha(i, j);
  }
  for (int j = 46; j <= 50; ++j) {
    for (int i = 66; i <= 70; ++i) ring += img.alpha(i, j);
  }
  EXPECT_EQ(centre, 0.0);
  EXPECT_GT(ring, 1.0);
}

TEST(Geometric, MotionKeysRefineUntilTheyFollowTheTrajectory) {
  // Straight uniform motion: the minimum number of keys is exact.
  const render::PoseSampler line = [](double t) {
    render::Pose p;
    p.position = Vector3d(2 * t, -t, 0.5);
    return p;
  };
  EXPECT_EQ(render::motionKeys(line, 0.0, 1.0, 1.0, 1e-3).size(),
            static_cast<std::size_t>(render::kMinMotionKeys));
  // A curve needs more keys, and the interpolated keys then stay within tolerance.
  const render::PoseSampler curve = test::circlePath(1.0, 5.0, 3.0, 5.0);
  const std::vector<render::Pose> keys = render::motionKeys(curve, 0.0, 1.0, 0.5, 1e-3);
  EXPECT_GT(keys.size(), 9u);
  EXPECT_LE(keys.size(), static_cast<std::size_t>(render::kMaxMotionKeys));
  double worst = 0;
  for (int i = 0; i <= 1000; ++i) {
    const double u = i / 1000.0;
    const render::Pose a = render::interpolateKeys(keys, u);
    const render::Pose b = curve(u);
    worst = std::max(
        worst, (a.position - b.position).norm() + 0.5 * a.rotation.angularDistance(b.rotation));
  }
  EXPECT_LT(worst, 2e-3);
  // Key signs are aligned for Embree's interpolation.
  for (std::size_t i = 1; i < keys.size(); ++i)
    EXPECT_GE(keys[i - 1].rotation.coeffs().dot(keys[i].rotation.coeffs()), 0);
  // A fixed count is honoured exactly.
  EXPECT_EQ(render::motionKeys(curve, 0.0, 1.0, 0.5, 1e-3, 7).size(), 7u);
}

TEST(Geometric, StationaryBodyWithMotionBlurEqualsNoBlur) {
  const render::Pose pose =
      test::makePose(Eigen::Quaterniond(Eigen::AngleAxisd(0.9, Vector3d(0.3, 1, 0.2).normalized())),
                     Vector3d(0, 0, 3.2));
  render::RenderSettings s;
  s.camera = test::camera(96, 72, 90);
  s.spp = 8;
  s.shading.shadows = true;
  render::Renderer still(render::loadMesh(test::spotPath()), test::constantPose(pose),
                         test::timeline(0, 1, 10), s);
  s.shutter = 1.0;
  render::Renderer blurred(render::loadMesh(test::spotPath()), test::constantPose(pose),
                           test::timeline(0, 1, 10), s);
  render::FrameStats stats;
  const render::Image a = still.renderFrame(3);
  const render::Image b = blurred.renderFrame(3, &stats);
  EXPECT_EQ(stats.motion_keys, render::kMinMotionKeys);  // the blur path was taken
  std::size_t different = 0, covered = 0;
  for (std::size_t p = 0; p < a.rgba.size(); p += 4) {
    covered += a.rgba[p + 3] > 0 ? 1 : 0;
    float diff = 0;
    for (int c = 0; c < 4; ++c)
      diff = std::max(diff, std::abs(a.rgba[p + static_cast<std::size_t>(c)] -
                                     b.rgba[p + static_cast<std::size_t>(c)]));
    different += diff > 1e-4f ? 1 : 0;
  }
  EXPECT_GT(covered, 1000u);
  // Only float rounding of Embree's key interpolation may flip a sample at a silhouette.
  EXPECT_LE(different, a.rgba.size() / 4 / 1000) << different << " pixels differ";
}

TEST(Geometric, ThreadCountDoesNotChangeAPixel) {
  render::RenderSettings s;
  s.camera = test::camera(100, 76, 95);  // partial tiles at the right and bottom
  s.camera.world_p_camera = Vector3d(0, 0, -1.5);
  s.spp = 4;
  s.shading.shadows = true;
  s.shading.ao_samples = 2;
  const render::PoseSampler path = test::circlePath(0.6, 3.0, 1.5, 2.0);
  // Both ways of tracing: the body alone (body frame), and the world of instances (blur,
  // ghosts, overlay).
  for (int world = 0; world < 2; ++world) {
    SCOPED_TRACE(world ? "world of instances" : "body frame");
    if (world) {
      s.shutter = 0.5;
      s.ghosts = 2;
      s.ghost_spacing_s = 0.1;
      s.draw_trajectory = true;
    }
    std::vector<render::Image> images;
    for (int threads : {1, 2, 3}) {
      s.threads = threads;
      render::Renderer r(render::loadMesh(test::spotPath()), path, test::timeline(0, 2, 5), s);
      images.push_back(r.renderFrame(6));
    }
    ASSERT_EQ(images[0].rgba.size(), images[1].rgba.size());
    EXPECT_TRUE(images[0].rgba == images[1].rgba) << "1 vs 2 threads";
    EXPECT_TRUE(images[0].rgba == images[2].rgba) << "1 vs 3 threads";
    double coverage = 0;
    for (std::size_t p = 3; p < images[0].rgba.size(); p += 4) coverage += images[0].rgba[p];
    EXPECT_GT(coverage, 500);
  }
}

TEST(Geometric, FrameRenderedAloneEqualsTheSameFrameInASequence) {
  // Renderer level: frame 4 alone, after other frames, and after a later frame are identical.
  render::RenderSettings s;
  s.camera = test::camera(64, 48, 60);
  s.spp = 4;
  s.shutter = 0.8;
  s.ghosts = 3;
  s.draw_trajectory = true;
  s.shading.ao_samples = 1;
  const render::PoseSampler path = test::circlePath(0.5, 3.0, 2.0, 4.0);
  const render::Timeline tl = test::timeline(0, 1, 8);
  render::Renderer fresh(render::loadMesh(test::spotPath()), path, tl, s);
  const render::Image alone = fresh.renderFrame(4);
  render::Renderer busy(render::loadMesh(test::spotPath()), path, tl, s);
  for (std::int64_t k : {0, 7, 2, 3}) busy.renderFrame(k);
  EXPECT_TRUE(busy.renderFrame(4).rgba == alone.rgba);
  busy.renderFrame(8);
  EXPECT_TRUE(busy.renderFrame(4).rgba == alone.rgba);
}

TEST(Geometric, SplitRunsWriteByteIdenticalFiles) {
  test::ScratchDir dir;
  render::SequenceOptions o;
  o.body.path = test::spotPath();
  o.settings.camera = test::camera(64, 48, 60);
  o.settings.camera.world_p_camera = Vector3d(0, 0, -0.5);
  o.settings.spp = 4;
  o.settings.shutter = 0.5;
  o.settings.ghosts = 2;
  o.settings.draw_trajectory = true;
  o.settings.shading.shadows = true;
  o.timeline = test::timeline(0, 1, 5);  // frames 0..5
  o.output.background_srgb = Eigen::Vector3f(0.2f, 0.3f, 0.4f);
  const render::PoseSampler path = test::circlePath(0.5, 3.0, 2.0, 4.0);
  for (const std::string ext : {"png", "exr"}) {
    SCOPED_TRACE(ext);
    const std::string full = dir.file("full_" + ext), part = dir.file("part_" + ext),
                      one = dir.file("one_" + ext);
    o.first_frame = 0;
    o.last_frame = -1;
    o.output_pattern = full + "/f_%03d." + ext;
    const render::SequenceReport rep = render::renderSequence(o, path);
    EXPECT_EQ(rep.frames_written, 6);
    EXPECT_EQ(rep.empty_frames, 0);
    o.output_pattern = part + "/f_%03d." + ext;
    o.first_frame = 0;
    o.last_frame = 2;
    render::renderSequence(o, path);
    o.first_frame = 3;
    o.last_frame = 99;  // clamped to the last frame
    EXPECT_EQ(render::renderSequence(o, path).last_frame, 5);
    o.output_pattern = one + "/f_%03d." + ext;
    o.first_frame = o.last_frame = 4;
    render::renderSequence(o, path);
    std::vector<std::string> names;
    for (int k = 0; k <= 5; ++k) {
      char name[32];
      std::snprintf(name, sizeof(name), "f_%03d.%s", k, ext.c_str());
      names.push_back(name);
      EXPECT_EQ(test::readBytes(full + "/" + name), test::readBytes(part + "/" + name)) << name;
    }
    EXPECT_EQ(test::readBytes(full + "/" + names[4]), test::readBytes(one + "/" + names[4]));
    // Exactly the frames, no temporary files left behind.
    std::vector<std::string> listed;
    for (const auto& e : std::filesystem::directory_iterator(part))
      listed.push_back(e.path().filename().string());
    std::sort(listed.begin(), listed.end());
    EXPECT_EQ(listed, names);
    EXPECT_NE(test::readBytes(full + "/" + names[1]), test::readBytes(full + "/" + names[2]));
  }
}

}  // namespace
