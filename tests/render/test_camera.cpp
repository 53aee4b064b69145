// Pinhole camera (OpenCV axes, pixel-centre convention), look-at, field of view, timeline.
#include <gtest/gtest.h>

#include <cmath>

#include "render/camera.h"
#include "render/errors.h"
#include "render/timeline.h"

using namespace dqpose;

namespace {

render::PinholeCamera testCamera() {
  render::PinholeCamera c;
  c.width = 64;
  c.height = 48;
  c.fx = 80;
  c.fy = 70;
  c.cx = 31.5;
  c.cy = 24.25;
  c.world_R_camera =
      Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized()));
  c.world_p_camera = Eigen::Vector3d(0.3, -1.0, 2.0);
  return c;
}

TEST(Camera, ProjectInvertsDirectionThroughPixelCentres) {
  const render::PinholeCamera c = testCamera();
  for (int j = 0; j < c.height; j += 7) {
    for (int i = 0; i < c.width; i += 5) {
      const double u = i + 0.5, v = j + 0.5;
      for (double depth : {0.1, 1.0, 50.0}) {
        const Eigen::Vector3d p =
            c.world_p_camera + depth * (c.world_R_camera * c.directionCamera(u, v));
        const auto uv = c.project(p);
        ASSERT_TRUE(uv.has_value());
        EXPECT_NEAR(uv->x(), u, 1e-9);
        EXPECT_NEAR(uv->y(), v, 1e-9);
      }
    }
  }
}

TEST(Camera, OpenCvAxes) {
  render::PinholeCamera c = testCamera();
  c.world_R_camera = Eigen::Quaterniond::Identity();
  c.world_p_camera.setZero();
  // +x goes right, +y goes down, the principal point is straight ahead.
  EXPECT_GT(c.project(Eigen::Vector3d(0.1, 0, 1))->x(), c.cx);
  EXPECT_GT(c.project(Eigen::Vector3d(0, 0.1, 1))->y(), c.cy);
  EXPECT_NEAR(c.project(Eigen::Vector3d(0, 0, 3))->x(), c.cx, 1e-12);
  EXPECT_NEAR(c.project(Eigen::Vector3d(0, 0, 3))->y(), c.cy, 1e-12);
  EXPECT_FALSE(c.project(Eigen::Vector3d(0, 0, -1)).has_value());
  EXPECT_FALSE(c.project(Eigen::Vector3d(1, 0, 0)).has_value());
  EXPECT_NEAR(c.directionWorld(c.cx, c.cy).z(), 1.0, 1e-15);
}

TEST(Camera, LookAtPointsZAtTargetAndYDown) {
  const Eigen::Vector3d eye(1, 2, 3), target(-2, 0.5, 1), up(0, 0, 1);
  const Eigen::Quaterniond q = render::lookAtRotation(eye, target, up);
  const Eigen::Matrix3d r = q.toRotationMatrix();
  EXPECT_NEAR((r.col(2) - (target - eye).normalized()).norm(), 0, 1e-12);
  EXPECT_LT(r.col(1).dot(up), 0);  // image y is down, so world up has a negative y component
  EXPECT_NEAR(r.col(0).dot(up), 0, 1e-12);  // no roll: x stays horizontal
  EXPECT_NEAR(r.determinant(), 1, 1e-12);
  EXPECT_NEAR((r.transpose() * r - Eigen::Matrix3d::Identity()).norm(), 0, 1e-12);
  // The target projects onto the principal point.
  render::PinholeCamera c = testCamera();
  c.world_R_camera = q;
  c.world_p_camera = eye;
  EXPECT_NEAR(c.project(target)->x(), c.cx, 1e-9);
  EXPECT_NEAR(c.project(target)->y(), c.cy, 1e-9);
  // A point above the target appears above it (smaller v).
  EXPECT_LT(c.project(target + 0.1 * up)->y(), c.cy);
}

TEST(Camera, LookAtRefusesDegenerateInput) {
  EXPECT_THROW(render::lookAtRotation({0, 0, 0}, {0, 0, 0}, {0, 1, 0}), render::InputError);
  EXPECT_THROW(render::lookAtRotation({0, 0, 0}, {0, 2, 0}, {0, 1, 0}), render::InputError);
  EXPECT_THROW(render::lookAtRotation({0, 0, 0}, {1, 0, 0}, {0, 0, 0}), render::InputError);
  EXPECT_THROW(render::lookAtRotation({0, 0, 0}, {1, 0, NAN}, {0, 0, 1}), render::InputError);
}

TEST(Camera, VerticalFieldOfView) {
  render::PinholeCamera c;
  c.width = 640;
  c.height = 480;
  render::setVerticalFieldOfView(c, 90.0);
  EXPECT_NEAR(c.fy, 240.0, 1e-9);
  EXPECT_EQ(c.fx, c.fy);
  EXPECT_EQ(c.cx, 320.0);
  EXPECT_EQ(c.cy, 240.0);
  EXPECT_THROW(render::setVerticalFieldOfView(c, 0.0), render::InputError);
  EXPECT_THROW(render::setVerticalFieldOfView(c, 180.0), render::InputError);
}

TEST(Camera, ValidateRefusesBadValuesAndNormalizes) {
  render::PinholeCamera ok = testCamera();
  ok.world_R_camera.coeffs() *= 1.05;
  ok.validate();
  EXPECT_NEAR(ok.world_R_camera.norm(), 1.0, 1e-15);
  auto expectBad = [](auto mutate) {
    render::PinholeCamera c = testCamera();
    mutate(c);
    EXPECT_THROW(c.validate(), render::InputError);
  };
  expectBad([](render::PinholeCamera& c) { c.width = 0; });
  expectBad([](render::PinholeCamera& c) { c.height = 20000; });
  expectBad([](render::PinholeCamera& c) { c.fx = 0; });
  expectBad([](render::PinholeCamera& c) { c.fy = -3; });
  expectBad([](render::PinholeCamera& c) { c.cx = INFINITY; });
  expectBad([](render::PinholeCamera& c) { c.world_p_camera.x() = NAN; });
  expectBad([](render::PinholeCamera& c) { c.world_R_camera.coeffs() *= 0.5; });
}

TEST(Timeline, FrameCountFollowsTheContract) {
  render::Timeline t;
  t.start_s = 0.0;
  t.end_s = 1.5;
  t.fps = 4;  // t_k = 0, 0.25, ..., 1.5 -> 7 frames (contract_check.py)
  EXPECT_EQ(t.frameCount(), 7);
  EXPECT_DOUBLE_EQ(t.frameTime(6), 1.5);
  t.start_s = 0.1;
  t.end_s = 0.3;
  t.fps = 10;  // 0.1 + 2/10 = 0.30000000000000004 still counts (half-ns slack)
  EXPECT_EQ(t.frameCount(), 3);
  t.end_s = 0.3 - 1e-6;
  EXPECT_EQ(t.frameCount(), 2);
  t.start_s = t.end_s = 5.0;
  EXPECT_EQ(t.frameCount(), 1);
  t.end_s = 4.9;
  EXPECT_EQ(t.frameCount(), 0);
  t.start_s = 0;
  t.end_s = 2.0;
  t.fps = 30;
  EXPECT_EQ(t.frameCount(), 61);
  for (std::int64_t k = 0; k < t.frameCount(); ++k)
    EXPECT_LE(t.frameTime(k), t.end_s + render::Timeline::kEndSlack_s);
  EXPECT_GT(t.frameTime(t.frameCount()), t.end_s + render::Timeline::kEndSlack_s);
}

}  // namespace
