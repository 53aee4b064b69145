// Tests of dq/exp_log.h: quatExp / quatLog / quatPow / rotationAngle against long double
// references over identity, tiny, near-pi (w = +-1e-12, w = 0, w < 0), antipodal and random
// inputs; float, double and ceres::Jet instantiations (Jet gradients at theta = 0 and near pi
// against central differences). The SO3 Jacobians are tested through the group interface
// (tests/dq/test_lie_group.cpp).
#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <cfloat>
#include <cmath>
#include <random>
#include <vector>

#include "dq/exp_log.h"
#include "support/numdiff.h"
#include "support/quat_testing.h"
#include "support/rotation_reference.h"

using namespace dqpose;

namespace {

using test::Ld;
using test::QuatLd;
using test::Vec3Ld;

constexpr double kEps = DBL_EPSILON;

QuatLd expRef(const Vec3Ld& phi) {
  const Ld theta2 = phi.squaredNorm();
  const Ld s = 0.5L * test::sincRef(0.25L * theta2);
  return dq::quatFromXyzw(s * phi[0], s * phi[1], s * phi[2], test::cosRef(0.25L * theta2));
}

Vec3Ld logRef(const QuatLd& q) {
  const Ld n = q.vec().norm();
  if (n == 0) return Vec3Ld::Zero();
  const Ld k = 2.0L * std::atan2(n, std::fabs(q.w())) / n;
  return (q.w() < 0 ? -k : k) * q.vec();
}

// Unit quaternion with the given w and a random axis (w in [-1, 1]).
Eigen::Quaterniond quatWithW(double w, std::mt19937_64& rng) {
  const Eigen::Vector3d axis = test::randomUnit(rng);
  const double s = std::sqrt((1.0 - w) * (1.0 + w));
  return dq::quatFromXyzw(s * axis.x(), s * axis.y(), s * axis.z(), w);
}

// The hard quaternions: identity, tiny angles, near pi from both sides, w = 0, w < 0, random.
std::vector<Eigen::Quaterniond> sampleQuaternions() {
  std::mt19937_64 rng(3);
  std::vector<Eigen::Quaterniond> out;
  for (const Eigen::Vector3d& phi : test::sampleRotationVectors()) out.push_back(dq::quatExp(phi));
  for (double w : {1e-12, -1e-12, 0.0, -1e-4, -0.3, -0.999, -1.0}) out.push_back(quatWithW(w, rng));
  for (int i = 0; i < 20; ++i) out.push_back(test::randomQuat(rng));
  for (std::size_t i = 0, n = out.size(); i < n; ++i)
    out.push_back(dq::negated(out[i]));  // antipodal copies
  return out;
}

double coeffError(const Eigen::Quaterniond& q, const QuatLd& ref) {
  return static_cast<double>((test::toLd(q).coeffs() - ref.coeffs()).cwiseAbs().maxCoeff());
}

// ---------------------------------------------------------------------------------------

TEST(QuatExp, MatchesLongDoubleReference) {
  for (const Eigen::Vector3d& phi : test::sampleRotationVectors(40)) {
    const Eigen::Quaterniond q = dq::quatExp(phi);
    EXPECT_LE(coeffError(q, expRef(phi.cast<Ld>())), 1.5 * kEps) << phi.transpose();
    EXPECT_LE(std::fabs(q.norm() - 1.0), 2 * kEps);
  }
  // Identity exactly.
  const Eigen::Quaterniond e = dq::quatExp(Eigen::Vector3d::Zero());
  EXPECT_EQ(e.w(), 1.0);
  EXPECT_EQ(e.vec().norm(), 0.0);
  // theta = 2 pi is the identity rotation, quaternion -1.
  const Eigen::Quaterniond full = dq::quatExp(Eigen::Vector3d(0, 0, 2 * M_PI));
  EXPECT_NEAR(full.w(), -1.0, 2 * kEps);
}

TEST(QuatExp, Float) {
  for (const Eigen::Vector3d& phi : test::sampleRotationVectors(40)) {
    const Eigen::Vector3f pf = phi.cast<float>();
    const Eigen::Quaternionf q = dq::quatExp(pf);
    const QuatLd ref = expRef(pf.cast<Ld>());
    EXPECT_LE(static_cast<double>((test::toLd(q).coeffs() - ref.coeffs()).cwiseAbs().maxCoeff()),
              1.5 * FLT_EPSILON);
  }
}

TEST(QuatLog, MatchesLongDoubleReference) {
  for (const Eigen::Quaterniond& q : sampleQuaternions()) {
    const Eigen::Vector3d phi = dq::quatLog(q);
    const Vec3Ld ref = logRef(test::toLd(q));
    EXPECT_LE(static_cast<double>((phi.cast<Ld>() - ref).norm()),
              2 * kEps * std::max(1.0, phi.norm()))
        << q.coeffs().transpose();
    EXPECT_LE(phi.norm(), M_PI + 4 * kEps);
  }
}

TEST(QuatLog, SignInvariantAndNormInvariant) {
  for (const Eigen::Quaterniond& q : sampleQuaternions()) {
    if (q.w() == 0) continue;
    EXPECT_EQ(dq::quatLog(q), dq::quatLog(dq::negated(q))) << q.coeffs().transpose();
    Eigen::Quaterniond scaled = q;
    scaled.coeffs() *= 3.0;
    EXPECT_LE((dq::quatLog(scaled) - dq::quatLog(q)).norm(),
              4 * kEps * std::max(1.0, dq::quatLog(q).norm()));
  }
  // w == 0 exactly: theta = pi, the sign of v is kept; both are the same rotation.
  const Eigen::Quaterniond h = dq::quatFromXyzw(0.6, 0.0, 0.8, 0.0);
  EXPECT_NEAR((dq::quatLog(h) - M_PI * Eigen::Vector3d(0.6, 0.0, 0.8)).norm(), 0.0, 4 * kEps);
  EXPECT_NEAR((dq::quatLog(dq::negated(h)) + M_PI * Eigen::Vector3d(0.6, 0.0, 0.8)).norm(), 0.0,
              4 * kEps);
  EXPECT_TRUE(test::sameRotation(dq::quatExp(dq::quatLog(h)),
                                 dq::quatExp(dq::quatLog(dq::negated(h))), 4 * kEps));
}

TEST(QuatLog, Identity) {
  EXPECT_EQ(dq::quatLog(Eigen::Quaterniond::Identity()).norm(), 0.0);
  EXPECT_EQ(dq::quatLog(dq::negated(Eigen::Quaterniond::Identity())).norm(), 0.0);
}

TEST(QuatExpLog, RoundTrips) {
  for (const Eigen::Vector3d& phi : test::sampleRotationVectors(40)) {
    const Eigen::Vector3d back = dq::quatLog(dq::quatExp(phi));
    if (phi.norm() < M_PI - 1e-6) {
      EXPECT_LE((back - phi).norm(), 3 * kEps * std::max(1.0, phi.norm())) << phi.transpose();
    } else {
      // Near pi the exp is good to ~eps in w, so the angle (and axis sign at pi) is up to ~eps/|v|.
      EXPECT_TRUE(test::sameRotation(dq::quatExp(back), dq::quatExp(phi), 4 * kEps));
    }
  }
  for (const Eigen::Quaterniond& q : sampleQuaternions()) {
    EXPECT_TRUE(test::sameRotation(dq::quatExp(dq::quatLog(q)), q, 3 * kEps));
  }
}

TEST(QuatLog, Float) {
  for (const Eigen::Quaterniond& qd : sampleQuaternions()) {
    const Eigen::Quaternionf q = dq::quatCast<float>(qd);
    const Eigen::Vector3f phi = dq::quatLog(q);
    const Vec3Ld ref = logRef(test::toLd(q));
    EXPECT_LE(static_cast<double>((phi.cast<Ld>() - ref).norm()),
              2 * FLT_EPSILON * std::max(1.0f, phi.norm()));
  }
}

TEST(QuatPow, EndsAndSlerpReference) {
  for (const Eigen::Quaterniond& q : sampleQuaternions()) {
    const Eigen::Quaterniond p0 = dq::quatPow(q, 0.0);
    EXPECT_EQ(p0.w(), 1.0);
    EXPECT_EQ(p0.vec().norm(), 0.0);
    EXPECT_TRUE(test::sameRotation(dq::quatPow(q, 1.0), q, 3 * kEps));
    // q^t = slerp(1, q, t) along the shortest way (long double reference).
    const QuatLd one = dq::quatIdentity<Ld>();
    for (double t : {1e-12, 0.25, 0.5, 0.9, 2.0}) {
      const Eigen::Quaterniond p = dq::quatPow(q, t);
      const Ld err = test::angleBetweenLd(test::toLd(p), test::slerpRef(one, test::toLd(q), Ld(t)));
      EXPECT_LE(static_cast<double>(err), 4 * kEps * std::max(1.0, t))
          << "t = " << t << " q = " << q.coeffs().transpose();
    }
    // q and -q have the same powers, except at w == 0 exactly (theta = pi, two shortest ways:
    // the sign of v picks the axis, documented).
    if (q.w() != 0) {
      EXPECT_TRUE(
          test::sameRotation(dq::quatPow(q, 0.3), dq::quatPow(dq::negated(q), 0.3), 2 * kEps));
    } else {
      EXPECT_TRUE(
          test::sameRotation(dq::quatPow(q, 0.3), dq::quatPow(dq::negated(q), -0.3), 2 * kEps));
    }
    // (q^(1/2))^2 = q.
    const Eigen::Quaterniond h = dq::quatPow(q, 0.5);
    EXPECT_TRUE(test::sameRotation(Eigen::Quaterniond(h * h), q, 4 * kEps));
  }
}

TEST(RotationAngle, MatchesLongDouble) {
  for (const Eigen::Quaterniond& q : sampleQuaternions()) {
    const double a = dq::rotationAngle(q);
    const Ld ref = test::angleBetweenLd(dq::quatIdentity<Ld>(), test::toLd(q));
    EXPECT_LE(std::fabs(static_cast<double>(a - ref)), 2 * kEps * std::max(1.0, a));
    EXPECT_EQ(a, dq::rotationAngle(dq::negated(q)));
  }
  EXPECT_EQ(dq::rotationAngle(dq::quatFromXyzw(0.0, 1.0, 0.0, 0.0)), M_PI);
  EXPECT_NEAR(dq::rotationAngle(dq::quatExp(Eigen::Vector3d(1e-12, 0, 0))), 1e-12, 1e-28);
}

Eigen::VectorXd toX(const Eigen::Vector3d& v) { return Eigen::VectorXd(v); }

// ---------------------------------------------------------------------------------------
// Jets.

using Jet3 = ceres::Jet<double, 3>;
using Jet4 = ceres::Jet<double, 4>;

Eigen::Matrix<Jet3, 3, 1> seeded3(const Eigen::Vector3d& v) {
  Eigen::Matrix<Jet3, 3, 1> j;
  for (int i = 0; i < 3; ++i) j[i] = Jet3(v[i], i);
  return j;
}

TEST(ExpLogJet, QuatExpGradient) {
  // At theta = 0: d exp / d phi = [I/2; 0] exactly, no NaN.
  {
    const Eigen::Quaternion<Jet3> q = dq::quatExp(seeded3(Eigen::Vector3d::Zero()));
    for (int i = 0; i < 3; ++i) {
      for (int k = 0; k < 3; ++k) EXPECT_EQ(q.coeffs()[i].v[k], i == k ? 0.5 : 0.0);
      EXPECT_EQ(q.w().v[i], 0.0);
    }
  }
  for (const Eigen::Vector3d& phi : test::sampleRotationVectors(10)) {
    const Eigen::Quaternion<Jet3> q = dq::quatExp(seeded3(phi));
    const auto f = [](const Eigen::VectorXd& x) {
      return Eigen::VectorXd(dq::quatExp(Eigen::Vector3d(x)).coeffs());
    };
    const Eigen::MatrixXd J_cd = test::centralDiff(f, toX(phi), 1e-6);
    Eigen::Matrix<double, 4, 3> J;
    for (int r = 0; r < 4; ++r) J.row(r) = q.coeffs()[r].v.transpose();
    EXPECT_LE(test::relativeError(J, J_cd), 1e-9) << phi.transpose();
  }
}

TEST(ExpLogJet, QuatLogGradient) {
  std::mt19937_64 rng(9);
  std::vector<Eigen::Quaterniond> qs = {Eigen::Quaterniond::Identity(),
                                        dq::quatExp(Eigen::Vector3d(1e-12, 0, 0)),
                                        dq::quatExp(Eigen::Vector3d(0, 1e-8, 1e-8)),
                                        dq::quatExp(Eigen::Vector3d(0, 0, 1e-4)),
                                        quatWithW(1e-4, rng),
                                        quatWithW(-1e-4, rng),
                                        quatWithW(-0.5, rng)};
  for (int i = 0; i < 5; ++i) qs.push_back(test::randomQuat(rng));
  for (const Eigen::Quaterniond& q : qs) {
    Eigen::Quaternion<Jet4> qj;
    for (int i = 0; i < 4; ++i) qj.coeffs()[i] = Jet4(q.coeffs()[i], i);
    const Eigen::Matrix<Jet4, 3, 1> phi = dq::quatLog(qj);
    const auto f = [](const Eigen::VectorXd& x) {
      return Eigen::VectorXd(dq::quatLog(dq::quatFromCoeffs(Eigen::Vector4d(x))));
    };
    const Eigen::MatrixXd J_cd = test::centralDiff(f, Eigen::VectorXd(q.coeffs()), 1e-7);
    Eigen::Matrix<double, 3, 4> J;
    for (int r = 0; r < 3; ++r) J.row(r) = phi[r].v.transpose();
    EXPECT_LE(test::relativeError(J, J_cd), 1e-7) << q.coeffs().transpose();
  }
  // Identity: d log / d v = 2 I, d log / d w = 0.
  Eigen::Quaternion<Jet4> one;
  for (int i = 0; i < 4; ++i) one.coeffs()[i] = Jet4(i == 3 ? 1.0 : 0.0, i);
  const Eigen::Matrix<Jet4, 3, 1> phi = dq::quatLog(one);
  for (int r = 0; r < 3; ++r) {
    for (int k = 0; k < 4; ++k) EXPECT_EQ(phi[r].v[k], r == k ? 2.0 : 0.0);
  }
  // w = +-1e-12 and w = 0: finite derivatives (the log jumps across w = 0, so no central
  // difference there).
  for (double w : {1e-12, -1e-12, 0.0}) {
    const Eigen::Quaterniond q = quatWithW(w, rng);
    Eigen::Quaternion<Jet4> qj;
    for (int i = 0; i < 4; ++i) qj.coeffs()[i] = Jet4(q.coeffs()[i], i);
    const Eigen::Matrix<Jet4, 3, 1> p = dq::quatLog(qj);
    for (int r = 0; r < 3; ++r) EXPECT_TRUE(p[r].v.allFinite());
  }
}

}  // namespace
