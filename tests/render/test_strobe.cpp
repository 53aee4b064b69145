// The strobe (RenderSettings::strobe_times_s): opaque copies of the body at the strobe times
// instead of the body at the frame time, coloured along a ramp; keyframe marks on the path.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "render/errors.h"
#include "render/renderer.h"
#include "render_testing.h"

using namespace dqpose;

namespace {

using ::testing::HasSubstr;

/// A sphere of radius 0.15 sliding along x at 1 m/s, 5 m in front of the camera.
render::PoseSampler slide() {
  return [](double t) {
    return test::makePose(Eigen::Quaterniond::Identity(), Eigen::Vector3d(t - 1.0, 0, 5));
  };
}

Eigen::Vector4f at(const render::Image& img, const render::PinholeCamera& cam,
                   const Eigen::Vector3d& p) {
  const std::optional<Eigen::Vector2d> uv = cam.project(p);
  EXPECT_TRUE(uv.has_value());
  return img.pixel(static_cast<int>(uv->x()), static_cast<int>(uv->y()));
}

TEST(Strobe, CopiesAtTheStrobeTimesNotAtTheFrameTime) {
  render::RenderSettings s;
  s.camera = test::camera(200, 80, 160);
  s.strobe_times_s = {0.25, 1.0, 1.75};
  render::Renderer r(test::sphereBody(0.15f), slide(), test::timeline(0, 2, 10), s);
  const render::Image img = r.renderFrame(5);  // frame time 0.5 s: no copy there
  for (double t : s.strobe_times_s)
    EXPECT_FLOAT_EQ(at(img, s.camera, Eigen::Vector3d(t - 1, 0, 5)).w(), 1.0f) << t;
  EXPECT_FLOAT_EQ(at(img, s.camera, Eigen::Vector3d(-0.5, 0, 5)).w(), 0.0f)
      << "nothing at the frame time";
  // Colours run from strobe_first_color to strobe_last_color (the copies face the headlight).
  const Eigen::Vector4f first = at(img, s.camera, Eigen::Vector3d(-0.75, 0, 5));
  const Eigen::Vector4f last = at(img, s.camera, Eigen::Vector3d(0.75, 0, 5));
  EXPECT_GT(first.z(), first.x()) << "the first copy is blue";
  EXPECT_GT(last.x(), last.z()) << "the last copy is amber";
  // Every frame shows the same copies.
  EXPECT_EQ(r.renderFrame(0).rgba, img.rgba);
}

TEST(Strobe, PathIsAllTravelledAndKeyframesAreMarked) {
  render::RenderSettings s;
  s.camera = test::camera(200, 80, 160);
  s.strobe_times_s = {1.0};
  s.draw_trajectory = true;
  s.path_radius = 0.02f;
  s.path_knot_times_s = {0.0, 0.5, 1.5, 2.0};
  s.mark_path_knots = true;
  render::Renderer r(test::sphereBody(0.15f), slide(), test::timeline(0, 2, 10), s);
  const render::Image img = r.renderFrame(0);
  // A keyframe mark (dark) at t = 1.5 s, the travelled colour between marks, also after t_0.
  const Eigen::Vector4f mark = at(img, s.camera, Eigen::Vector3d(0.5, 0, 5));
  const Eigen::Vector4f path = at(img, s.camera, Eigen::Vector3d(0.75, 0, 5));
  EXPECT_EQ(mark.w(), 1.0f);
  EXPECT_LT(mark.head<3>().maxCoeff(), 0.1f);
  EXPECT_EQ(path.w(), 1.0f);
  EXPECT_GT(path.x(), path.z()) << "path_color (orange), not the 'still ahead' colour";
  // Dense knots (a sampled log) get no marks.
  s.path_knot_times_s.clear();
  for (int i = 0; i <= 200; ++i) s.path_knot_times_s.push_back(i / 100.0);
  render::Renderer dense(test::sphereBody(0.15f), slide(), test::timeline(0, 2, 10), s);
  const Eigen::Vector4f unmarked = at(dense.renderFrame(0), s.camera, Eigen::Vector3d(0.5, 0, 5));
  EXPECT_GT(unmarked.x(), unmarked.z());
}

TEST(Strobe, BadSettingsAreInputErrors) {
  auto message = [](render::RenderSettings s) -> std::string {
    s.camera = test::camera(32, 32, 30);
    try {
      render::Renderer r(test::sphereBody(0.15f), slide(), test::timeline(0, 2, 10), s);
    } catch (const render::InputError& e) {
      return e.what();
    }
    return "no error";
  };
  render::RenderSettings s;
  s.strobe_times_s = {0.5};
  s.shutter = 0.5;
  EXPECT_THAT(message(s), HasSubstr("motion blur or ghosts"));
  s.shutter = 0;
  s.ghosts = 2;
  EXPECT_THAT(message(s), HasSubstr("motion blur or ghosts"));
  s.ghosts = 0;
  s.strobe_times_s = {0.5, std::numeric_limits<double>::infinity()};
  EXPECT_THAT(message(s), HasSubstr("finite"));
  s.strobe_times_s.assign(render::kMaxStrobes + 1, 0.5);
  EXPECT_THAT(message(s), HasSubstr("at most"));
  s.strobe_times_s.assign(render::kMaxStrobes, 0.5);
  EXPECT_EQ(message(s), "no error");
}

}  // namespace
