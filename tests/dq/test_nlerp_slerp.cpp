// Tests of dq/nlerp.h and dq/slerp.h: endpoints, paths, antipodal / tiny / near-pi inputs,
// the SLERP accuracy requirement (<= 4 eps rotation-angle error for theta in [1e-12, pi - 1e-6]),
// the series threshold one ulp either side, angular velocity against central differences,
// keyframe tangents, float and Jet instantiations.
#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <cfloat>
#include <cmath>
#include <random>
#include <vector>

#include "dq/nlerp.h"
#include "dq/slerp.h"
#include "support/numdiff.h"
#include "support/quat_testing.h"
#include "support/rotation_reference.h"

using namespace dqpose;

namespace {

using test::Ld;
using test::QuatLd;
using test::Vec4Ld;
using Qd = Eigen::Quaterniond;

constexpr double kEps = DBL_EPSILON;

// Long double slerp along the arc from a to b as given (no sign choice).
QuatLd arcRef(const QuatLd& q0, const QuatLd& q1, Ld t) {
  const Vec4Ld a = q0.coeffs() / q0.coeffs().norm();
  const Vec4Ld b = q1.coeffs() / q1.coeffs().norm();
  const Ld angle = 2.0L * std::atan2((a - b).norm(), (a + b).norm());
  if (angle == 0) return dq::quatFromCoeffs(a);
  return dq::quatFromCoeffs(
      Vec4Ld((std::sin((1 - t) * angle) * a + std::sin(t * angle) * b) / std::sin(angle)));
}

Ld angleTo(const Qd& got, const QuatLd& ref) { return test::angleBetweenLd(test::toLd(got), ref); }

// Pairs (q0, q1) over the hard cases: identical, tiny angles, moderate, near pi, exactly pi,
// antipodal (q1 = -q0), random.
std::vector<std::pair<Qd, Qd>> samplePairs() {
  std::mt19937_64 rng(21);
  std::vector<std::pair<Qd, Qd>> out;
  for (const Eigen::Vector3d& phi : test::sampleRotationVectors(20, 13)) {
    const Qd q0 = test::randomQuat(rng);
    Qd q1 = q0 * dq::quatExp(phi);
    q1.coeffs() /= q1.coeffs().norm();
    out.emplace_back(q0, q1);
    out.emplace_back(q0, dq::negated(q1));
  }
  const Qd q = test::randomQuat(rng);
  out.emplace_back(q, q);
  out.emplace_back(q, dq::negated(q));
  out.emplace_back(Qd::Identity(), Qd::Identity());
  return out;
}

// ---------------------------------------------------------------------------------------
// NLERP.

TEST(Nlerp, EndpointsExactAndUnit) {
  for (const auto& [q0, q1] : samplePairs()) {
    const Qd s1 = q0.dot(q1) < 0 ? dq::negated(q1) : q1;
    EXPECT_EQ(dq::nlerp(q0, q1, 0.0).coeffs(), q0.coeffs());
    EXPECT_EQ(dq::nlerp(q0, q1, 1.0).coeffs(), s1.coeffs());
    for (double t : {1e-9, 0.3, 0.5, 0.77}) {
      const Qd r = dq::nlerp(q0, q1, t);
      EXPECT_NEAR(r.norm(), 1.0, 2 * kEps);
      EXPECT_TRUE(test::sameRotation(r, dq::nlerp(q0, dq::negated(q1), t), 2 * kEps));
    }
  }
}

TEST(Nlerp, OnTheSlerpArc) {
  for (const auto& [q0, q1] : samplePairs()) {
    const Ld theta = test::angleBetweenLd(test::toLd(q0), test::toLd(q1));
    // The midpoint is the slerp midpoint; any nlerp point is the slerp point at its own angle.
    EXPECT_LE(static_cast<double>(angleTo(dq::nlerp(q0, q1, 0.5),
                                          test::slerpRef(test::toLd(q0), test::toLd(q1), 0.5L))),
              4 * kEps);
    if (theta < 1e-6L) continue;
    const Qd r = dq::nlerp(q0, q1, 0.3);
    const Ld a0 = test::angleBetweenLd(test::toLd(q0), test::toLd(r));
    EXPECT_LE(
        static_cast<double>(angleTo(r, test::slerpRef(test::toLd(q0), test::toLd(q1), a0 / theta))),
        8 * kEps);
  }
}

TEST(Nlerp, LongPath) {
  std::mt19937_64 rng(4);
  const Qd q0 = test::randomQuat(rng);
  const Qd q1 = q0 * dq::quatExp(Eigen::Vector3d(0.4, -0.2, 0.1));
  const Qd m = dq::nlerp(q0, q1, 0.5, dq::Path::kLong);
  const Qd ref = dq::slerp(q0, q1, 0.5, dq::Path::kLong);
  EXPECT_TRUE(test::sameRotation(m, ref, 4 * kEps));
  EXPECT_EQ(dq::nlerp(q0, q1, 1.0, dq::Path::kLong).coeffs(), (-q1.coeffs()).eval());
}

TEST(Nlerp, AntipodalIsConstant) {
  std::mt19937_64 rng(5);
  const Qd q = test::randomQuat(rng);
  for (double t : {0.0, 0.25, 0.5, 1.0})
    EXPECT_TRUE(test::sameRotation(dq::nlerp(q, dq::negated(q), t), q, kEps));
}

TEST(Nlerp, FloatAndJet) {
  const Eigen::Quaternionf f0 = Eigen::Quaternionf::Identity();
  const Eigen::Quaternionf f1 = dq::quatExp(Eigen::Vector3f(0.5f, 0.1f, -0.2f));
  EXPECT_NEAR(dq::nlerp(f0, f1, 0.4f).norm(), 1.0f, 2 * FLT_EPSILON);
  using J = ceres::Jet<double, 1>;
  const Qd q0 = dq::quatExp(Eigen::Vector3d(0.1, 0.2, 0.3)),
           q1 = dq::quatExp(Eigen::Vector3d(-0.5, 0.4, 1.0));
  for (double t : {0.0, 0.35, 1.0}) {
    const Eigen::Quaternion<J> r = dq::nlerp(dq::quatCast<J>(q0), dq::quatCast<J>(q1), J(t, 0));
    const Eigen::Vector4d fd =
        (dq::nlerp(q0, q1, t + 1e-6).coeffs() - dq::nlerp(q0, q1, t - 1e-6).coeffs()) / 2e-6;
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(r.coeffs()[i].v[0], fd[i], 1e-8);
  }
}

// ---------------------------------------------------------------------------------------
// SLERP.

TEST(Slerp, AccuracyWithinFourEps) {
  const auto bins = test::slerpAccuracyTable(
      [](const Qd& a, const Qd& b, double t) { return dq::slerp(a, b, t); }, 4000);
  for (const test::AccuracyBin& bin : bins) {
    EXPECT_LE(bin.max_error_eps, 4.0)
        << "theta in [" << bin.theta_lo << ", " << bin.theta_hi << ")";
    EXPECT_GT(bin.samples, 0);
  }
}

TEST(Slerp, EndpointsExact) {
  for (const auto& [q0, q1] : samplePairs()) {
    const Qd s1 = q0.dot(q1) < 0 ? dq::negated(q1) : q1;
    EXPECT_EQ(dq::slerp(q0, q1, 0.0).coeffs(), q0.coeffs());
    EXPECT_EQ(dq::slerp(q0, q1, 1.0).coeffs(), s1.coeffs());
    const Qd l1 = q0.dot(q1) > 0 ? dq::negated(q1) : q1;
    EXPECT_EQ(dq::slerp(q0, q1, 1.0, dq::Path::kLong).coeffs(), l1.coeffs());
    EXPECT_EQ(dq::slerpState(q0, q1, 0.0, 1.0).q.coeffs(), q0.coeffs());
    EXPECT_EQ(dq::slerpState(q0, q1, 1.0, 1.0).q.coeffs(), s1.coeffs());
  }
}

TEST(Slerp, ConstantSpeedAndShortestPath) {
  for (const auto& [q0, q1] : samplePairs()) {
    const Ld theta = test::angleBetweenLd(test::toLd(q0), test::toLd(q1));
    for (double t : {0.1, 0.5, 0.9}) {
      const Qd r = dq::slerp(q0, q1, t);
      EXPECT_LE(static_cast<double>(
                    std::fabs(test::angleBetweenLd(test::toLd(q0), test::toLd(r)) - t * theta)),
                4 * kEps);
      EXPECT_TRUE(test::sameRotation(r, dq::slerp(q0, dq::negated(q1), t), 3 * kEps));
      EXPECT_NEAR(r.norm(), 1.0, 4 * kEps);
    }
  }
}

TEST(Slerp, AntipodalAndIdentical) {
  std::mt19937_64 rng(8);
  const Qd q = test::randomQuat(rng);
  for (double t : {0.0, 1e-12, 0.3, 0.5, 1.0}) {
    EXPECT_TRUE(test::sameRotation(dq::slerp(q, dq::negated(q), t), q, kEps));
    EXPECT_TRUE(test::sameRotation(dq::slerp(q, q, t), q, kEps));
    EXPECT_EQ(dq::slerpAngularVelocityBody(q, dq::negated(q), 1.0).norm(), 0.0);
  }
}

TEST(Slerp, ExactlyPi) {
  // q0 . q1 = 0: both ways are pi long; slerp keeps q1 and turns at constant speed.
  const Qd q0 = Qd::Identity();
  const Qd q1 = dq::quatFromXyzw(1.0, 0.0, 0.0, 0.0);
  for (double t : {0.25, 0.5, 0.75}) {
    const Qd r = dq::slerp(q0, q1, t);
    EXPECT_TRUE(test::sameRotation(r, dq::quatExp(Eigen::Vector3d(t * M_PI, 0, 0)), 2 * kEps));
  }
  EXPECT_NEAR((dq::slerpAngularVelocityBody(q0, q1, 2.0) - Eigen::Vector3d(M_PI / 2, 0, 0)).norm(),
              0.0, 4 * kEps);
}

TEST(Slerp, LongPath) {
  for (const auto& [q0, q1] : samplePairs()) {
    const Qd b = q0.dot(q1) > 0 ? dq::negated(q1) : q1;
    if ((q0.coeffs() + b.coeffs()).squaredNorm() == 0) continue;  // full turn: separate test
    for (double t : {0.2, 0.5, 0.8}) {
      const Qd r = dq::slerp(q0, q1, t, dq::Path::kLong);
      // Ill-conditioned as q1 -> q0 along the long way (the plane is lost): error ~ eps / sin(a).
      const Ld sin_a = (test::toLd(q0).coeffs() - test::toLd(b).coeffs()).norm() *
                       (test::toLd(q0).coeffs() + test::toLd(b).coeffs()).norm() / 2;
      EXPECT_LE(static_cast<double>(angleTo(r, arcRef(test::toLd(q0), test::toLd(b), t))),
                8 * kEps / std::min(1.0, static_cast<double>(sin_a)));
    }
    const Ld theta = test::angleBetweenLd(test::toLd(q0), test::toLd(q1));
    EXPECT_NEAR(dq::slerpAngularVelocityBody(q0, q1, 1.0, dq::Path::kLong).norm(),
                static_cast<double>(2 * M_PI - theta), 1e-9);
  }
  // q1 == q0 the long way: a full turn about body x.
  std::mt19937_64 rng(6);
  const Qd q = test::randomQuat(rng);
  const Qd half = dq::slerp(q, q, 0.5, dq::Path::kLong);
  EXPECT_TRUE(test::sameRotation(half, Qd(q * dq::quatFromXyzw(1.0, 0.0, 0.0, 0.0)), 2 * kEps));
  EXPECT_NEAR(
      (dq::slerpAngularVelocityBody(q, q, 1.0, dq::Path::kLong) - Eigen::Vector3d(2 * M_PI, 0, 0))
          .norm(),
      0, 4 * kEps);
}

TEST(Slerp, Extrapolation) {
  const Qd q0 = dq::quatExp(Eigen::Vector3d(0.2, 0.1, -0.3));
  const Qd q1 = dq::quatExp(Eigen::Vector3d(0.1, 0.4, 0.2));
  const Qd rel = q0.conjugate() * q1;
  EXPECT_TRUE(test::sameRotation(dq::slerp(q0, q1, 2.0), Qd(q0 * rel * rel), 8 * kEps));
  EXPECT_TRUE(test::sameRotation(dq::slerp(q0, q1, -1.0), Qd(q0 * rel.conjugate()), 8 * kEps));
}

TEST(Slerp, SeriesCoefficientsAndTruncation) {
  for (std::size_t k = 0; k < dq::kAsinOverXSeries.size(); ++k) {
    const Ld ref = std::tgamma(Ld(2 * k + 1)) /
                   (std::pow(4.0L, Ld(k)) * std::pow(std::tgamma(Ld(k + 1)), 2) * Ld(2 * k + 1));
    EXPECT_LE(std::fabs(dq::kAsinOverXSeries[k] - ref), 16 * LDBL_EPSILON * ref) << "k = " << k;
  }
  for (std::size_t k = 0; k < 5; ++k) {
    EXPECT_EQ(dq::kSlerpAsinOverXSeries[k], dq::kAsinOverXSeries[k]);
    EXPECT_EQ(dq::kSlerpSincSeries[k], dq::kSincSeries[k]);
  }
  for (std::size_t k = 0; k < 8; ++k) {
    EXPECT_EQ(dq::kSlerpSincTailSeries[k], dq::kSincSeries[k + 1]);
    EXPECT_EQ(dq::kSlerpCosTailSeries[k], dq::kCosSeries[k + 1]);
  }
  // Truncation where each series is used, in units of double eps.
  const Ld x2 = 1.01L * Ld(dq::kSlerpSeriesMaxChord2<double>) / 4;  // c^2 <= 1.01
  const Ld x = std::sqrt(x2);
  EXPECT_LE(
      static_cast<double>(std::fabs(dq::detail::horner<long double>(x2, dq::kSlerpAsinOverXSeries) -
                                    std::asin(x) / x) /
                          DBL_EPSILON),
      0.01);
  const Ld y = 1.1L * Ld(dq::kSlerpSeriesMaxChord2<double>);
  EXPECT_LE(static_cast<double>(std::fabs(dq::detail::horner<long double>(y, dq::kSlerpSincSeries) -
                                          test::sincRef(y)) /
                                DBL_EPSILON),
            0.01);
  const Ld m2 = (M_PIl / 4) * (M_PIl / 4) * 1.0001L;
  const Ld m = std::sqrt(m2);
  EXPECT_LE(static_cast<double>(
                std::fabs(1 + m2 * dq::detail::horner<long double>(m2, dq::kSlerpSincTailSeries) -
                          std::sin(m) / m) /
                DBL_EPSILON),
            0.05);
  EXPECT_LE(static_cast<double>(
                std::fabs(1 + m2 * dq::detail::horner<long double>(m2, dq::kSlerpCosTailSeries) -
                          std::cos(m)) /
                DBL_EPSILON),
            0.05);
}

TEST(Slerp, UnitNorm) {
  std::mt19937_64 rng(19);
  std::uniform_real_distribution<double> u(0, 1);
  double worst = 0;
  for (int i = 0; i < 20000; ++i) {
    const Qd a = test::randomUnitQuat(rng), b = test::randomUnitQuat(rng);
    worst = std::max(worst, std::fabs(dq::slerp(a, b, u(rng)).norm() - 1.0));
    worst = std::max(worst, std::fabs(dq::slerp(a, b, u(rng), dq::Path::kLong).norm() - 1.0) / 4);
  }
  EXPECT_LE(worst, 3 * kEps);
}

// One ulp of theta either side of the chord^2 threshold between the series and the closed form.
TEST(Slerp, SeriesThresholdOneUlpEitherSide) {
  std::mt19937_64 rng(12);
  for (int trial = 0; trial < 20; ++trial) {
    const Qd q0 = test::randomQuat(rng);
    const Eigen::Vector3d axis = test::randomUnit(rng);
    const auto chord2 = [&](double th) {
      const Qd q1 = q0 * dq::quatExp(Eigen::Vector3d(th * axis));
      return std::make_pair((q1.coeffs() - q0.coeffs()).squaredNorm(), q1);
    };
    const double thr = dq::kSlerpSeriesMaxChord2<double>;
    double lo = 0.005, hi = 0.05;  // chord^2 = 4 sin^2(theta/4): 6e-6 .. 6e-4
    while (std::nextafter(lo, hi) < hi) {
      const double mid = 0.5 * (lo + hi);
      if (mid == lo || mid == hi) break;
      (chord2(mid).first < thr ? lo : hi) = mid;
    }
    const auto [c_lo, q_lo] = chord2(lo);
    const auto [c_hi, q_hi] = chord2(hi);
    if (!(c_lo < thr && c_hi >= thr)) continue;  // rounding made the family non-monotone here
    for (const Qd& q1 : {q_lo, q_hi}) {
      for (double t : {0.1, 0.5, 0.93}) {
        EXPECT_LE(static_cast<double>(angleTo(dq::slerp(q0, q1, t),
                                              test::slerpRef(test::toLd(q0), test::toLd(q1), t))),
                  4 * kEps);
      }
    }
    const Eigen::Vector3d w_lo = dq::slerpAngularVelocityBody(q0, q_lo, 1.0);
    const Eigen::Vector3d w_hi = dq::slerpAngularVelocityBody(q0, q_hi, 1.0);
    EXPECT_LE((w_lo - w_hi).norm(), 8 * kEps);
  }
}

TEST(Slerp, Float) {
  std::mt19937_64 rng(14);
  std::uniform_real_distribution<double> u(0, 1);
  double worst = 0;
  for (int i = 0; i < 4000; ++i) {
    const double theta = std::pow(10.0, -6 + 6.4 * u(rng));
    const Qd q0d = test::randomQuat(rng);
    const Eigen::Quaternionf q0 = dq::quatCast<float>(q0d);
    Eigen::Quaternionf q1 = dq::quatCast<float>(Qd(
        q0d * dq::quatExp(Eigen::Vector3d(std::min(theta, M_PI - 1e-3) * test::randomUnit(rng)))));
    q1.coeffs() /= q1.coeffs().norm();
    const float t = static_cast<float>(u(rng));
    const Ld err = test::angleBetweenLd(test::toLd(dq::slerp(q0, q1, t)),
                                        test::slerpRef(test::toLd(q0), test::toLd(q1), t));
    worst = std::max(worst, static_cast<double>(err / FLT_EPSILON));
  }
  EXPECT_LE(worst, 4.0);
}

// ---------------------------------------------------------------------------------------
// Angular velocity.

// omega_body = 2 vec(q^* q'), omega_world = 2 vec(q' q^*), q' by central differences.
template <typename F>
std::pair<Eigen::Vector3d, Eigen::Vector3d> numericOmega(const F& curve, double t,
                                                         double h = 1e-6) {
  const Qd q = curve(t);
  Qd qd;
  qd.coeffs() = (curve(t + h).coeffs() - curve(t - h).coeffs()) / (2 * h);
  return {2 * Qd(q.conjugate() * qd).vec(), 2 * Qd(qd * q.conjugate()).vec()};
}

TEST(SlerpVelocity, AgainstCentralDifferencesAndLog) {
  for (const auto& [q0, q1] : samplePairs()) {
    const double dt = 0.7;
    const Eigen::Vector3d wb = dq::slerpAngularVelocityBody(q0, q1, dt);
    const Eigen::Vector3d ww = dq::slerpAngularVelocityWorld(q0, q1, dt);
    // Against the long double log of q0^-1 q1.
    const QuatLd rel = test::toLd(q0).conjugate() * test::toLd(q1);
    const Ld n = rel.vec().norm();
    const Eigen::Matrix<Ld, 3, 1> log_ref =
        n == 0 ? Eigen::Matrix<Ld, 3, 1>::Zero()
               : Eigen::Matrix<Ld, 3, 1>(2 * std::atan2(n, std::fabs(rel.w())) / n *
                                         (rel.w() < 0 ? -1 : 1) * rel.vec());
    EXPECT_LE(static_cast<double>((wb.cast<Ld>() * dt - log_ref).norm()),
              8 * kEps * std::max(1.0, wb.norm() * dt))
        << q0.coeffs().transpose() << " | " << q1.coeffs().transpose();
    EXPECT_LE((ww - q0 * wb).norm(), 8 * kEps * std::max(1.0, wb.norm()));
    const auto curve = [&](double t) { return dq::slerp(q0, q1, t / dt); };
    for (double u : {0.2, 0.5, 0.8}) {
      const auto [nb, nw] = numericOmega(curve, u * dt);
      EXPECT_LE((nb - wb).norm(), 1e-8 * std::max(1.0, wb.norm()));
      EXPECT_LE((nw - ww).norm(), 1e-8 * std::max(1.0, wb.norm()));
      const dq::RotationState<double> s = dq::slerpState(q0, q1, u, dt);
      EXPECT_EQ(s.q.coeffs(), dq::slerp(q0, q1, u).coeffs());
      EXPECT_EQ(s.omega_body, wb);
      EXPECT_EQ(s.omega_world, ww);
      EXPECT_EQ(s.alpha_body.norm(), 0.0);
      EXPECT_EQ(s.alpha_world.norm(), 0.0);
    }
    EXPECT_EQ(dq::slerpAngularAccelerationBody(q0, q1, dt).norm(), 0.0);
    EXPECT_EQ(dq::slerpAngularAccelerationWorld(q0, q1, dt).norm(), 0.0);
  }
}

// ---------------------------------------------------------------------------------------
// Jets.

TEST(SlerpJet, DerivativeInTAndInQ0) {
  using J1 = ceres::Jet<double, 1>;
  using J4 = ceres::Jet<double, 4>;
  for (const auto& [q0, q1] : samplePairs()) {
    // d/dt at interior t, and at t = 0 and 1 (a Jet t with a derivative part is never shortcut).
    for (double t : {0.0, 0.3, 1.0}) {
      const Eigen::Quaternion<J1> r =
          dq::slerp(dq::quatCast<J1>(q0), dq::quatCast<J1>(q1), J1(t, 0));
      const Qd s1 = q0.dot(q1) < 0 ? dq::negated(q1) : q1;
      const Eigen::Vector3d w = dq::slerpAngularVelocityBody(q0, q1, 1.0);
      const Qd qd = dq::slerp(q0, q1, t) * dq::pureQuat(Eigen::Vector3d(0.5 * w));  // q' = 1/2 q w
      for (int i = 0; i < 4; ++i)
        EXPECT_NEAR(r.coeffs()[i].v[0], qd.coeffs()[i], 1e-12 + 4 * kEps * w.norm());
      EXPECT_TRUE(test::sameRotation(dq::quatFromXyzw(r.x().a, r.y().a, r.z().a, r.w().a),
                                     t == 1.0 ? s1 : dq::slerp(q0, q1, t), 4 * kEps));
    }
    // d/dq0 (all four coefficients) against central differences, including q0 == q1.
    Eigen::Quaternion<J4> a;
    for (int i = 0; i < 4; ++i) a.coeffs()[i] = J4(q0.coeffs()[i], i);
    const Eigen::Quaternion<J4> r = dq::slerp(a, dq::quatCast<J4>(q1), J4(0.4));
    const auto f = [&](const Eigen::VectorXd& x) {
      return Eigen::VectorXd(dq::slerp(dq::quatFromCoeffs(Eigen::Vector4d(x)), q1, 0.4).coeffs());
    };
    const Eigen::MatrixXd J_cd = test::centralDiff(f, Eigen::VectorXd(q0.coeffs()), 1e-7);
    Eigen::Matrix4d Jm;
    for (int i = 0; i < 4; ++i) Jm.row(i) = r.coeffs()[i].v.transpose();
    for (int i = 0; i < 4; ++i) EXPECT_TRUE(Jm.row(i).allFinite());
    // Skip pairs whose q0 . q1 changes sign under the perturbation (antipodal-at-pi cases).
    if (std::fabs(q0.dot(q1)) > 1e-5) {
      EXPECT_LE(test::relativeError(Jm, J_cd), 1e-6) << q0.coeffs().transpose();
    }
  }
}

// ---------------------------------------------------------------------------------------
// Keyframe tangents.

TEST(KeyframeAngularVelocities, ConstantRateIsExact) {
  const Eigen::Vector3d rate(0.3, -0.8, 0.5);  // rad/s, body frame
  const Qd start = dq::quatExp(Eigen::Vector3d(0.1, 0.2, 0.3));
  const std::vector<double> times = {0.0, 0.1, 0.35, 0.4, 1.0};  // non-uniform
  std::vector<Qd> keys;
  for (double t : times) keys.push_back(start * dq::quatExp(Eigen::Vector3d(t * rate)));
  keys[2] = dq::negated(keys[2]);  // signs do not matter
  const auto w = dq::keyframeAngularVelocities(std::span<const Qd>(keys), times);
  ASSERT_EQ(w.size(), keys.size());
  for (const Eigen::Vector3d& wi : w) EXPECT_LE((wi - rate).norm(), 1e-13);
}

TEST(KeyframeAngularVelocities, UniformIsMeanOfChords) {
  const std::vector<Qd> keys = {Qd::Identity(), dq::quatExp(Eigen::Vector3d(0.2, 0, 0)),
                                dq::quatExp(Eigen::Vector3d(0.2, 0.3, 0)),
                                dq::quatExp(Eigen::Vector3d(0.1, 0.3, 0.4))};
  const std::vector<double> times = {1.0, 1.5, 2.0, 2.5};
  const auto w = dq::keyframeAngularVelocities(std::span<const Qd>(keys), times);
  for (std::size_t i = 0; i < keys.size(); ++i) {
    const Eigen::Vector3d vm = i > 0 ? dq::slerpAngularVelocityBody(keys[i - 1], keys[i], 0.5)
                                     : Eigen::Vector3d::Zero().eval();
    const Eigen::Vector3d vp = i + 1 < keys.size()
                                   ? dq::slerpAngularVelocityBody(keys[i], keys[i + 1], 0.5)
                                   : Eigen::Vector3d::Zero().eval();
    const Eigen::Vector3d expect = i == 0                 ? vp
                                   : i + 1 == keys.size() ? vm
                                                          : Eigen::Vector3d(0.5 * (vm + vp));
    EXPECT_LE((w[i] - expect).norm(), 4 * kEps);
  }
}

}  // namespace
