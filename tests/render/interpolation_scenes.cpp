#include "interpolation_scenes.h"

#include <cmath>
#include <memory>

#include "dq/quaternion.h"
#include "render/sequence.h"
#include "render_testing.h"
#include "support/interpolation_names.h"

namespace dqpose::test {

Keyframes goldenKeyframes() {
  constexpr double kDeg = M_PI / 180.0;
  struct Step {
    Eigen::Vector3d axis;
    double deg;
  };
  const Step steps[5] = {{{-0.88, 0.35, 0.93}, 110},
                         {{0.34, 0.14, 1.03}, 150},
                         {{0.27, 0.16, 0.97}, 172},
                         {{0.33, 0.14, 0.96}, 140},
                         {{-0.41, 0.54, 0.56}, 110}};
  const Eigen::Vector3d positions[6] = {{-4, 0, 0},      {-2.4, 1.3, 0.3}, {-0.8, -0.7, 0.6},
                                        {0.8, 1.1, 0.2}, {2.4, -0.2, 0},   {4, 1, 0.1}};
  Keyframes keys;
  Eigen::Quaterniond q(Eigen::AngleAxisd(90 * kDeg, Eigen::Vector3d::UnitX()));
  for (int i = 0; i < 6; ++i) {
    if (i > 0) {
      const Step& s = steps[i - 1];
      q = Eigen::Quaterniond(Eigen::AngleAxisd(s.deg * kDeg, s.axis.normalized())) * q;
      if (q.coeffs().dot(keys.rotation.back().coeffs()) < 0)
        q = dq::negated(q);  // on the side of the last
    }
    keys.t_s.push_back(i);
    keys.rotation.push_back(q);
    keys.position.push_back(positions[i]);
  }
  keys.rotation[3] = dq::negated(keys.rotation[3]);  // the antipodal sign flip of the input
  return keys;
}

std::vector<GoldenMethod> goldenMethods() {
  using M = dq::InterpolationMethod;
  std::vector<GoldenMethod> out;
  for (M m : {M::kNlerp, M::kSlerp, M::kSclerp, M::kDlb, M::kSquad, M::kBezier}) {
    GoldenMethod g;
    g.name = test::methodName(m);
    g.label = g.name;
    g.options.method = m;
    out.push_back(g);
  }
  for (dq::PoseCoupling c : {dq::PoseCoupling::kSplit, dq::PoseCoupling::kDualQuaternion}) {
    GoldenMethod g;
    g.name = std::string("bspline_") + test::couplingName(c);
    g.label = std::string("bspline k=4 ") + test::couplingName(c);
    g.options.method = M::kBSpline;
    g.options.coupling = c;
    out.push_back(g);
  }
  return out;
}

render::PoseSampler interpolatedSampler(const Keyframes& keys,
                                        const dq::PoseInterpolatorOptions& options) {
  auto curve = std::make_shared<const dq::PoseInterpolator<double>>(keys.t_s, keys.rotation,
                                                                    keys.position, options);
  return [curve](double t) {
    const dq::InterpolatedPose<double> p = curve->evaluate(t);
    return makePose(p.rotation, p.position);
  };
}

render::Image sphereImage(const Keyframes& keys, const render::PoseSampler& sampler,
                          const std::string& label) {
  render::SphereCurve curve;
  curve.sampler = sampler;
  curve.start_s = keys.t_s.front();
  curve.end_s = keys.t_s.back();
  curve.key_times_s = keys.t_s;
  curve.label = label;
  render::SphereViewSettings s;
  s.camera = render::sphereViewCamera(400, 300);
  s.spp = 8;
  s.start_s = curve.start_s;
  s.end_s = curve.end_s;
  s.tick_interval_s = 0.1;
  return render::renderSphereView({curve}, s);
}

render::Image strobeImage(const Keyframes& keys, const render::PoseSampler& sampler) {
  render::BodySource spot;
  spot.path = spotPath();
  spot.scale = 0.36;
  render::RenderSettings s;
  s.camera.width = 400;
  s.camera.height = 240;
  render::setVerticalFieldOfView(s.camera, 36.0);
  s.camera.world_p_camera = Eigen::Vector3d(0.3, -5.2, 7.6);
  s.camera.world_R_camera = render::lookAtRotation(
      s.camera.world_p_camera, Eigen::Vector3d(0, 1.25, 0.5), Eigen::Vector3d::UnitZ());
  s.spp = 4;
  s.draw_trajectory = true;
  s.path_radius = 0.03f;
  s.path_knot_times_s = keys.t_s;
  s.mark_path_knots = true;
  const double t0 = keys.t_s.front(), span = keys.t_s.back() - t0;
  for (int j = 0; j < 12; ++j) s.strobe_times_s.push_back(t0 + (j + 0.5) * span / 12);
  render::Renderer r(render::loadBody(spot), sampler, timeline(t0, keys.t_s.back(), 30), s);
  return r.renderFrame(0);
}

render::OutputOptions goldenOutput() {
  render::OutputOptions out;
  out.background_srgb = Eigen::Vector3f(1, 1, 1);
  out.png_compression = 9;  // small files in the repository; encoding speed does not matter here
  return out;
}

}  // namespace dqpose::test
