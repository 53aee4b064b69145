// The sphere view (render/sphere_view.h) without references: where the traces, dots and
// keyframes land in the image, counts, zoom and panels, determinism, bad settings.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "render/errors.h"
#include "render/sphere_view.h"
#include "render_testing.h"

using namespace dqpose;

namespace {

using ::testing::HasSubstr;

/// Rotation about world z at `rate` rad/s (body x sweeps the equator), from identity at t = 0.
render::PoseSampler spinZ(double rate) {
  return [rate](double t) {
    return test::makePose(Eigen::Quaterniond(Eigen::AngleAxisd(rate * t, Eigen::Vector3d::UnitZ())),
                          Eigen::Vector3d::Zero());
  };
}

/// A swing about world x from -40 to +40 degrees over t = 0..1 s at constant speed: body z runs
/// along the meridian through the north pole, on the hemisphere facing topView's camera.
render::PoseSampler swingX() {
  return [](double t) {
    const double a = (-40.0 + 80.0 * t) * M_PI / 180;
    return test::makePose(Eigen::Quaterniond(Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX())),
                          Eigen::Vector3d::Zero());
  };
}

/// Where swingX puts body z at the swing angle `deg`.
Eigen::Vector3d swingPoint(double deg) {
  const double a = deg * M_PI / 180;
  return Eigen::Vector3d(0, -std::sin(a), std::cos(a));
}

render::SphereCurve curve(const render::PoseSampler& sampler, double t0, double t1,
                          std::vector<double> keys = {}) {
  render::SphereCurve c;
  c.sampler = sampler;
  c.start_s = t0;
  c.end_s = t1;
  c.key_times_s = std::move(keys);
  c.label = "test";
  return c;
}

/// A view from above the north pole (camera at (0, 0, 4) looking down, image up = world y),
/// body z only, no legend, no dots, one sample per pixel.
render::SphereViewSettings topView(double t0, double t1) {
  render::SphereViewSettings s;
  s.camera.width = 160;
  s.camera.height = 160;
  render::setVerticalFieldOfView(s.camera, 36.0);
  s.camera.world_p_camera = Eigen::Vector3d(0, 0, 4);
  s.camera.world_R_camera = render::lookAtRotation(s.camera.world_p_camera, Eigen::Vector3d::Zero(),
                                                   Eigen::Vector3d::UnitY());
  s.spp = 1;
  s.start_s = t0;
  s.end_s = t1;
  s.axes = {false, false, true};
  s.legend = false;
  s.tick_interval_s = 0.0;
  return s;
}

Eigen::Vector4f pixelAt(const render::Image& img, const render::PinholeCamera& cam,
                        const Eigen::Vector3d& p) {
  const std::optional<Eigen::Vector2d> uv = cam.project(p);
  EXPECT_TRUE(uv.has_value());
  return img.pixel(static_cast<int>(uv->x()), static_cast<int>(uv->y()));
}

/// Opaque and clearly the body z colour (blue).
bool bluish(const Eigen::Vector4f& px) {
  return px.w() > 0.99f && px.z() > 2 * px.x() && px.z() > 1.5f * px.y();
}

TEST(SphereView, TheTraceOfBodyZIsTheMeridianArcItSweeps) {
  const render::SphereViewSettings s = topView(0, 1);
  render::SphereViewReport report;
  const render::Image img = render::renderSphereView({curve(swingX(), 0, 1)}, s, &report);
  ASSERT_EQ(img.width, 160);
  EXPECT_EQ(report.curves_drawn, 1u);
  EXPECT_EQ(report.dots, 0u);
  for (double deg : {-30.0, -15.0, 5.0, 15.0, 30.0})
    EXPECT_TRUE(bluish(pixelAt(img, s.camera, swingPoint(deg)))) << deg;
  // Beyond the swing, and beside it, there is no trace (only the grid and the translucent sphere).
  for (double deg : {-60.0, 60.0})
    EXPECT_FALSE(bluish(pixelAt(img, s.camera, swingPoint(deg)))) << deg;
  const Eigen::Vector3d beside = Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitY()) * swingPoint(15);
  EXPECT_FALSE(bluish(pixelAt(img, s.camera, beside)));
}

TEST(SphereView, EqualTimeDotsSitWhereTheCurveIsAtThoseTimes) {
  // Dots every 0.25 s: at -40, -20, 0, 20 and 40 degrees, white (the one at 20 is under the
  // arrowhead).
  render::SphereViewSettings s = topView(0, 1);
  s.tick_interval_s = 0.25;
  render::SphereViewReport report;
  const render::Image img = render::renderSphereView({curve(swingX(), 0, 1)}, s, &report);
  EXPECT_EQ(report.dots, 5u);
  EXPECT_DOUBLE_EQ(report.tick_interval_s, 0.25);
  for (double deg : {-20.0, 0.0}) {
    EXPECT_GT(pixelAt(img, s.camera, swingPoint(deg)).head<3>().minCoeff(), 0.5f)
        << deg << " deg: a white dot";
  }
  // Halfway between two dots the tube is blue.
  EXPECT_TRUE(bluish(pixelAt(img, s.camera, swingPoint(-10))));
}

TEST(SphereView, DotsShowSpeedTheArcAloneDoesNot) {
  // Same arc, different timing (uniform vs eased): the traces cover the same pixels, the dots do
  // not.
  const render::PoseSampler eased = [](double t) {
    const double u = t * t * (3 - 2 * t);  // smoothstep: slow at the ends, fast in the middle
    return test::makePose(
        Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2 * u, Eigen::Vector3d::UnitZ())),
        Eigen::Vector3d::Zero());
  };
  render::SphereViewSettings s = topView(0, 1);
  s.axes = {true, false, false};
  const render::Image plain_a = render::renderSphereView({curve(spinZ(M_PI / 2), 0, 1)}, s);
  const render::Image plain_b = render::renderSphereView({curve(eased, 0, 1)}, s);
  s.tick_interval_s = 0.125;
  const render::Image dots_a = render::renderSphereView({curve(spinZ(M_PI / 2), 0, 1)}, s);
  const render::Image dots_b = render::renderSphereView({curve(eased, 0, 1)}, s);
  auto differing = [](const render::Image& a, const render::Image& b) {
    int n = 0;
    for (std::size_t i = 0; i < a.rgba.size(); i += 4) {
      n += (Eigen::Vector4f::Map(&a.rgba[i]) - Eigen::Vector4f::Map(&b.rgba[i]))
                       .cwiseAbs()
                       .maxCoeff() > 0.05f
               ? 1
               : 0;
    }
    return n;
  };
  EXPECT_LT(differing(plain_a, plain_b), 20) << "one arc: only the sampling differs";
  EXPECT_GT(differing(dots_a, dots_b), 100) << "the dots sit at other places";
}

TEST(SphereView, KeyframesAreDarkPointsUnlessTheyAreDense) {
  render::SphereViewSettings s = topView(0, 1);
  render::SphereViewReport sparse;
  const render::Image img =
      render::renderSphereView({curve(swingX(), 0, 1, {0.0, 0.75, 1.0})}, s, &sparse);
  EXPECT_EQ(sparse.keyframes, 3u);
  EXPECT_LT(pixelAt(img, s.camera, swingPoint(20)).head<3>().maxCoeff(), 0.12f)
      << "the key at 20 degrees is dark";
  std::vector<double> dense;
  for (int i = 0; i <= 1000; ++i) dense.push_back(i / 1000.0);
  render::SphereViewReport many;
  render::renderSphereView({curve(swingX(), 0, 1, dense)}, s, &many);
  EXPECT_EQ(many.keyframes, 0u) << "1001 keys on an 80 degree arc are a sampled curve";
}

TEST(SphereView, AutoTickIntervalIsARoundStepOfAtMostFortyDots) {
  EXPECT_DOUBLE_EQ(render::autoTickInterval(4.0), 0.1);
  EXPECT_DOUBLE_EQ(render::autoTickInterval(5.0), 0.2);
  EXPECT_DOUBLE_EQ(render::autoTickInterval(75.0), 2.0);
  EXPECT_DOUBLE_EQ(render::autoTickInterval(1e-3), 5e-5);
  EXPECT_DOUBLE_EQ(render::autoTickInterval(40.0), 1.0);
  EXPECT_EQ(render::autoTickInterval(0.0), 0.0);
  EXPECT_EQ(render::autoTickInterval(std::numeric_limits<double>::infinity()), 0.0);
}

TEST(SphereView, CurveColoursByAxisForOneCurveByCurveForSeveral) {
  const Eigen::Vector3f x = render::sphereCurveColor(0, 0, 1),
                        y = render::sphereCurveColor(0, 1, 1),
                        z = render::sphereCurveColor(0, 2, 1);
  EXPECT_GT(x.x(), x.y());
  EXPECT_GT(y.y(), y.x());
  EXPECT_GT(z.z(), z.x());
  EXPECT_EQ(render::sphereCurveColor(1, 0, 3), render::sphereCurveColor(1, 2, 3));
  EXPECT_NE(render::sphereCurveColor(0, 0, 3), render::sphereCurveColor(1, 0, 3));
}

TEST(SphereView, PixelsDoNotDependOnTheThreadCount) {
  render::SphereViewSettings s = render::SphereViewSettings{};
  s.camera = render::sphereViewCamera(120, 90);
  s.spp = 4;
  s.start_s = 0;
  s.end_s = 2;
  const std::vector<render::SphereCurve> curves = {curve(spinZ(1.0), 0, 2, {0, 1, 2})};
  s.threads = 1;
  const render::Image one = render::renderSphereView(curves, s);
  s.threads = 2;
  const render::Image two = render::renderSphereView(curves, s);
  EXPECT_EQ(one.rgba, two.rgba);
}

TEST(SphereView, ZoomFillsTheImageAndRefinesTheGrid) {
  // A 20-degree wobble of body z about the pole: small on the whole sphere, large zoomed.
  const render::PoseSampler wobble = [](double t) {
    return test::makePose(
        Eigen::Quaterniond(Eigen::AngleAxisd(0.35 * std::sin(3 * t), Eigen::Vector3d::UnitX())),
        Eigen::Vector3d::Zero());
  };
  render::SphereViewSettings s;
  s.camera = render::sphereViewCamera(160, 120);
  s.spp = 1;
  s.start_s = 0;
  s.end_s = 2;
  s.axes = {false, false, true};
  s.legend = false;
  auto blue = [](const render::Image& img) {
    int n = 0;
    for (std::size_t i = 0; i < img.rgba.size(); i += 4)
      n += img.rgba[i + 2] > 2 * img.rgba[i] + 0.05f ? 1 : 0;
    return n;
  };
  render::SphereViewReport whole, zoomed;
  const int far = blue(render::renderSphereView({curve(wobble, 0, 2)}, s, &whole));
  s.zoom = true;
  const int near = blue(render::renderSphereView({curve(wobble, 0, 2)}, s, &zoomed));
  EXPECT_DOUBLE_EQ(whole.grid_deg, 30.0);
  EXPECT_LT(zoomed.grid_deg, 30.0);
  EXPECT_GT(near, 2 * far) << "zoomed, the trace covers more pixels";
}

TEST(SphereView, ZoomWithSeveralAxesGivesOnePanelPerAxis) {
  render::SphereViewSettings s;
  s.camera = render::sphereViewCamera(240, 80);
  s.spp = 1;
  s.start_s = 0;
  s.end_s = 1;
  s.zoom = true;
  s.tick_interval_s = 0.5;
  render::SphereViewReport report;
  const render::PoseSampler small = [](double t) {
    return test::makePose(
        Eigen::Quaterniond(Eigen::AngleAxisd(0.3 * t, Eigen::Vector3d(1, 1, 1).normalized())),
        Eigen::Vector3d::Zero());
  };
  const render::Image img = render::renderSphereView({curve(small, 0, 1)}, s, &report);
  EXPECT_EQ(img.width, 240);
  EXPECT_EQ(img.height, 80);
  EXPECT_EQ(report.dots, 9u) << "3 dots per axis, 3 panels";
  // Each panel holds its own axis' colour somewhere.
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3f want = render::sphereCurveColor(0, k, 1);
    bool found = false;
    for (int j = 0; j < 80 && !found; ++j) {
      for (int i = 80 * k; i < 80 * (k + 1) && !found; ++i) {
        const Eigen::Vector4f px = img.pixel(i, j);
        int channel;
        want.maxCoeff(&channel);
        found =
            px.w() > 0.99f && px[channel] > 1.8f * (px.head<3>().sum() - px[channel]) / 2 + 0.05f;
      }
    }
    EXPECT_TRUE(found) << "panel " << k;
  }
}

TEST(SphereView, CurvesOutsideTheWindowAreSkippedWithAWarning) {
  render::SphereViewSettings s = topView(0, 1);
  render::SphereViewReport report;
  render::renderSphereView({curve(spinZ(1), 0, 1), curve(spinZ(1), 5, 6)}, s, &report);
  EXPECT_EQ(report.curves_drawn, 1u);
  ASSERT_EQ(report.warnings.size(), 1u);
  EXPECT_THAT(report.warnings[0], HasSubstr("outside the time window"));
}

TEST(SphereView, BadSettingsAreInputErrors) {
  const render::SphereCurve good = curve(spinZ(1), 0, 1);
  auto message = [](const std::vector<render::SphereCurve>& curves,
                    const render::SphereViewSettings& s) -> std::string {
    try {
      render::renderSphereView(curves, s);
    } catch (const render::InputError& e) {
      return e.what();
    }
    return "no error";
  };
  const render::SphereViewSettings s = topView(0, 1);
  EXPECT_THAT(message({}, s), HasSubstr("no rotation curve"));
  EXPECT_THAT(message(std::vector<render::SphereCurve>(render::kMaxSphereCurves + 1, good), s),
              HasSubstr("at most"));
  render::SphereViewSettings bad = s;
  bad.axes = {false, false, false};
  EXPECT_THAT(message({good}, bad), HasSubstr("no body axis"));
  bad = s;
  bad.end_s = -1;
  EXPECT_THAT(message({good}, bad), HasSubstr("before the start"));
  bad = s;
  bad.start_s = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT(message({good}, bad), HasSubstr("finite"));
  bad = s;
  bad.tick_interval_s = -0.1;
  EXPECT_THAT(message({good}, bad), HasSubstr("tick interval"));
  bad.tick_interval_s = 1e-9;
  EXPECT_THAT(message({good}, bad), HasSubstr("more than"));
  bad = s;
  bad.line_radius_px = 0;
  EXPECT_THAT(message({good}, bad), HasSubstr("line radius"));
  bad = s;
  bad.camera.fx = -1;
  EXPECT_NE(message({good}, bad), "no error");
  render::SphereCurve nan = good;
  nan.sampler = [](double) {
    render::Pose p;
    p.rotation.coeffs().setConstant(std::numeric_limits<double>::quiet_NaN());
    return p;
  };
  EXPECT_THAT(message({nan}, s), HasSubstr("is not finite"));
  render::SphereCurve backwards = good;
  backwards.end_s = -1;
  EXPECT_THAT(message({backwards}, s), HasSubstr("time span"));
  bad = s;
  bad.legend = true;
  bad.font_path = "/nonexistent/font.ttf";
  EXPECT_THAT(message({good}, bad), HasSubstr("/nonexistent/font.ttf"));
}

}  // namespace
