// Tests of dq/squad.h: the directional derivative of Jr vs central differences (its coefficient
// derivatives are tested with dq/scalar.h), Shoemake's inner points, segment
// endpoints, analytic velocity / acceleration vs central differences, the C1 curve for
// non-uniform key times, float and Jet instantiations.
#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <cfloat>
#include <cmath>
#include <random>
#include <vector>

#include "dq/squad.h"
#include "support/numdiff.h"
#include "support/quat_testing.h"
#include "support/rotation_reference.h"

using namespace dqpose;

namespace {

using test::Ld;
using Qd = Eigen::Quaterniond;
constexpr double kEps = DBL_EPSILON;

TEST(SquadHelpers, DirectionalTermAgainstCentralDifferences) {
  std::mt19937_64 rng(3);
  for (const Eigen::Vector3d& x : test::sampleRotationVectors(10)) {
    const Eigen::Vector3d v = 0.7 * test::randomUnit(rng) + 0.3 * x;
    const double h = 1e-6;
    const Eigen::Vector3d fd = (dq::rightJacobian(Eigen::Vector3d(x + h * v)) -
                                dq::rightJacobian(Eigen::Vector3d(x - h * v))) /
                               (2 * h) * v;
    EXPECT_LE((dq::rightJacobianDirectionalTerm(x, v) - fd).norm(), 1e-9) << x.transpose();
  }
  // Parallel direction: the term vanishes (Jr(x) x = x for all scalings).
  const Eigen::Vector3d x(0.3, -0.2, 0.5);
  EXPECT_LE(dq::rightJacobianDirectionalTerm(x, Eigen::Vector3d(2 * x)).norm(), 4 * kEps);
}

// ---------------------------------------------------------------------------------------

std::vector<Qd> randomWalk(std::mt19937_64& rng, int n, double step) {
  std::vector<Qd> keys = {test::randomQuat(rng)};
  for (int i = 1; i < n; ++i) {
    Qd q = keys.back() * dq::quatExp(Eigen::Vector3d(step * test::randomUnit(rng)));
    q.coeffs() /= q.coeffs().norm();
    keys.push_back(q);
  }
  return keys;
}

TEST(Squad, InnerPointFormula) {
  std::mt19937_64 rng(4);
  const std::vector<Qd> k = randomWalk(rng, 3, 0.8);
  const Qd s = dq::squadInnerPoint(k[0], k[1], k[2]);
  const Eigen::Vector3d a = dq::quatLog(Qd(k[1].conjugate() * k[2]));
  const Eigen::Vector3d b = dq::quatLog(Qd(k[1].conjugate() * k[0]));
  EXPECT_TRUE(
      test::sameRotation(s, Qd(k[1] * dq::quatExp(Eigen::Vector3d(-(a + b) / 4))), 4 * kEps));
  // Neighbour signs do not matter.
  EXPECT_TRUE(test::sameRotation(s, dq::squadInnerPoint(dq::negated(k[0]), k[1], dq::negated(k[2])),
                                 4 * kEps));
  EXPECT_GT(s.dot(k[1]), 0.7);
  const std::vector<Qd> all = dq::squadInnerPoints(std::span<const Qd>(k));
  EXPECT_EQ(all[0].coeffs(), k[0].coeffs());
  EXPECT_EQ(all[2].coeffs(), k[2].coeffs());
  EXPECT_EQ(all[1].coeffs(), s.coeffs());
}

TEST(Squad, EndpointsAndDegenerateCases) {
  std::mt19937_64 rng(5);
  const std::vector<Qd> k = randomWalk(rng, 4, 0.6);
  const std::vector<Qd> s = dq::squadInnerPoints(std::span<const Qd>(k));
  EXPECT_EQ(dq::squad(k[1], k[2], s[1], s[2], 0.0).coeffs(), k[1].coeffs());
  EXPECT_EQ(dq::squad(k[1], k[2], s[1], s[2], 1.0).coeffs(), k[2].coeffs());
  EXPECT_EQ(dq::squadState(k[1], k[2], s[1], s[2], 0.0, 0.5).q.coeffs(), k[1].coeffs());
  EXPECT_EQ(dq::squadState(k[1], k[2], s[1], s[2], 1.0, 0.5).q.coeffs(), k[2].coeffs());
  // Inner points on the keys: plain slerp.
  for (double u : {0.2, 0.5, 0.7}) {
    EXPECT_TRUE(test::sameRotation(dq::squad(k[0], k[1], k[0], k[1], u), dq::slerp(k[0], k[1], u),
                                   4 * kEps));
  }
  // All keys equal: constant, zero velocity and acceleration.
  const Qd q = k[0];
  const dq::RotationState<double> st = dq::squadState(q, q, q, q, 0.4, 1.0);
  EXPECT_TRUE(test::sameRotation(st.q, q, 2 * kEps));
  EXPECT_LE(st.omega_body.norm() + st.alpha_body.norm(), 1e-15);
}

// Angular velocity and acceleration against central differences of the value (omega) and of
// omega (alpha), body and world frame.
void checkDerivatives(const std::function<Qd(double)>& value,
                      const std::function<dq::RotationState<double>(double)>& state, double t,
                      double tol) {
  const double h = 1e-6;
  const dq::RotationState<double> s = state(t);
  EXPECT_TRUE(test::sameRotation(s.q, value(t), 4 * kEps));
  Qd qd;
  qd.coeffs() = (value(t + h).coeffs() - value(t - h).coeffs()) / (2 * h);
  const Eigen::Vector3d wb = 2 * Qd(s.q.conjugate() * qd).vec();
  const Eigen::Vector3d ww = 2 * Qd(qd * s.q.conjugate()).vec();
  const double scale = std::max(1.0, s.omega_body.norm());
  EXPECT_LE((wb - s.omega_body).norm(), tol * scale) << "t = " << t;
  EXPECT_LE((ww - s.omega_world).norm(), tol * scale) << "t = " << t;
  const Eigen::Vector3d ab = (state(t + h).omega_body - state(t - h).omega_body) / (2 * h);
  const Eigen::Vector3d aw = (state(t + h).omega_world - state(t - h).omega_world) / (2 * h);
  const double ascale = std::max(1.0, s.alpha_body.norm());
  EXPECT_LE((ab - s.alpha_body).norm(), tol * ascale) << "t = " << t;
  EXPECT_LE((aw - s.alpha_world).norm(), tol * ascale) << "t = " << t;
}

TEST(Squad, DerivativesAgainstCentralDifferences) {
  std::mt19937_64 rng(6);
  for (double step : {1e-8, 1e-4, 0.3, 1.2, 2.8}) {
    const std::vector<Qd> k = randomWalk(rng, 4, step);
    const std::vector<Qd> s = dq::squadInnerPoints(std::span<const Qd>(k));
    const double dt = 0.4;
    const auto value = [&](double t) { return dq::squad(k[1], k[2], s[1], s[2], t / dt); };
    const auto state = [&](double t) { return dq::squadState(k[1], k[2], s[1], s[2], t / dt, dt); };
    for (double u : {0.0, 0.1, 0.5, 0.77, 1.0}) checkDerivatives(value, state, u * dt, 2e-7);
  }
}

TEST(SquadCurve, UniformTimesGiveShoemakePoints) {
  std::mt19937_64 rng(7);
  std::vector<Qd> k = randomWalk(rng, 6, 0.7);
  k[3] = dq::negated(k[3]);  // sign flips in the input are aligned away
  const std::vector<double> times = {0, 0.5, 1.0, 1.5, 2.0, 2.5};
  const dq::SquadCurve<double> curve(std::span<const Qd>(k), times);
  std::vector<Qd> aligned = k;
  dq::alignSequence(aligned);
  const std::vector<Qd> s = dq::squadInnerPoints(std::span<const Qd>(aligned));
  for (std::size_t i = 0; i + 1 < k.size(); ++i) {
    EXPECT_LE((curve.outgoing(i).coeffs() - s[i].coeffs()).norm(), 8 * kEps) << i;
    EXPECT_LE((curve.incoming(i).coeffs() - s[i + 1].coeffs()).norm(), 8 * kEps) << i;
    EXPECT_EQ(curve.evaluate(i, 0.0).coeffs(), aligned[i].coeffs());
    EXPECT_EQ(curve.evaluate(i, 1.0).coeffs(), aligned[i + 1].coeffs());
    EXPECT_TRUE(test::sameRotation(curve.evaluate(i, 0.0), k[i], 0.0));
  }
}

TEST(SquadCurve, C1ForNonUniformTimes) {
  std::mt19937_64 rng(8);
  const std::vector<Qd> k = randomWalk(rng, 5, 0.9);
  const std::vector<double> times = {0.0, 0.1, 0.6, 0.7, 2.0};
  const dq::SquadCurve<double> curve(std::span<const Qd>(k), times);
  const auto w = dq::keyframeAngularVelocities(std::span<const Qd>(k), times);
  for (std::size_t i = 0; i < curve.segmentCount(); ++i) {
    const dq::RotationState<double> a = curve.state(i, 0.0), b = curve.state(i, 1.0);
    EXPECT_LE((a.omega_body - w[i]).norm(), 1e-12 * std::max(1.0, w[i].norm())) << i;
    EXPECT_LE((b.omega_body - w[i + 1]).norm(), 1e-12 * std::max(1.0, w[i + 1].norm())) << i;
    const double dt = curve.duration(i);
    const auto value = [&](double t) { return curve.evaluate(i, t / dt); };
    const auto state = [&](double t) { return curve.state(i, t / dt); };
    for (double u : {0.05, 0.5, 0.95}) checkDerivatives(value, state, u * dt, 1e-6);
  }
}

TEST(SquadJet, DerivativeInUAndFloat) {
  using J = ceres::Jet<double, 1>;
  std::mt19937_64 rng(9);
  const std::vector<Qd> k = randomWalk(rng, 4, 0.5);
  const std::vector<Qd> s = dq::squadInnerPoints(std::span<const Qd>(k));
  for (double u : {0.0, 0.4, 1.0}) {
    const Eigen::Quaternion<J> q = dq::squad(dq::quatCast<J>(k[1]), dq::quatCast<J>(k[2]),
                                             dq::quatCast<J>(s[1]), dq::quatCast<J>(s[2]), J(u, 0));
    const dq::RotationState<double> st = dq::squadState(k[1], k[2], s[1], s[2], u, 1.0);
    const Qd qd = st.q * dq::pureQuat(Eigen::Vector3d(0.5 * st.omega_body));
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(q.coeffs()[i].v[0], qd.coeffs()[i], 1e-13);
  }
  // Identical keys with Jets: finite derivatives (series branches everywhere).
  const Eigen::Quaternion<J> one = dq::quatCast<J>(k[0]);
  const dq::RotationState<J> sj = dq::squadState(one, one, one, one, J(0.3, 0), J(1.0));
  for (int i = 0; i < 3; ++i)
    EXPECT_TRUE(std::isfinite(sj.alpha_body[i].v[0]) && std::isfinite(sj.omega_body[i].a));
  // float.
  std::vector<Eigen::Quaternionf> kf;
  for (const Qd& q : k) kf.push_back(dq::quatCast<float>(q));
  const std::vector<double> times = {0, 1, 2, 3};
  const dq::SquadCurve<float> cf(std::span<const Eigen::Quaternionf>(kf), times);
  const dq::SquadCurve<double> cd(std::span<const Qd>(k), times);
  const dq::RotationState<float> a = cf.state(1, 0.3f);
  const dq::RotationState<double> b = cd.state(1, 0.3);
  EXPECT_LE((a.omega_body.cast<double>() - b.omega_body).norm(), 32 * FLT_EPSILON);
  EXPECT_LE((a.alpha_body.cast<double>() - b.alpha_body).norm(), 64 * FLT_EPSILON);
}

}  // namespace
