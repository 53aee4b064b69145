// Tests of dq/cubic_r3.h: Hermite and Bézier cubic segments (endpoints exact, equivalence,
// derivatives vs central differences), Catmull-Rom / Bessel tangents for non-uniform times
// (exact for quadratic motion), the C1 curve, float and Jet instantiations.
#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <cfloat>
#include <random>
#include <vector>

#include "dq/cubic_r3.h"

using namespace dqpose;

namespace {

using V3 = Eigen::Vector3d;
constexpr double kEps = DBL_EPSILON;

TEST(HermiteCubic, EndpointsTangentsAndBezierEquivalence) {
  const V3 p0(1, 2, 3), p1(-2, 0.5, 4), m0(0.3, -1, 2), m1(4, 0, -1);
  const double dt = 0.7;
  EXPECT_EQ(dq::hermiteCubic(p0, m0, p1, m1, 0.0, dt), p0);
  EXPECT_EQ(dq::hermiteCubic(p0, m0, p1, m1, 1.0, dt), p1);
  const dq::R3State<double> a = dq::hermiteCubicState(p0, m0, p1, m1, 0.0, dt);
  const dq::R3State<double> b = dq::hermiteCubicState(p0, m0, p1, m1, 1.0, dt);
  EXPECT_LE((a.velocity - m0).norm(), 4 * kEps * m0.norm());
  EXPECT_LE((b.velocity - m1).norm(), 8 * kEps * m1.norm());
  const V3 P1 = p0 + dt / 3 * m0, P2 = p1 - dt / 3 * m1;
  EXPECT_EQ(dq::bezierCubic(p0, P1, P2, p1, 0.0), p0);
  EXPECT_EQ(dq::bezierCubic(p0, P1, P2, p1, 1.0), p1);
  for (double u : {0.1, 0.5, 0.77}) {
    const dq::R3State<double> h = dq::hermiteCubicState(p0, m0, p1, m1, u, dt);
    const dq::R3State<double> z = dq::bezierCubicState(p0, P1, P2, p1, u, dt);
    EXPECT_LE((h.position - z.position).norm(), 16 * kEps);
    EXPECT_LE((h.velocity - z.velocity).norm(), 64 * kEps);
    EXPECT_LE((h.acceleration - z.acceleration).norm(), 256 * kEps);
    // Central differences in time.
    const double e = 1e-6;
    const auto pos = [&](double uu) { return dq::hermiteCubic(p0, m0, p1, m1, uu, dt); };
    const V3 v_fd = (pos(u + e / dt) - pos(u - e / dt)) / (2 * e);
    const V3 a_fd = (dq::hermiteCubicState(p0, m0, p1, m1, u + e / dt, dt).velocity -
                     dq::hermiteCubicState(p0, m0, p1, m1, u - e / dt, dt).velocity) /
                    (2 * e);
    EXPECT_LE((v_fd - h.velocity).norm(), 1e-8 * h.velocity.norm());
    EXPECT_LE((a_fd - h.acceleration).norm(), 1e-7 * h.acceleration.norm());
  }
}

TEST(KeyframeVelocities, QuadraticMotionIsExactInside) {
  const V3 c0(1, -1, 2), c1(0.5, 2, -3), c2(-1.5, 0.25, 4);  // p(t) = c0 + c1 t + c2 t^2
  const std::vector<double> times = {0.0, 0.1, 0.45, 0.5, 1.3, 2.0};
  std::vector<V3> pts;
  for (double t : times) pts.push_back(c0 + c1 * t + c2 * t * t);
  const auto m = dq::keyframeVelocities(std::span<const V3>(pts), times);
  for (std::size_t i = 1; i + 1 < pts.size(); ++i)
    EXPECT_LE((m[i] - (c1 + 2 * times[i] * c2)).norm(), 1e-13) << i;
  // Ends: the chord slopes.
  EXPECT_LE((m[0] - (pts[1] - pts[0]) / 0.1).norm(), 1e-13);
  EXPECT_LE((m.back() - (pts[5] - pts[4]) / 0.7).norm(), 1e-13);
}

TEST(CubicR3Curve, InterpolatesIsC1AndReproducesLines) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n(0, 1);
  const std::vector<double> times = {0.0, 0.3, 0.35, 1.0, 2.5};
  std::vector<V3> pts;
  for (std::size_t i = 0; i < times.size(); ++i) pts.emplace_back(n(rng), n(rng), n(rng));
  const dq::CubicR3Curve<double> curve(std::span<const V3>(pts), times);
  for (std::size_t i = 0; i < curve.segmentCount(); ++i) {
    EXPECT_EQ(curve.evaluate(i, 0.0), pts[i]);
    EXPECT_EQ(curve.evaluate(i, 1.0), pts[i + 1]);
    EXPECT_LE((curve.state(i, 0.0).velocity - curve.tangent(i)).norm(),
              1e-12 * std::max(1.0, curve.tangent(i).norm()));
    EXPECT_LE((curve.state(i, 1.0).velocity - curve.tangent(i + 1)).norm(),
              1e-12 * std::max(1.0, curve.tangent(i + 1).norm()));
    const auto cp = curve.bezierControlPoints(i);
    EXPECT_LE((dq::bezierCubic(cp[0], cp[1], cp[2], cp[3], 0.4) - curve.evaluate(i, 0.4)).norm(),
              1e-14);
  }
  // Constant velocity is reproduced exactly.
  const V3 p0(1, 2, 3), v(0.5, -2, 1);
  std::vector<V3> line;
  for (double t : times) line.push_back(p0 + v * t);
  const dq::CubicR3Curve<double> lc(std::span<const V3>(line), times);
  for (std::size_t i = 0; i < lc.segmentCount(); ++i) {
    const dq::R3State<double> s = lc.state(i, 0.6);
    EXPECT_LE((s.position - (p0 + v * (times[i] + 0.6 * lc.duration(i)))).norm(), 1e-14);
    EXPECT_LE((s.velocity - v).norm(), 1e-13);
    EXPECT_LE(s.acceleration.norm(), 1e-11);
  }
}

TEST(CubicR3, TwoPointsAndFloatAndJet) {
  const std::vector<V3> pts = {V3(0, 0, 0), V3(1, 2, 3)};
  const std::vector<double> times = {1.0, 3.0};
  const dq::CubicR3Curve<double> c(std::span<const V3>(pts), times);
  EXPECT_LE((c.evaluate(0, 0.25) - V3(0.25, 0.5, 0.75)).norm(), 4 * kEps);
  std::vector<Eigen::Vector3f> pf = {Eigen::Vector3f(0, 0, 0), Eigen::Vector3f(1, 2, 3)};
  const dq::CubicR3Curve<float> cf(std::span<const Eigen::Vector3f>(pf), times);
  EXPECT_LE((cf.state(0, 0.5f).velocity - Eigen::Vector3f(0.5f, 1.0f, 1.5f)).norm(),
            4 * FLT_EPSILON);
  using J = ceres::Jet<double, 1>;
  const Eigen::Matrix<J, 3, 1> p0 = V3(1, 0, 0).cast<J>(), p1 = V3(0, 1, 2).cast<J>();
  const Eigen::Matrix<J, 3, 1> m0 = V3(0, 1, 0).cast<J>(), m1 = V3(1, 1, 1).cast<J>();
  for (double u : {0.0, 0.3, 1.0}) {
    const Eigen::Matrix<J, 3, 1> p = dq::hermiteCubic(p0, m0, p1, m1, J(u, 0), J(2.0));
    const dq::R3State<double> s =
        dq::hermiteCubicState(V3(1, 0, 0), V3(0, 1, 0), V3(0, 1, 2), V3(1, 1, 1), u, 2.0);
    for (int i = 0; i < 3; ++i)
      EXPECT_NEAR(p[i].v[0], 2.0 * s.velocity[i], 1e-14);  // dp/du = dt * velocity
  }
}

}  // namespace
