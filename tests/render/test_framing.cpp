// Issue 11 item 4 at the library level: --camera auto (autoViewRotation, placeToSeeAll), the
// chase camera, the ground plane, the path width in pixels, the up axis and model transform,
// the progress clock.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "render/camera_framing.h"
#include "render/errors.h"
#include "render/ground_plane.h"
#include "render/renderer.h"
#include "render/sequence.h"
#include "render_testing.h"

using namespace dqpose;

namespace {

using Eigen::Vector3d;

TEST(Framing, AutoViewLooksThirtyDegreesDownAcrossTheWidestSpread) {
  // Points spread along x: the view looks along +y (perpendicular, y >= 0), 30 deg down.
  std::vector<Vector3d> points;
  for (int i = 0; i <= 10; ++i) points.emplace_back(-5.0 + i, 0.1 * (i % 2), 0.0);
  const Eigen::Matrix3d r = render::autoViewRotation(points).toRotationMatrix();
  const Vector3d forward = r.col(2), down = r.col(1);
  EXPECT_NEAR(forward.z(), -0.5, 1e-9);  // sin 30 deg
  EXPECT_NEAR(std::abs(forward.x()), 0.0, 0.05);
  EXPECT_GT(forward.y(), 0.8);
  EXPECT_LT(down.z(), 0.0);  // image down is world down: world z is up in the picture
  // Spread along y instead: the view turns by 90 deg (looks along +-x).
  for (auto& p : points) std::swap(p.x(), p.y());
  const Vector3d f2 = render::autoViewRotation(points).toRotationMatrix().col(2);
  EXPECT_GT(std::abs(f2.x()), 0.8);
  // No spread at all (one point): a valid rotation still.
  const Eigen::Quaterniond q = render::autoViewRotation({Vector3d(1, 2, 3)});
  EXPECT_NEAR(q.norm(), 1.0, 1e-12);
}

TEST(Framing, PlaceToSeeAllKeepsEveryPointInsideAndFillsTheImage) {
  for (const double fov : {20.0, 45.0, 90.0}) {
    std::vector<Vector3d> points;
    for (int i = 0; i < 50; ++i)
      points.emplace_back(3.0 * std::cos(i), 1.5 * std::sin(2.0 * i), 0.4 * std::sin(0.7 * i) + 10);
    render::PinholeCamera cam = test::camera(320, 240, 100);
    render::setVerticalFieldOfView(cam, fov);
    cam.world_R_camera = render::autoViewRotation(points);
    const double margin = 0.2;
    render::placeToSeeAll(cam, points, margin);
    double widest = 0.0;
    for (const Vector3d& p : points) {
      const auto uv = cam.project(p);
      ASSERT_TRUE(uv) << fov;
      EXPECT_GE(uv->x(), 0.0);
      EXPECT_LE(uv->x(), 320.0);
      EXPECT_GE(uv->y(), 0.0);
      EXPECT_LE(uv->y(), 240.0);
      widest =
          std::max({widest, std::abs(uv->x() - 160.0) / 160.0, std::abs(uv->y() - 120.0) / 120.0});
    }
    EXPECT_GT(widest, 0.6) << fov << ": the points should fill most of the image";
  }
}

TEST(Framing, FollowKeepsTheBodyAtTheImageCentre) {
  render::RenderSettings s;
  s.camera = test::camera(64, 48, 60);
  s.follow_distance = 4.0;
  // A sphere moving far along x: without following it would leave the view.
  const render::PoseSampler moving = [](double t) {
    render::Pose p;
    p.position = Vector3d(20.0 * t, 1.0, 3.0);
    return p;
  };
  render::Renderer r(test::sphereBody(0.3f), moving, test::timeline(0, 1, 2), s);
  for (std::int64_t k : {0, 1, 2}) {
    const render::Image img = r.renderFrame(k);
    double sx = 0, sy = 0, n = 0;
    for (int j = 0; j < img.height; ++j) {
      for (int i = 0; i < img.width; ++i) {
        sx += img.alpha(i, j) * (i + 0.5);
        sy += img.alpha(i, j) * (j + 0.5);
        n += img.alpha(i, j);
      }
    }
    ASSERT_GT(n, 20) << k;
    EXPECT_NEAR(sx / n, 32.0, 0.5) << k;
    EXPECT_NEAR(sy / n, 24.0, 0.5) << k;
  }
}

TEST(Ground, GridStepIsARoundNumberGivingAboutTwelveCells) {
  EXPECT_DOUBLE_EQ(render::GroundScene::gridStep(12.0), 1.0);
  EXPECT_DOUBLE_EQ(render::GroundScene::gridStep(20.0), 2.0);
  EXPECT_DOUBLE_EQ(render::GroundScene::gridStep(25.0), 5.0);
  EXPECT_DOUBLE_EQ(render::GroundScene::gridStep(0.9), 0.1);
  EXPECT_DOUBLE_EQ(render::GroundScene::gridStep(0.0), 1.0);
}

/// Mean of the red channel over pixels (i0..i1) x (j0..j1), premultiplied.
double meanRed(const render::Image& img, int i0, int i1, int j0, int j1) {
  double s = 0;
  int n = 0;
  for (int j = j0; j <= j1; ++j) {
    for (int i = i0; i <= i1; ++i, ++n) s += img.pixel(i, j).x();
  }
  return s / n;
}

TEST(Ground, APlaneUnderTheBodyThatReceivesItsShadow) {
  // Camera looking straight down (world z up) at a box 1 m above the origin; the key light comes
  // from behind the viewer, so the box's shadow falls on the ground around the box's image.
  render::RenderSettings s;
  s.camera = test::camera(96, 96, 80);
  s.camera.world_p_camera = Vector3d(0, 0, 6);
  s.camera.world_R_camera =
      render::lookAtRotation(Vector3d(0, 0, 6), Vector3d::Zero(), Vector3d::UnitY());
  s.shading.key_direction_camera =
      Eigen::Vector3f(1.0f, 0.0f, -1.0f).normalized();  // 45 deg from the right
  const render::PoseSampler above =
      test::constantPose(test::makePose(Eigen::Quaterniond::Identity(), Vector3d(0, 0, 1)));
  render::Renderer plain(test::boxMesh({0.5f, 0.5f, 0.5f}), above, test::timeline(0, 0, 1), s);
  render::FrameStats without;
  plain.renderFrame(0, &without);
  s.ground = true;
  render::Renderer with_ground(test::boxMesh({0.5f, 0.5f, 0.5f}), above, test::timeline(0, 0, 1),
                               s);
  render::FrameStats with;
  const render::Image img = with_ground.renderFrame(0, &with);
  EXPECT_GT(with.covered_pixels,
            without.covered_pixels + 2000);  // the plane fills the view around the box
  EXPECT_GT(with.secondary_rays, 0u);        // shadow rays (--ground turns them on)
  // The shadow lies on the side away from the light (image x < box), the lit ground on the other.
  // Box image: i in ~39..57; its shadow (1 m high, 45 deg) reaches i ~27 on the left.
  const double shadowed = meanRed(img, 29, 35, 44, 52), lit = meanRed(img, 62, 68, 44, 52);
  EXPECT_LT(shadowed, 0.75 * lit) << shadowed << " vs " << lit;
}

TEST(PathWidth, GivenInPixelsAtTheTrajectoryDistance) {
  // A straight path along x at depth 5 m in front of the camera: its image is a horizontal band
  // `px` pixels tall.
  for (const float px : {4.0f, 10.0f}) {
    render::RenderSettings s;
    s.camera = test::camera(128, 64, 100);
    s.draw_trajectory = true;
    s.path_width_px = px;
    const render::PoseSampler line = [](double t) {
      render::Pose p;
      p.position = Vector3d(-4.0 + 8.0 * t, 0.0, 5.0);
      return p;
    };
    render::Renderer r(test::sphereBody(0.01f), line, test::timeline(0, 1, 1), s);
    const render::Image img = r.renderFrame(1);
    int rows = 0;
    for (int j = 0; j < 64; ++j) rows += img.alpha(20, j) > 0 ? 1 : 0;
    EXPECT_NEAR(rows, px, 1.0) << px;
  }
}

TEST(BodyPlacement, UpAxisAndModelTransform) {
  EXPECT_TRUE((render::upRotation("y") * Vector3d::UnitY()).isApprox(Vector3d::UnitZ(), 1e-12));
  EXPECT_TRUE((render::upRotation("-y") * -Vector3d::UnitY()).isApprox(Vector3d::UnitZ(), 1e-12));
  EXPECT_TRUE((render::upRotation("x") * Vector3d::UnitX()).isApprox(Vector3d::UnitZ(), 1e-12));
  EXPECT_TRUE((render::upRotation("-x") * -Vector3d::UnitX()).isApprox(Vector3d::UnitZ(), 1e-12));
  EXPECT_TRUE((render::upRotation("-z") * -Vector3d::UnitZ()).isApprox(Vector3d::UnitZ(), 1e-12));
  EXPECT_TRUE(render::upRotation("z").isApprox(Eigen::Quaterniond::Identity()));
  EXPECT_THROW(render::upRotation("w"), render::InputError);
  // Right-handed: every turn is a proper rotation.
  for (const char* a : {"x", "y", "-x", "-y", "-z"}) {
    EXPECT_NEAR(render::upRotation(a).toRotationMatrix().determinant(), 1.0, 1e-12) << a;
  }

  render::BodySource plain;
  plain.path = test::spotPath();
  const auto base = std::get<render::TriangleMesh>(render::loadBody(plain));
  render::BodySource placed = plain;
  placed.up = "y";
  placed.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Vector3d::UnitZ()));
  placed.offset = Vector3d(1, -2, 0.5);
  placed.scale = 2.0;
  const auto moved = std::get<render::TriangleMesh>(render::loadBody(placed));
  ASSERT_EQ(moved.positions.size(), base.positions.size());
  const Eigen::Matrix3d r = (placed.rotation * render::upRotation("y")).toRotationMatrix();
  for (std::size_t i = 0; i < base.positions.size(); i += 97) {
    const Vector3d want = placed.offset + 2.0 * r * base.positions[i].cast<double>();
    EXPECT_LT((moved.positions[i].cast<double>() - want).norm(), 1e-5) << i;
    if (base.normals.size() == base.positions.size() &&
        moved.normals.size() == moved.positions.size()) {
      EXPECT_LT((moved.normals[i].cast<double>() - r * base.normals[i].cast<double>()).norm(), 1e-5)
          << i;
    }
  }
  placed.rotation = Eigen::Quaterniond(0.0, 0.0, 0.0, 0.0);
  EXPECT_THROW(render::loadBody(placed), render::InputError);
}

TEST(Progress, ClockText) {
  EXPECT_EQ(render::clockText(0.0), "0:00");
  EXPECT_EQ(render::clockText(5.4), "0:05");
  EXPECT_EQ(render::clockText(59.6), "1:00");
  EXPECT_EQ(render::clockText(3599.0), "59:59");
  EXPECT_EQ(render::clockText(3600.0), "1:00:00");
  EXPECT_EQ(render::clockText(-3.0), "0:00");
}

}  // namespace
