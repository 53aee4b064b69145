// Screw parameters: round trips, relation to log, constructed screws about offset axes, pure
// translation, identity, zero-pitch circles, near-pure translation, near pi; float and Jet.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "ceres/jet.h"
#include "dq/screw.h"
#include "dq_testing.h"
#include "support/numdiff.h"

using namespace dqpose;

namespace {

using dq::DualQuaterniond;
using test::kEps;
using test::Vector6d;

// Rotation th about the line through c with direction l, then slide d along l.
DualQuaterniond screwMotion(const Eigen::Vector3d& l, const Eigen::Vector3d& c, double th,
                            double d) {
  const DualQuaterniond to_c = DualQuaterniond::fromTranslation(c);
  const DualQuaterniond rot = DualQuaterniond::fromRotation(dq::quatExp(Eigen::Vector3d(th * l)));
  return DualQuaterniond::fromTranslation(d * l) * to_c * rot * to_c.inverse();
}

void expectScrewWellFormed(const dq::Screw<double>& s) {
  EXPECT_TRUE(s.axis.allFinite() && s.moment.allFinite() && std::isfinite(s.angle) &&
              std::isfinite(s.pitch));
  EXPECT_NEAR(s.axis.norm(), 1.0, 2 * kEps);
  EXPECT_LE(std::fabs(s.axis.dot(s.moment)), 8 * kEps * std::max(1.0, s.moment.norm()));
  EXPECT_GE(s.angle, 0.0);
  EXPECT_LE(s.angle, M_PI);
}

TEST(Screw, RecoversConstructedScrew) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> ang(0.05, 3.0), pitch(-2.0, 2.0);
  for (int i = 0; i < 50; ++i) {
    const Eigen::Vector3d l = test::randomUnit(rng);
    const Eigen::Vector3d c = 3.0 * test::randomUnit(rng);
    const double th = ang(rng), d = pitch(rng);
    const dq::Screw<double> s = dq::toScrew(screwMotion(l, c, th, d));
    expectScrewWellFormed(s);
    const double cond = 1.0 / std::sin(0.5 * th);  // the axis point moves as 1 / sin(th/2)
    EXPECT_LE((s.axis - l).norm(), 8 * kEps * cond);
    EXPECT_NEAR(s.angle, th, 8 * kEps);
    EXPECT_NEAR(s.pitch, d, 16 * kEps * cond);
    EXPECT_LE((s.moment - c.cross(l)).norm(), 32 * kEps * cond);
    const Eigen::Vector3d c_perp = c - c.dot(l) * l;
    EXPECT_LE((s.point() - c_perp).norm(), 32 * kEps * cond);
  }
}

TEST(Screw, RoundTripOverSamples) {
  for (const DualQuaterniond& q : test::samplePoses()) {
    const dq::Screw<double> s = dq::toScrew(q);
    expectScrewWellFormed(s);
    // The axis point of a near-pure translation is far away (~ |t| / th): scale the bound by it.
    const double scale = std::max(1.0, s.moment.norm() * s.angle + std::fabs(s.pitch));
    EXPECT_TRUE(test::sameDq(dq::fromScrew(s), q, 16 * kEps * scale)) << q.coeffs().transpose();
  }
}

TEST(Screw, TwistEqualsLog) {
  for (const DualQuaterniond& q : test::samplePoses()) {
    if (std::fabs(q.real().w()) < 1e-9) continue;  // at pi, log and screw may pick opposite axes
    const dq::Screw<double> s = dq::toScrew(q);
    const Vector6d xi = q.log();
    EXPECT_LE((dq::screwTwist(s) - xi).cwiseAbs().maxCoeff(), 32 * kEps * std::max(1.0, xi.norm()))
        << q.coeffs().transpose();
    EXPECT_TRUE(test::sameDq(DualQuaterniond::exp(dq::screwTwist(s)), dq::fromScrew(s),
                             32 * kEps * std::max(1.0, xi.norm())));
  }
}

TEST(Screw, PureTranslation) {
  const Eigen::Vector3d t(3.0, -4.0, 12.0);
  const dq::Screw<double> s = dq::toScrew(DualQuaterniond::fromTranslation(t));
  EXPECT_EQ(s.angle, 0.0);
  EXPECT_NEAR(s.pitch, 13.0, 2 * kEps * 13.0);
  EXPECT_LE((s.axis - t / 13.0).norm(), 2 * kEps);
  EXPECT_EQ(s.moment, Eigen::Vector3d::Zero());
  EXPECT_TRUE(test::sameDq(dq::fromScrew(s), DualQuaterniond::fromTranslation(t), 4 * kEps * 13.0));
  // -q (r = -1) is the same translation.
  const dq::Screw<double> sm = dq::toScrew(-DualQuaterniond::fromTranslation(t));
  EXPECT_EQ(sm.axis, s.axis);
  EXPECT_EQ(sm.pitch, s.pitch);
}

TEST(Screw, IdentityIsDocumentedAndFinite) {
  const dq::Screw<double> s = dq::toScrew(DualQuaterniond::identity());
  EXPECT_EQ(s.axis, Eigen::Vector3d::UnitZ());
  EXPECT_EQ(s.angle, 0.0);
  EXPECT_EQ(s.pitch, 0.0);
  EXPECT_EQ(s.moment, Eigen::Vector3d::Zero());
  EXPECT_EQ(dq::fromScrew(s).coeffs(), DualQuaterniond::identity().coeffs());
}

TEST(Screw, ZeroPitchOffsetAxisFollowsCircle) {
  // Rotating about an axis through c (pitch 0) moves the origin on the circle of centre c_perp
  // (the axis point nearest the origin) and radius |c_perp| in the plane through 0 normal to l.
  const Eigen::Vector3d l = Eigen::Vector3d(1.0, 2.0, -0.5).normalized();
  const Eigen::Vector3d c(2.0, -1.0, 0.5);
  dq::Screw<double> s;
  s.axis = l;
  s.pitch = 0.0;
  s.moment = c.cross(l);
  const Eigen::Vector3d centre = s.point();
  EXPECT_LE((centre - (c - c.dot(l) * l)).norm(), 8 * kEps);
  for (int k = 0; k <= 16; ++k) {
    s.angle = 2 * M_PI * k / 16.0;
    const DualQuaterniond q = dq::fromScrew(s);
    const Eigen::Vector3d t = q.translation();
    EXPECT_NEAR((t - centre).norm(), centre.norm(), 16 * kEps);
    EXPECT_NEAR(t.dot(l), 0.0, 16 * kEps);
    // The origin has turned by the screw angle about l, seen from the centre.
    const Eigen::Vector3d a = -centre, b = t - centre;
    EXPECT_NEAR(std::atan2(l.dot(a.cross(b)), a.dot(b)), std::remainder(s.angle, 2 * M_PI),
                32 * kEps)
        << k;
    // And the points of the axis stay fixed.
    EXPECT_LE((q.transformPoint(Eigen::Vector3d(c + 5.0 * l)) - (c + 5.0 * l)).norm(), 32 * kEps);
  }
}

TEST(Screw, NearPureTranslation) {
  // th = 1e-9, |t| = 1e3: the axis is ~1e12 m away, but the parameters still reproduce q.
  std::mt19937_64 rng(2);
  for (int i = 0; i < 10; ++i) {
    const Vector6d xi = test::twist(1e3 * test::randomUnit(rng), 1e-9 * test::randomUnit(rng));
    const DualQuaterniond q = DualQuaterniond::exp(xi);
    const dq::Screw<double> s = dq::toScrew(q);
    expectScrewWellFormed(s);
    EXPECT_NEAR(s.angle, 1e-9, 4 * kEps * 1e-9);
    EXPECT_LE((s.axis - xi.tail<3>() / 1e-9).norm(), 1e-7);  // r.v / |r.v| with |r.v| = 5e-10
    EXPECT_NEAR(s.pitch, q.translation().dot(s.axis), 4 * kEps * 1e3);
    EXPECT_TRUE(test::sameDq(dq::fromScrew(s), q, 1e-12));
    EXPECT_LE((dq::fromScrew(s).translation() - q.translation()).norm(), 1e-9);
  }
}

TEST(Screw, NearPiAndPastFold) {
  std::mt19937_64 rng(3);
  for (double w : {1e-12, -1e-12, 0.0, -0.4}) {
    const Eigen::Vector3d axis = test::randomUnit(rng);
    const double sn = std::sqrt(1 - w * w);
    const DualQuaterniond q = DualQuaterniond::fromRotationTranslation(
        dq::quatFromXyzw(sn * axis.x(), sn * axis.y(), sn * axis.z(), w),
        Eigen::Vector3d(1.0, 2.0, -3.0));
    const dq::Screw<double> s = dq::toScrew(q);
    expectScrewWellFormed(s);
    EXPECT_NEAR(s.angle, 2 * std::atan2(sn, std::fabs(w)), 4 * kEps);
    EXPECT_TRUE(test::sameDq(dq::fromScrew(s), q, 32 * kEps));
    // q and -q give the same screw (bit for bit where w != 0).
    if (w != 0.0) {
      const dq::Screw<double> sm = dq::toScrew(-q);
      EXPECT_EQ(sm.axis, s.axis);
      EXPECT_EQ(sm.moment, s.moment);
    }
  }
}

TEST(Screw, FloatInstantiation) {
  const double feps = std::numeric_limits<float>::epsilon();
  std::mt19937_64 rng(4);
  for (int i = 0; i < 20; ++i) {
    const DualQuaterniond qd = test::randomPose(rng);
    const dq::DualQuaternionf q = qd.cast<float>();
    const dq::Screw<float> s = dq::toScrew(q);
    const dq::Screw<double> sd = dq::toScrew(qd);
    const double cond = 1.0 / std::sin(0.5 * sd.angle);
    EXPECT_NEAR(s.angle, sd.angle, 8 * feps);
    EXPECT_LE((s.moment.cast<double>() - sd.moment).norm(), 64 * feps * cond);
    EXPECT_TRUE(test::sameDq(dq::fromScrew(s), q, 32 * feps * cond));
  }
}

TEST(Screw, JetDerivativesMatchCentralDifferences) {
  using Jet = ceres::Jet<double, 6>;
  std::mt19937_64 rng(5);
  for (int i = 0; i < 10; ++i) {
    const Vector6d xi =
        test::twist(2.0 * test::randomUnit(rng), (0.2 + 0.25 * i) * test::randomUnit(rng));
    Eigen::Matrix<Jet, 6, 1> x;
    for (int k = 0; k < 6; ++k) x[k] = Jet(xi[k], k);
    const dq::Screw<Jet> s = dq::toScrew(dq::DualQuaternion<Jet>::exp(x));
    // Parameters as functions of the twist: [moment, pitch, angle].
    const auto f = [](const Eigen::VectorXd& z) {
      const dq::Screw<double> sd = dq::toScrew(DualQuaterniond::exp(Vector6d(z)));
      Eigen::VectorXd out(5);
      out << sd.moment, sd.pitch, sd.angle;
      return out;
    };
    const Eigen::MatrixXd Jn = test::centralDiff(f, xi, 1e-6);
    Eigen::MatrixXd J(5, 6);
    for (int r = 0; r < 3; ++r) J.row(r) = s.moment[r].v.transpose();
    J.row(3) = s.pitch.v.transpose();
    J.row(4) = s.angle.v.transpose();
    EXPECT_LE(test::relativeError(J, Jn), 1e-7);
    const dq::DualQuaternion<Jet> back = dq::fromScrew(s);
    EXPECT_NEAR(back.real().w().a, DualQuaterniond::exp(xi).real().w(), 8 * kEps);
  }
}

}  // namespace
