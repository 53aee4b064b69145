// Tests of dq/bezier.h: the cumulative Bernstein basis, Bézier quaternion curves of any degree
// (endpoints, degree 1 = slerp, endpoint velocities n omega_1 / n omega_n, derivatives vs
// central differences), the piecewise cubic curve through keyframes (interpolation, C1 in time
// for non-uniform times, constant-rate reproduction), float and Jet instantiations.
#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <cfloat>
#include <cmath>
#include <functional>
#include <random>
#include <vector>

#include "dq/bezier.h"
#include "support/quat_testing.h"
#include "support/rotation_reference.h"

using namespace dqpose;

namespace {

using test::Ld;
using Qd = Eigen::Quaterniond;
constexpr double kEps = DBL_EPSILON;

Ld binom(int n, int k) {
  return std::tgamma(Ld(n + 1)) / (std::tgamma(Ld(k + 1)) * std::tgamma(Ld(n - k + 1)));
}

Ld cumulativeRef(int n, int i, Ld t) {
  Ld s = 0;
  for (int j = i; j <= n; ++j) s += binom(n, j) * std::pow(t, Ld(j)) * std::pow(1 - t, Ld(n - j));
  return s;
}

TEST(CumulativeBernstein, ValuesDerivativesAndEnds) {
  for (int n = 1; n <= 7; ++n) {
    std::vector<double> b(n + 1), d1(n + 1), d2(n + 1), scratch(3 * (n + 1));
    for (double t : {0.0, 1e-9, 0.2, 0.5, 0.81, 1.0}) {
      dq::cumulativeBernstein(n, t, b.data(), d1.data(), d2.data(), scratch.data());
      EXPECT_EQ(b[0], 1.0);
      for (int i = 1; i <= n; ++i) {
        EXPECT_NEAR(b[i], static_cast<double>(cumulativeRef(n, i, t)), 4 * kEps)
            << n << " " << i << " " << t;
        const double h = 1e-5;
        const Ld fd1 = (cumulativeRef(n, i, t + h) - cumulativeRef(n, i, t - h)) / (2 * h);
        const Ld fd2 =
            (cumulativeRef(n, i, t + h) - 2 * cumulativeRef(n, i, t) + cumulativeRef(n, i, t - h)) /
            (h * h);
        EXPECT_NEAR(d1[i], static_cast<double>(fd1), 1e-8 * n * n);
        EXPECT_NEAR(d2[i], static_cast<double>(fd2), 1e-5 * n * n * n);
        if (t == 0.0) {
          EXPECT_EQ(b[i], 0.0);
        }
        if (t == 1.0) {
          EXPECT_EQ(b[i], 1.0);
        }
      }
    }
  }
}

std::vector<Qd> randomWalk(std::mt19937_64& rng, int n, double step) {
  std::vector<Qd> keys = {test::randomQuat(rng)};
  for (int i = 1; i < n; ++i) {
    Qd q = keys.back() * dq::quatExp(Eigen::Vector3d(step * test::randomUnit(rng)));
    q.coeffs() /= q.coeffs().norm();
    keys.push_back(q);
  }
  return keys;
}

void checkDerivatives(const std::function<Qd(double)>& value,
                      const std::function<dq::RotationState<double>(double)>& state, double t,
                      double tol) {
  const double h = 1e-6;
  const dq::RotationState<double> s = state(t);
  EXPECT_TRUE(test::sameRotation(s.q, value(t), 4 * kEps));
  Qd qd;
  qd.coeffs() = (value(t + h).coeffs() - value(t - h).coeffs()) / (2 * h);
  const double scale = std::max(1.0, s.omega_body.norm());
  EXPECT_LE((2 * Qd(s.q.conjugate() * qd).vec() - s.omega_body).norm(), tol * scale) << "t = " << t;
  EXPECT_LE((2 * Qd(qd * s.q.conjugate()).vec() - s.omega_world).norm(), tol * scale)
      << "t = " << t;
  const double ascale = std::max(1.0, s.alpha_body.norm());
  EXPECT_LE(((state(t + h).omega_body - state(t - h).omega_body) / (2 * h) - s.alpha_body).norm(),
            tol * ascale);
  EXPECT_LE(
      ((state(t + h).omega_world - state(t - h).omega_world) / (2 * h) - s.alpha_world).norm(),
      tol * ascale);
}

TEST(BezierQuaternion, EndpointsAndDegreeOne) {
  std::mt19937_64 rng(3);
  for (int n : {1, 2, 3, 5}) {
    const std::vector<Qd> cp = randomWalk(rng, n + 1, 0.7);
    const std::span<const Qd> s(cp);
    EXPECT_EQ(dq::bezierQuaternion(s, 0.0).coeffs(), cp[0].coeffs());
    EXPECT_EQ(dq::bezierQuaternion(s, 1.0).coeffs(), cp[n].coeffs());
    EXPECT_EQ(dq::bezierQuaternionState(s, 1.0, 2.0).q.coeffs(), cp[n].coeffs());
    EXPECT_EQ(dq::bezierQuaternionState(s, 0.0, 2.0).q.coeffs(), cp[0].coeffs());
    // Without the t == 1 shortcut (a Jet t) the product ends at q_n within a few ulp.
    using J = ceres::Jet<double, 1>;
    std::vector<Eigen::Quaternion<J>> cj;
    for (const Qd& q : cp) cj.push_back(dq::quatCast<J>(q));
    const Eigen::Quaternion<J> end =
        dq::bezierQuaternion(std::span<const Eigen::Quaternion<J>>(cj), J(1.0, 0));
    EXPECT_TRUE(test::sameRotation(dq::quatFromXyzw(end.x().a, end.y().a, end.z().a, end.w().a),
                                   cp[n], 8 * kEps));
  }
  const std::vector<Qd> two = randomWalk(rng, 2, 1.5);
  for (double t : {0.1, 0.5, 0.9}) {
    EXPECT_TRUE(test::sameRotation(dq::bezierQuaternion(std::span<const Qd>(two), t),
                                   dq::slerp(two[0], two[1], t), 4 * kEps));
  }
  // All control points equal: constant.
  const std::vector<Qd> same(4, two[0]);
  const dq::RotationState<double> st =
      dq::bezierQuaternionState(std::span<const Qd>(same), 0.3, 1.0);
  EXPECT_TRUE(test::sameRotation(st.q, two[0], 2 * kEps));
  EXPECT_EQ(st.omega_body.norm() + st.alpha_body.norm(), 0.0);
}

TEST(BezierQuaternion, FixedAndRuntimeDegreeAgree) {
  std::mt19937_64 rng(4);
  const std::vector<Qd> cp = randomWalk(rng, 6, 0.5);
  std::array<Qd, 6> arr;
  std::copy(cp.begin(), cp.end(), arr.begin());
  const dq::BezierQuaternionSegment<double, 5> seg(arr);
  for (double t : {0.0, 0.3, 0.6, 1.0}) {
    EXPECT_EQ(seg.evaluate(t).coeffs(), dq::bezierQuaternion(std::span<const Qd>(cp), t).coeffs());
    const dq::RotationState<double> a = seg.state(t, 0.5),
                                    b = dq::bezierQuaternionState(std::span<const Qd>(cp), t, 0.5);
    EXPECT_EQ(a.omega_body, b.omega_body);
    EXPECT_EQ(a.alpha_world, b.alpha_world);
  }
}

TEST(BezierQuaternion, EndVelocitiesAreNOmega) {
  std::mt19937_64 rng(5);
  for (int n : {2, 3, 4}) {
    const std::vector<Qd> cp = randomWalk(rng, n + 1, 0.6);
    const double dt = 0.8;
    const dq::RotationState<double> a = dq::bezierQuaternionState(std::span<const Qd>(cp), 0.0, dt);
    const dq::RotationState<double> b = dq::bezierQuaternionState(std::span<const Qd>(cp), 1.0, dt);
    const Eigen::Vector3d w1 = dq::quatLog(Qd(cp[0].conjugate() * cp[1]));
    const Eigen::Vector3d wn = dq::quatLog(Qd(cp[n - 1].conjugate() * cp[n]));
    EXPECT_LE((a.omega_body - n * w1 / dt).norm(), 1e-14);
    EXPECT_LE((b.omega_body - n * wn / dt).norm(), 1e-14);
  }
}

TEST(BezierQuaternion, DerivativesAgainstCentralDifferences) {
  std::mt19937_64 rng(6);
  for (int n : {2, 3, 5}) {
    for (double step : {1e-8, 0.4, 1.5}) {
      const std::vector<Qd> cp = randomWalk(rng, n + 1, step);
      const double dt = 1.3;
      const auto value = [&](double t) {
        return dq::bezierQuaternion(std::span<const Qd>(cp), t / dt);
      };
      const auto state = [&](double t) {
        return dq::bezierQuaternionState(std::span<const Qd>(cp), t / dt, dt);
      };
      for (double u : {0.0, 0.25, 0.5, 0.9}) checkDerivatives(value, state, u * dt, 1e-7);
    }
  }
}

TEST(CubicBezierCurve, InterpolatesAndIsC1) {
  std::mt19937_64 rng(7);
  std::vector<Qd> k = randomWalk(rng, 6, 0.8);
  k[2] = dq::negated(k[2]);
  const std::vector<double> times = {0.0, 0.2, 0.9, 1.0, 1.4, 3.0};
  const dq::CubicBezierQuaternionCurve<double> curve(std::span<const Qd>(k), times);
  const auto w = dq::keyframeAngularVelocities(std::span<const Qd>(k), times);
  ASSERT_EQ(curve.segmentCount(), 5u);
  for (std::size_t i = 0; i < curve.segmentCount(); ++i) {
    EXPECT_TRUE(test::sameRotation(curve.evaluate(i, 0.0), k[i], 0.0));
    EXPECT_TRUE(test::sameRotation(curve.evaluate(i, 1.0), k[i + 1], 0.0));
    const dq::RotationState<double> a = curve.state(i, 0.0), b = curve.state(i, 1.0);
    EXPECT_LE((a.omega_body - w[i]).norm(), 1e-13 * std::max(1.0, w[i].norm()));
    EXPECT_LE((b.omega_body - w[i + 1]).norm(), 1e-12 * std::max(1.0, w[i + 1].norm()));
    const double dt = curve.duration(i);
    const auto value = [&](double t) { return curve.evaluate(i, t / dt); };
    const auto state = [&](double t) { return curve.state(i, t / dt); };
    for (double u : {0.1, 0.5, 0.8}) checkDerivatives(value, state, u * dt, 1e-6);
    const auto cp = curve.controlPoints(i);
    EXPECT_TRUE(test::sameRotation(dq::bezierQuaternion(std::span<const Qd>(cp.data(), 4), 0.37),
                                   curve.evaluate(i, 0.37), 16 * kEps));
  }
}

TEST(CubicBezierCurve, ReproducesConstantRate) {
  const Eigen::Vector3d rate(0.5, -1.0, 0.25);
  const Qd start = dq::quatExp(Eigen::Vector3d(0.3, 0.0, -0.2));
  const std::vector<double> times = {0.0, 0.3, 0.5, 1.2};
  std::vector<Qd> k;
  for (double t : times) k.push_back(start * dq::quatExp(Eigen::Vector3d(t * rate)));
  const dq::CubicBezierQuaternionCurve<double> curve(std::span<const Qd>(k), times);
  for (std::size_t i = 0; i < curve.segmentCount(); ++i) {
    for (double u : {0.2, 0.6}) {
      const double t = times[i] + u * curve.duration(i);
      const dq::RotationState<double> s = curve.state(i, u);
      EXPECT_TRUE(
          test::sameRotation(s.q, Qd(start * dq::quatExp(Eigen::Vector3d(t * rate))), 1e-14));
      EXPECT_LE((s.omega_body - rate).norm(), 1e-13);
      EXPECT_LE(s.alpha_body.norm(), 1e-12);
    }
  }
}

TEST(BezierJetAndFloat, Instantiations) {
  using J = ceres::Jet<double, 1>;
  std::mt19937_64 rng(8);
  const std::vector<Qd> k = randomWalk(rng, 4, 0.6);
  const std::vector<double> times = {0, 0.5, 1.5, 2};
  std::vector<Eigen::Quaternion<J>> kj;
  for (const Qd& q : k) kj.push_back(dq::quatCast<J>(q));
  const dq::CubicBezierQuaternionCurve<J> cj(std::span<const Eigen::Quaternion<J>>(kj), times);
  const dq::CubicBezierQuaternionCurve<double> cd(std::span<const Qd>(k), times);
  for (double u : {0.0, 0.45, 1.0}) {
    const Eigen::Quaternion<J> q = cj.evaluate(1, J(u, 0));
    const dq::RotationState<double> s = cd.state(1, u);
    const Qd qd = s.q * dq::pureQuat(Eigen::Vector3d(0.5 * s.omega_body * cd.duration(1)));
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(q.coeffs()[i].v[0], qd.coeffs()[i], 1e-13);
  }
  std::vector<Eigen::Quaternionf> kf;
  for (const Qd& q : k) kf.push_back(dq::quatCast<float>(q));
  const dq::CubicBezierQuaternionCurve<float> cf(std::span<const Eigen::Quaternionf>(kf), times);
  const dq::RotationState<float> a = cf.state(2, 0.3f);
  const dq::RotationState<double> b = cd.state(2, 0.3);
  EXPECT_TRUE(test::sameRotation(dq::quatCast<double>(a.q), b.q, 8 * FLT_EPSILON));
  EXPECT_LE((a.alpha_body.cast<double>() - b.alpha_body).norm(),
            64 * FLT_EPSILON * std::max(1.0, b.alpha_body.norm()));
}

}  // namespace
