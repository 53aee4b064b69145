// ScLERP: endpoints bit for bit, constant-twist motions, zero-pitch circles, pure and near-pure
// translations, rotations pi apart, antipodal inputs, left invariance, twists, velocity and
// acceleration against central differences; float and Jet.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "ceres/jet.h"
#include "dq/sclerp.h"
#include "dq/screw.h"
#include "dq_testing.h"
#include "support/numdiff.h"

using namespace dqpose;

namespace {

using dq::DualQuaterniond;
using test::kEps;
using test::Vector6d;

const double kTs[] = {0.0,         1e-12, 0.1, 0.25,        0.5 - 1e-16, 0.5,
                      0.5 + 1e-16, 0.7,   0.9, 1.0 - 1e-12, 1.0};

std::vector<std::pair<DualQuaterniond, DualQuaterniond>> samplePairs() {
  std::mt19937_64 rng(1);
  std::vector<std::pair<DualQuaterniond, DualQuaterniond>> out;
  for (const test::TwistSample& s : test::sampleTwists()) {
    const DualQuaterniond a = test::randomPose(rng);
    out.emplace_back(a, a * DualQuaterniond::exp(s.xi));
  }
  for (int i = 0; i < 10; ++i) out.emplace_back(test::randomPose(rng), test::randomPose(rng));
  return out;
}

TEST(Sclerp, EndpointsBitForBit) {
  for (const auto& [a, b] : samplePairs()) {
    EXPECT_EQ(dq::sclerp(a, b, 0.0).coeffs(), a.coeffs());
    const DualQuaterniond b_aligned = a.real().coeffs().dot(b.real().coeffs()) < 0 ? -b : b;
    EXPECT_EQ(dq::sclerp(a, b, 1.0).coeffs(), b_aligned.coeffs());
  }
}

TEST(Sclerp, ReproducesConstantTwistMotion) {
  // b = a exp(xi) with |omega| < pi: sclerp(a, b, t) = a exp(t xi) for all t, checked against
  // a long double evaluation of a exp(t xi).
  std::mt19937_64 rng(2);
  for (const test::TwistSample& s : test::sampleTwists()) {
    SCOPED_TRACE(s.name);
    if (s.xi.tail<3>().norm() > M_PI - 1e-6) continue;
    const DualQuaterniond a = test::randomPose(rng, 5.0);
    const DualQuaterniond b = a * DualQuaterniond::exp(s.xi);
    EXPECT_LE((dq::sclerpBodyTwist(a, b) - s.xi).cwiseAbs().maxCoeff(),
              64 * kEps * std::max(1.0, s.xi.norm()));
    for (double t : kTs) {
      const dq::DualQuaternion<long double> ref =
          a.cast<long double>() * dq::DualQuaternion<long double>::exp(static_cast<long double>(t) *
                                                                       s.xi.cast<long double>());
      const test::PoseL ref_pose{ref.rotationMatrix(), ref.translation()};
      EXPECT_LE(test::poseErrorL(dq::sclerp(a, b, t), ref_pose),
                64 * kEps * std::max(1.0, s.xi.norm()))
          << t;
    }
  }
}

TEST(Sclerp, ZeroPitchOffsetAxisFollowsCircle) {
  // Pure rotation about a line through c: every t keeps the axis fixed and moves the origin of
  // the body on a circle around the axis, at angle t th.
  const Eigen::Vector3d l = Eigen::Vector3d(-0.3, 1.0, 0.4).normalized();
  const Eigen::Vector3d c(1.5, 0.5, -2.0);
  const double th = 2.5;
  const DualQuaterniond to_c = DualQuaterniond::fromTranslation(c);
  const DualQuaterniond b =
      to_c * DualQuaterniond::fromRotation(dq::quatExp(Eigen::Vector3d(th * l))) * to_c.inverse();
  const DualQuaterniond a = DualQuaterniond::identity();
  const Eigen::Vector3d centre = c - c.dot(l) * l;
  for (int k = 0; k <= 20; ++k) {
    const double t = k / 20.0;
    const DualQuaterniond q = dq::sclerp(a, b, t);
    const Eigen::Vector3d p = q.translation();
    EXPECT_NEAR((p - centre).norm(), centre.norm(), 32 * kEps);
    EXPECT_NEAR(p.dot(l), 0.0, 32 * kEps);
    const Eigen::Vector3d u = -centre, v = p - centre;
    EXPECT_NEAR(std::atan2(l.dot(u.cross(v)), u.dot(v)), t * th, 32 * kEps);
    EXPECT_LE((q.transformPoint(c) - c).norm(), 32 * kEps);
  }
}

TEST(Sclerp, PureTranslationIsLinear) {
  const Eigen::Quaterniond r = dq::quatExp(Eigen::Vector3d(0.3, -0.2, 1.0));
  const Eigen::Vector3d ta(1.0, 2.0, 3.0), tb(-4.0, 0.5, 10.0);
  const DualQuaterniond a = DualQuaterniond::fromRotationTranslation(r, ta);
  const DualQuaterniond b = DualQuaterniond::fromRotationTranslation(r, tb);
  for (double t : kTs) {
    const DualQuaterniond q = dq::sclerp(a, b, t);
    EXPECT_LE((q.translation() - ((1 - t) * ta + t * tb)).norm(), 16 * kEps * 10.0) << t;
    EXPECT_TRUE(test::sameRotation(q.real(), r, 4 * kEps));
  }
}

TEST(Sclerp, NearPureTranslation) {
  // th = 1e-9, |t| = 1e3: compared with the long double evaluation of the same screw.
  std::mt19937_64 rng(3);
  for (int i = 0; i < 10; ++i) {
    const Vector6d xi = test::twist(1e3 * test::randomUnit(rng), 1e-9 * test::randomUnit(rng));
    const DualQuaterniond a = test::randomPose(rng);
    const DualQuaterniond b = a * DualQuaterniond::exp(xi);
    for (double t : kTs) {
      const dq::DualQuaternion<long double> al = a.cast<long double>(), bl = b.cast<long double>();
      const dq::DualQuaternion<long double> ref =
          al * (al.inverse() * bl).pow(static_cast<long double>(t));
      const DualQuaterniond q = dq::sclerp(a, b, t);
      EXPECT_LE(static_cast<double>((test::poseL(q).t - ref.translation()).norm()), 32 * kEps * 1e3)
          << t;
      EXPECT_LE(
          static_cast<double>((test::poseL(q).R - ref.rotationMatrix()).cwiseAbs().maxCoeff()),
          8 * kEps);
    }
  }
}

TEST(Sclerp, RotationsPiApart) {
  // Relative rotation of pi - 1e-9 and exactly pi (w = 0): the path turns by t * angle and
  // stays unit and finite.
  std::mt19937_64 rng(4);
  for (double angle : {M_PI - 1e-9, M_PI}) {
    const Eigen::Vector3d axis = test::randomUnit(rng);
    const DualQuaterniond a = test::randomPose(rng);
    // At pi exactly, w = 0 (quatExp would give cos(pi/2) = 6e-17).
    const Eigen::Quaterniond r = angle == M_PI ? dq::quatFromXyzw(axis.x(), axis.y(), axis.z(), 0.0)
                                               : dq::quatExp(Eigen::Vector3d(angle * axis));
    const DualQuaterniond rel =
        DualQuaterniond::fromRotationTranslation(r, Eigen::Vector3d(0.5, -1.0, 2.0));
    const DualQuaterniond b = a * rel;
    for (double t : kTs) {
      const DualQuaterniond q = dq::sclerp(a, b, t);
      EXPECT_TRUE(q.coeffs().allFinite());
      EXPECT_NEAR(static_cast<double>(test::angleBetween(a.real(), q.real())), t * angle, 16 * kEps)
          << t;
      EXPECT_NEAR(q.real().coeffs().norm(), 1.0, 4 * kEps);
    }
    EXPECT_TRUE(test::sameDq(dq::sclerp(a, b, 1.0), b, 0.0));
  }
}

TEST(Sclerp, AntipodalInputsSameResult) {
  for (const auto& [a, b] : samplePairs()) {
    for (double t : kTs) {
      EXPECT_EQ(dq::sclerp(a, b, t).coeffs(), dq::sclerp(a, DualQuaterniond(-b), t).coeffs()) << t;
      EXPECT_TRUE(test::sameDq(dq::sclerp(DualQuaterniond(-a), b, t), dq::sclerp(a, b, t), 0.0))
          << t;
    }
  }
}

TEST(Sclerp, ShortestPath) {
  // b's real part on the far hemisphere of a: the path still turns by <= pi.
  std::mt19937_64 rng(5);
  for (int i = 0; i < 20; ++i) {
    const DualQuaterniond a = test::randomPose(rng), b = test::randomPose(rng);
    const double full = static_cast<double>(test::angleBetween(a.real(), b.real()));
    EXPECT_LE(full, M_PI);
    EXPECT_LE(dq::sclerpBodyTwist(a, b).tail<3>().norm(), M_PI);
    EXPECT_NEAR(static_cast<double>(test::angleBetween(a.real(), dq::sclerp(a, b, 0.5).real())),
                0.5 * full, 16 * kEps);
  }
}

TEST(Sclerp, LeftInvariant) {
  std::mt19937_64 rng(6);
  for (const auto& [a, b] : samplePairs()) {
    const DualQuaterniond c = test::randomPose(rng, 10.0);
    for (double t : {0.0, 0.3, 0.5, 0.8, 1.0}) {
      const DualQuaterniond lhs = dq::sclerp(DualQuaterniond(c * a), DualQuaterniond(c * b), t);
      const double scale = std::max(1.0, lhs.dual().coeffs().norm());
      EXPECT_TRUE(test::sameDq(lhs, DualQuaterniond(c * dq::sclerp(a, b, t)), 64 * kEps * scale))
          << t;
    }
  }
}

TEST(Sclerp, ContinuousAcrossHalf) {
  // The two evaluation branches (from a, from b) meet at t = 1/2.
  for (const auto& [a, b] : samplePairs()) {
    const double h = std::nextafter(0.5, 1.0);
    const double l = std::nextafter(0.5, 0.0);
    EXPECT_TRUE(test::sameDq(dq::sclerp(a, b, l), dq::sclerp(a, b, h),
                             64 * kEps * std::max(1.0, b.dual().coeffs().norm())));
  }
}

TEST(Sclerp, Extrapolation) {
  std::mt19937_64 rng(7);
  const DualQuaterniond a = test::randomPose(rng);
  const Vector6d xi = test::twist(Eigen::Vector3d(0.5, 0.2, -1.0), Eigen::Vector3d(0.4, -0.3, 0.8));
  const DualQuaterniond b = a * DualQuaterniond::exp(xi);
  for (double t : {-0.5, 1.5, 2.0}) {
    EXPECT_TRUE(test::sameDq(dq::sclerp(a, b, t), DualQuaterniond(a * DualQuaterniond::exp(t * xi)),
                             64 * kEps))
        << t;
  }
}

// ---------------------------------------------------------------------------------------
// twists and derivatives

Eigen::VectorXd translationAt(const DualQuaterniond& a, const DualQuaterniond& b, double t,
                              const Eigen::Vector3d& x) {
  return dq::sclerp(a, b, t).transformPoint(x);
}

TEST(Sclerp, TwistsAndVelocitiesMatchCentralDifferences) {
  std::mt19937_64 rng(8);
  for (const auto& [a, b] : samplePairs()) {
    if (dq::sclerpBodyTwist(a, b).tail<3>().norm() > M_PI - 1e-3) continue;
    const dq::ScrewInterpolator<double> path(a, b);
    const Eigen::Vector3d x = test::randomUnit(rng);
    const double scale =
        std::max(1.0, path.bodyTwist().squaredNorm()) * std::max(1.0, b.translation().norm());
    for (double t : {0.0, 0.2, 0.5, 0.75, 1.0}) {
      const auto pos = [&](double s) { return translationAt(a, b, s, x); };
      const auto origin = [&](double s) { return translationAt(a, b, s, Eigen::Vector3d::Zero()); };
      const Eigen::VectorXd v_num = test::centralDiff1(pos, t, 1e-5);
      EXPECT_LE((path.velocity(t, x) - v_num).norm(), 1e-8 * scale) << t;
      EXPECT_LE((dq::sclerpVelocity(a, b, t) - test::centralDiff1(origin, t, 1e-5)).norm(),
                1e-8 * scale)
          << t;
      const double h = 1e-4;
      const Eigen::VectorXd acc_num = (pos(t + h) - 2 * pos(t) + pos(t - h)) / (h * h);
      EXPECT_LE((path.acceleration(t, x) - acc_num).norm(), 1e-5 * scale) << t;
      const Eigen::VectorXd acc0 = (origin(t + h) - 2 * origin(t) + origin(t - h)) / (h * h);
      EXPECT_LE((dq::sclerpAcceleration(a, b, t) - acc0).norm(), 1e-5 * scale) << t;
      // World twist [dp/dt; omega_w]: omega_w from the rotation's finite difference.
      const Vector6d world = dq::sclerpWorldTwist(a, b, t);
      EXPECT_LE((world.head<3>() - path.velocity(t)).norm(), 16 * kEps * scale);
      const double k = 1e-6;
      const Eigen::Quaterniond rp = dq::sclerp(a, b, t + k).real(),
                               rm = dq::sclerp(a, b, t - k).real();
      const Eigen::Vector3d w_num = dq::quatLog(Eigen::Quaterniond(rp * rm.conjugate())) / (2 * k);
      EXPECT_LE((world.tail<3>() - w_num).norm(), 1e-8 * scale) << t;
      // Spatial twist: q'(t) q(t)^-1 = (omega_w + eps v_s)/2 with v_s = dp/dt - omega_w x p;
      // constant.
      const Vector6d spatial = path.spatialTwist();
      const Eigen::Vector3d p = path(t).translation();
      EXPECT_LE((spatial.tail<3>() - world.tail<3>()).norm(), 64 * kEps * scale);
      EXPECT_LE((spatial.head<3>() - (world.head<3>() - world.tail<3>().cross(p))).norm(),
                64 * kEps * scale);
    }
  }
}

TEST(Sclerp, BodyTwistIsDerivativeInBodyFrame) {
  // q(t)^-1 q(t + h) = exp(h xi) exactly along a screw, so the finite body increments equal xi.
  for (const auto& [a, b] : samplePairs()) {
    const Vector6d xi = dq::sclerpBodyTwist(a, b);
    if (xi.tail<3>().norm() > M_PI - 1e-3) continue;
    const double h = 1e-3;
    for (double t : {0.1, 0.45, 0.55, 0.9}) {
      const Vector6d inc = (dq::sclerp(a, b, t).inverse() * dq::sclerp(a, b, t + h)).log() / h;
      EXPECT_LE((inc - xi).cwiseAbs().maxCoeff(), 1e-9 * std::max(1.0, xi.norm())) << t;
    }
  }
}

TEST(Sclerp, FloatInstantiation) {
  const double feps = std::numeric_limits<float>::epsilon();
  std::mt19937_64 rng(9);
  for (int i = 0; i < 20; ++i) {
    const DualQuaterniond ad = test::randomPose(rng), bd = test::randomPose(rng);
    const dq::DualQuaternionf a = ad.cast<float>(), b = bd.cast<float>();
    EXPECT_EQ(dq::sclerp(a, b, 0.0f).coeffs(), a.coeffs());
    EXPECT_EQ(dq::sclerp(a, b, 0.25).coeffs(),
              dq::sclerp(a, b, 0.25f).coeffs());  // t converts to Scalar
    for (float t : {0.0f, 0.3f, 0.5f, 0.8f, 1.0f}) {
      const dq::DualQuaternionf q = dq::sclerp(a, b, t);
      const DualQuaterniond qd =
          dq::sclerp(a.cast<double>(), b.cast<double>(), static_cast<double>(t));
      const double cond =
          1.0 / std::max(1e-3, std::cos(0.5 * dq::sclerpBodyTwist(ad, bd).tail<3>().norm()));
      EXPECT_TRUE(test::sameDq(q.cast<double>(), qd, 64 * feps * cond)) << t;
    }
  }
}

TEST(Sclerp, JetDerivativeInTimeAndInputs) {
  // d/dt by Jet equals the analytic body-twist derivative q'(t) = q(t) (omega + eps v)/2, on
  // both evaluation branches; Jets through a and b match central differences.
  using Jet1 = ceres::Jet<double, 1>;
  using Jet6 = ceres::Jet<double, 6>;
  std::mt19937_64 rng(10);
  for (int i = 0; i < 10; ++i) {
    const DualQuaterniond a = test::randomPose(rng), b = test::randomPose(rng);
    const Vector6d xi = dq::sclerpBodyTwist(a, b);
    const DualQuaterniond half_xi(dq::pureQuat(Eigen::Vector3d(0.5 * xi.tail<3>())),
                                  dq::pureQuat(Eigen::Vector3d(0.5 * xi.head<3>())));
    for (double t : {0.0, 0.3, 0.5, 0.7, 1.0}) {
      const Eigen::Matrix<Jet1, 8, 1> c =
          dq::sclerp(a.cast<Jet1>(), b.cast<Jet1>(), Jet1(t, 0)).coeffs();
      const Eigen::Matrix<double, 8, 1> expected = (dq::sclerp(a, b, t) * half_xi).coeffs();
      for (int k = 0; k < 8; ++k)
        EXPECT_NEAR(c[k].v[0], expected[k], 1e-13 * std::max(1.0, expected.norm())) << t;
    }
    // Derivative w.r.t. a right perturbation of b: b exp(delta).
    const double t = 0.35;
    Eigen::Matrix<Jet6, 6, 1> delta;
    for (int k = 0; k < 6; ++k) delta[k] = Jet6(0.0, k);
    const dq::DualQuaternion<Jet6> bj = b.cast<Jet6>() * dq::DualQuaternion<Jet6>::exp(delta);
    const Eigen::Matrix<Jet6, 8, 1> c = dq::sclerp(a.cast<Jet6>(), bj, Jet6(t)).coeffs();
    const auto f = [&](const Eigen::VectorXd& d) {
      return Eigen::VectorXd(
          dq::sclerp(a, DualQuaterniond(b * DualQuaterniond::exp(Vector6d(d))), t).coeffs());
    };
    const Eigen::MatrixXd Jn = test::centralDiff(f, Eigen::VectorXd::Zero(6), 1e-6);
    Eigen::MatrixXd J(8, 6);
    for (int k = 0; k < 8; ++k) J.row(k) = c[k].v.transpose();
    EXPECT_LE(test::relativeError(J, Jn), 1e-8);
  }
}

}  // namespace
