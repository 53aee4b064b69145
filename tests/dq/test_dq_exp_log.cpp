// DualQuaternion exp / log / pow: accuracy against long double matrix references, round trips,
// q / -q folding, pure and near-pure translations, near pi, branch thresholds one ulp either
// side, and Jet derivatives against central differences (float / double / Jet).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <random>
#include <vector>

#include "ceres/jet.h"
#include "dq/dual_quaternion.h"
#include "dq_testing.h"
#include "support/numdiff.h"

using namespace dqpose;

namespace {

using dq::DualQuaterniond;
using test::kEps;
using test::Vector6d;

// ---------------------------------------------------------------------------------------
// exp

TEST(DqExp, MatchesLongDoubleReference) {
  for (const test::TwistSample& s : test::sampleTwists()) {
    SCOPED_TRACE(s.name);
    const DualQuaterniond q = DualQuaterniond::exp(s.xi);
    EXPECT_LE(test::poseErrorL(q, test::expReferenceL(s.xi)), 8 * kEps);
  }
}

TEST(DqExp, LargeAnglesNotFolded) {
  // exp takes any |omega|: 4 rad and 2 pi + 0.5 rad are valid rotations of the exponential.
  std::mt19937_64 rng(1);
  for (double a : {4.0, 2 * M_PI - 1e-6, 2 * M_PI + 0.5, 20.0}) {
    const Vector6d xi = test::twist(Eigen::Vector3d(0.4, -0.1, 2.0), a * test::randomUnit(rng));
    const DualQuaterniond q = DualQuaterniond::exp(xi);
    EXPECT_LE(test::poseErrorL(q, test::expReferenceL(xi)), 16 * kEps * a);
    EXPECT_NEAR(q.real().w(), std::cos(0.5 * a), 4 * kEps * a);
  }
}

TEST(DqExp, IsUnit) {
  for (const test::TwistSample& s : test::sampleTwists()) {
    SCOPED_TRACE(s.name);
    const DualQuaterniond q = DualQuaterniond::exp(s.xi);
    EXPECT_NEAR(q.real().coeffs().norm(), 1.0, 2 * kEps);
    const auto ql = q.cast<long double>();
    EXPECT_LE(std::fabs(static_cast<double>(ql.real().coeffs().dot(ql.dual().coeffs()))),
              4 * kEps * std::max(1.0, q.dual().coeffs().norm()));
  }
}

TEST(DqExp, ZeroAndPureTranslationExact) {
  EXPECT_EQ(DualQuaterniond::exp(Vector6d::Zero()).coeffs(), DualQuaterniond::identity().coeffs());
  const Eigen::Vector3d v(1e3, -2.5, 0.125);
  const DualQuaterniond q = DualQuaterniond::exp(test::twist(v, Eigen::Vector3d::Zero()));
  EXPECT_EQ(q.real().coeffs(), dq::quatIdentity<double>().coeffs());
  EXPECT_EQ(q.translation(), v);
}

TEST(DqExp, NearPureTranslation) {
  // theta = 1e-9 with |v| = 1e3: t = V v differs from v by ~ theta |v| / 2 = 5e-7; the rotation
  // is (cos 5e-10, 5e-10 axis). Checked against the long double reference to relative 1e-15.
  std::mt19937_64 rng(2);
  for (int i = 0; i < 20; ++i) {
    const Vector6d xi = test::twist(1e3 * test::randomUnit(rng), 1e-9 * test::randomUnit(rng));
    const DualQuaterniond q = DualQuaterniond::exp(xi);
    const test::PoseL ref = test::expReferenceL(xi);
    EXPECT_LE(static_cast<double>((test::poseL(q).t - ref.t).norm()), 4 * kEps * 1e3);
    EXPECT_LE(test::poseErrorL(q, ref), 4 * kEps);
    // The translation deviates from v by the first-order term omega x v / 2.
    const Eigen::Vector3d first_order = 0.5 * xi.tail<3>().cross(xi.head<3>());
    EXPECT_LE((q.translation() - xi.head<3>() - first_order).norm(), 1e-13);
  }
}

TEST(DqExp, ExpScaledAndFreeFunctions) {
  // expScaled(xi, u, |omega|^2/4, omega.v) = exp(u xi); dqExp / dqLog are the members.
  for (const test::TwistSample& s : test::sampleTwists(4)) {
    SCOPED_TRACE(s.name);
    const Vector6d& xi = s.xi;
    const double y0 = 0.25 * xi.tail<3>().squaredNorm(), wv = xi.tail<3>().dot(xi.head<3>());
    for (double u : {0.0, 0.3, -0.7, 1.0, 2.0}) {
      const DualQuaterniond e = DualQuaterniond::expScaled(xi, u, y0, wv);
      EXPECT_TRUE(test::sameDq(e, DualQuaterniond::exp(Vector6d(u * xi)),
                               4 * kEps * std::max(1.0, xi.norm())))
          << u;
    }
    EXPECT_EQ(DualQuaterniond::expScaled(xi, 1.0, y0, wv).coeffs(),
              DualQuaterniond::exp(xi).coeffs());
    EXPECT_EQ(dq::dqExp(xi).coeffs(), DualQuaterniond::exp(xi).coeffs());
    EXPECT_EQ(dq::dqLog(dq::dqExp(xi)), DualQuaterniond::exp(xi).log());
  }
}

TEST(DqExp, OneParameterSubgroup) {
  // exp(s xi) exp(t xi) = exp((s + t) xi).
  for (const test::TwistSample& sample : test::sampleTwists(6)) {
    SCOPED_TRACE(sample.name);
    const Vector6d& xi = sample.xi;
    const DualQuaterniond lhs = DualQuaterniond::exp(0.3 * xi) * DualQuaterniond::exp(0.45 * xi);
    EXPECT_TRUE(
        test::sameDq(lhs, DualQuaterniond::exp(0.75 * xi), 16 * kEps * std::max(1.0, xi.norm())));
    EXPECT_TRUE(test::sameDq(DualQuaterniond(DualQuaterniond::exp(xi) * DualQuaterniond::exp(-xi)),
                             DualQuaterniond::identity(), 16 * kEps * std::max(1.0, xi.norm())));
  }
}

// ---------------------------------------------------------------------------------------
// log

TEST(DqLog, InvertsExp) {
  for (const test::TwistSample& s : test::sampleTwists()) {
    SCOPED_TRACE(s.name);
    const Vector6d back = DualQuaterniond::exp(s.xi).log();
    EXPECT_LE((back - s.xi).cwiseAbs().maxCoeff(), 4 * kEps * std::max(1.0, s.xi.norm()));
  }
}

TEST(DqLog, MatchesLongDoubleReference) {
  for (const DualQuaterniond& q : test::samplePoses()) {
    const test::Vector6l ref = test::logReferenceL(q);
    const Vector6d xi = q.log();
    const double scale = std::max(1.0, static_cast<double>(ref.norm()));
    // At w = 0 exactly the sign of the axis is a choice (kept from r.v in both).
    EXPECT_LE(static_cast<double>((xi.cast<long double>() - ref).cwiseAbs().maxCoeff()),
              4 * kEps * scale)
        << "q = " << q.coeffs().transpose();
  }
}

TEST(DqLog, ExpOfLogIsIdentityOnPoses) {
  for (const DualQuaterniond& q : test::samplePoses()) {
    EXPECT_TRUE(test::sameDq(DualQuaterniond::exp(q.log()), q,
                             16 * kEps * std::max(1.0, q.dual().coeffs().norm())));
  }
}

TEST(DqLog, FoldedAndSignInvariant) {
  for (const DualQuaterniond& q : test::samplePoses()) {
    const Vector6d a = q.log();
    EXPECT_LE(a.tail<3>().norm(), M_PI * (1 + 2 * kEps));
    if (q.real().w() != 0.0) {
      EXPECT_EQ(a, (-q).log()) << q.coeffs().transpose();
    }
  }
  // w = -0.3: folding makes the angle 2 acos(0.3) < pi, not 2 pi - that.
  const double w = -0.3, s = std::sqrt(1 - w * w);
  const DualQuaterniond q(dq::quatFromXyzw(s, 0.0, 0.0, w), dq::quatFromXyzw(0.0, 0.0, 0.0, 0.0));
  EXPECT_NEAR(q.log().tail<3>().norm(), 2 * std::acos(0.3), 4 * kEps);
  EXPECT_LT(q.log()[3], 0.0);  // rotation about -x
}

TEST(DqLog, PureTranslationExact) {
  const Eigen::Vector3d t(1e3, -7.25, 0.5);
  const Vector6d xi = DualQuaterniond::fromTranslation(t).log();
  EXPECT_EQ(xi.head<3>(), t);
  EXPECT_EQ(xi.tail<3>(), Eigen::Vector3d::Zero());
  EXPECT_EQ(DualQuaterniond::identity().log(), Vector6d::Zero());
}

TEST(DqLog, NearPureTranslation) {
  std::mt19937_64 rng(3);
  for (int i = 0; i < 20; ++i) {
    const Vector6d xi = test::twist(1e3 * test::randomUnit(rng), 1e-9 * test::randomUnit(rng));
    const DualQuaterniond q = DualQuaterniond::fromRotationTranslation(
        dq::quatExp(Eigen::Vector3d(xi.tail<3>())), DualQuaterniond::exp(xi).translation());
    const Vector6d back = q.log();
    EXPECT_LE((back.head<3>() - xi.head<3>()).norm(), 8 * kEps * 1e3);
    EXPECT_LE((back.tail<3>() - xi.tail<3>()).norm(), 4 * kEps * 1e-9);
  }
}

TEST(DqLog, NearPi) {
  std::mt19937_64 rng(4);
  for (double w : {1e-12, -1e-12, 0.0, 1e-6, -1e-6}) {
    const Eigen::Vector3d axis = test::randomUnit(rng);
    const double s = std::sqrt(1 - w * w);
    const Eigen::Quaterniond r = dq::quatFromXyzw(s * axis.x(), s * axis.y(), s * axis.z(), w);
    const Eigen::Vector3d t(2.0, -1.0, 0.5);
    const DualQuaterniond q = DualQuaterniond::fromRotationTranslation(r, t);
    const Vector6d xi = q.log();
    const double expected_angle = 2 * std::atan2(s, std::fabs(w));
    EXPECT_NEAR(xi.tail<3>().norm(), expected_angle, 4 * kEps);
    EXPECT_LE(xi.tail<3>().norm(), M_PI);
    EXPECT_TRUE(test::sameDq(DualQuaterniond::exp(xi), q, 32 * kEps));
    EXPECT_LE((DualQuaterniond::exp(xi).translation() - t).norm(), 32 * kEps);
  }
}

// ---------------------------------------------------------------------------------------
// pow

TEST(DqPow, EndpointsAndHalf) {
  for (const DualQuaterniond& q : test::samplePoses()) {
    const double scale = std::max(1.0, q.dual().coeffs().norm());
    EXPECT_EQ(q.pow(0.0).coeffs(), DualQuaterniond::identity().coeffs());
    EXPECT_TRUE(test::sameDq(q.pow(1.0), q, 16 * kEps * scale));
    if (std::fabs(q.real().w()) > 1e-9) {
      const DualQuaterniond h = q.pow(0.5);
      EXPECT_TRUE(test::sameDq(DualQuaterniond(h * h), q, 32 * kEps * scale));
      EXPECT_TRUE(
          test::sameDq(DualQuaterniond(q.pow(0.25) * q.pow(0.5)), q.pow(0.75), 32 * kEps * scale));
    }
    EXPECT_TRUE(test::sameDq(q.pow(-1.0), q.inverse(), 32 * kEps * scale));
  }
}

TEST(DqPow, PureTranslationScales) {
  const Eigen::Vector3d t(3.0, -1.0, 0.25);
  const DualQuaterniond q = DualQuaterniond::fromTranslation(t);
  for (double s : {0.0, 0.1, 0.5, 0.9, 1.0, 2.5}) {
    EXPECT_LE((q.pow(s).translation() - s * t).norm(), 2 * kEps * 3.0);
    EXPECT_EQ(q.pow(s).real().coeffs(), dq::quatIdentity<double>().coeffs());
  }
}

// ---------------------------------------------------------------------------------------
// series and branch thresholds

long double sincMinusCosL(long double y) {
  const long double x = std::sqrt(y);
  return (std::sin(x) / x - std::cos(x)) / y;
}

TEST(DqSeries, SincMinusCosCoefficients) {
  EXPECT_EQ(dq::kSincMinusCosOverX2Series[0], 1.0L / 3.0L);
  EXPECT_EQ(dq::kSincMinusCosOverX2Series[1], -4.0L / 120.0L);
  for (long double y : {0.5L, 1.0L, 1.5L, 1.99L}) {
    const long double series = dq::detail::horner(y, dq::kSincMinusCosOverX2Series);
    EXPECT_LE(std::fabs(series - sincMinusCosL(y)) / sincMinusCosL(y), 1e-17L)
        << static_cast<double>(y);
  }
}

TEST(DqSeries, EstrinMatchesHorner) {
  // The Estrin evaluation used by exp / log agrees with Horner in long double to 2 ulp.
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<double> u(0.0, 2.0);
  for (int i = 0; i < 1000; ++i) {
    const double y = u(rng);
    const double e = dq::detail::estrin(y, dq::kSincMinusCosOverX2SeriesAs<double>);
    const long double h =
        dq::detail::horner(static_cast<long double>(y), dq::kSincMinusCosOverX2Series);
    EXPECT_LE(std::fabs(static_cast<long double>(e) - h), 2.0L * kEps * h) << y;
    const float ef =
        dq::detail::estrin(static_cast<float>(y), dq::kSincMinusCosOverX2SeriesAs<float>);
    const long double hf = dq::detail::horner(static_cast<long double>(static_cast<float>(y)),
                                              dq::kSincMinusCosOverX2Series);
    EXPECT_LE(std::fabs(static_cast<long double>(ef) - hf),
              2.0L * std::numeric_limits<float>::epsilon() * hf)
        << y;
  }
}

template <typename Real>
void expectFastHelpersMatchScalarH() {
  // detail::expCoefficients evaluates scalar.h's sinc / cos series and sincMinusCosOverX2 for
  // low latency: the same values to 2 ulp everywhere, including one ulp either side of both
  // thresholds.
  const Real eps = std::numeric_limits<Real>::epsilon();
  std::vector<Real> ys = {Real(0),   Real(1e-12), Real(1e-6), Real(0.05), Real(0.5),
                          Real(1.5), Real(4),     Real(9),    Real(30)};
  for (Real t : {dq::kSincSeriesMaxX2<Real>, dq::kSincMinusCosSeriesMaxX2<Real>}) {
    ys.push_back(std::nextafter(t, Real(0)));
    ys.push_back(t);
  }
  for (Real y : ys) {
    Real s, c, d;
    dq::detail::expCoefficients(y, s, c, d);
    EXPECT_NEAR(s, dq::sincFromSquared(y), 2 * eps * std::fabs(dq::sincFromSquared(y))) << y;
    EXPECT_NEAR(c, dq::cosFromSquared(y),
                2 * eps * std::max(Real(1e-3), std::fabs(dq::cosFromSquared(y))))
        << y;
    // Reference: the long double series below y = 1 (the closed form cancels there), else the
    // closed form.
    const long double yl = static_cast<long double>(y);
    const long double d_ref =
        yl < 1 ? dq::detail::horner(yl, dq::kSincMinusCosOverX2Series) : sincMinusCosL(yl);
    EXPECT_LE(std::fabs(static_cast<long double>(d) - d_ref), 4 * eps * std::fabs(d_ref)) << y;
  }
}

TEST(DqSeries, FastHelpersMatchScalarHDouble) { expectFastHelpersMatchScalarH<double>(); }
TEST(DqSeries, FastHelpersMatchScalarHFloat) { expectFastHelpersMatchScalarH<float>(); }

template <typename Real>
void expectThresholdAgreement() {
  const Real y_hi = dq::kSincMinusCosSeriesMaxX2<Real>;
  const Real y_lo = std::nextafter(y_hi, Real(0));
  for (Real y : {y_lo, y_hi}) {
    const Real got = dq::sincMinusCosOverX2(y);
    const long double ref = sincMinusCosL(static_cast<long double>(y));
    const long double ulp = std::numeric_limits<Real>::epsilon() * ref;
    EXPECT_LE(std::fabs(static_cast<long double>(got) - ref), 3 * ulp)
        << "y = " << static_cast<double>(y);
  }
}

TEST(DqSeries, SincMinusCosOneUlpEitherSideDouble) { expectThresholdAgreement<double>(); }
TEST(DqSeries, SincMinusCosOneUlpEitherSideFloat) { expectThresholdAgreement<float>(); }

// The two adjacent omega_z (one ulp apart) whose y0 = 0.25 omega_z^2 straddles y: below, at/above.
std::array<double, 2> straddle(double y) {
  double wz = 2.0 * std::sqrt(y);
  while (0.25 * (wz * wz) >= y) wz = std::nextafter(wz, 0.0);
  while (0.25 * (std::nextafter(wz, 10.0) * std::nextafter(wz, 10.0)) < y)
    wz = std::nextafter(wz, 10.0);
  return {wz, std::nextafter(wz, 10.0)};
}

TEST(DqExp, ThresholdsOneUlpEitherSide) {
  // exp switches sinc/cos series at y0 = kSincSeriesMaxX2 and the dual coefficient at
  // y0 = kSincMinusCosSeriesMaxX2 (y0 = theta^2 / 4). Both sides match the reference.
  const Eigen::Vector3d v(0.8, -1.5, 2.5);
  for (double y : {dq::kSincSeriesMaxX2<double>, dq::kSincMinusCosSeriesMaxX2<double>}) {
    const std::array<double, 2> wz = straddle(y);
    EXPECT_LT(0.25 * (wz[0] * wz[0]), y);
    EXPECT_GE(0.25 * (wz[1] * wz[1]), y);
    DualQuaterniond sides[2];
    for (int i = 0; i < 2; ++i) {
      const Vector6d xi = test::twist(v, Eigen::Vector3d(0, 0, wz[i]));
      sides[i] = DualQuaterniond::exp(xi);
      EXPECT_LE(test::poseErrorL(sides[i], test::expReferenceL(xi)), 4 * kEps) << "y = " << y;
      EXPECT_LE((sides[i].log() - xi).cwiseAbs().maxCoeff(), 8 * kEps * xi.norm()) << "y = " << y;
    }
    // One ulp of omega moves the coefficients by ~ eps; the branch switch adds only a few ulp.
    EXPECT_LE((sides[1].coeffs() - sides[0].coeffs()).cwiseAbs().maxCoeff(), 6 * kEps)
        << "y = " << y;
  }
}

// Unit real part (s, 0, 0, sqrt(1 - s^2)) with dual part from the translation t.
DualQuaterniond poseWithRealX(double s, const Eigen::Vector3d& t) {
  return DualQuaterniond::fromRotationTranslation(
      dq::quatFromXyzw(s, 0.0, 0.0, std::sqrt(1.0 - s * s)), t);
}

TEST(DqLog, ThresholdsOneUlpEitherSide) {
  // log switches (1) from the atan series to atan2 at |r.v|^2 = kAtanSeriesMaxRatio2 r.w^2 and
  // (2) from the D series to its closed form at (th/2)^2 = kSincMinusCosSeriesMaxX2. For each,
  // the two adjacent s = r.x (one ulp apart) whose branch differs both match the long double
  // reference, and their logs differ only by the ~1 ulp step of the input.
  const Eigen::Vector3d t(0.9, -1.7, 2.2);
  const auto in_atan_series = [](double s) {
    const double w = std::sqrt(1.0 - s * s);
    return s * s < dq::kAtanSeriesMaxRatio2<double> * w * w;
  };
  const auto in_d_series = [](double s) {
    const double w = std::sqrt(1.0 - s * s);
    const double a = std::atan2(std::sqrt(s * s), w);
    return a * a < dq::kSincMinusCosSeriesMaxX2<double>;
  };
  for (int which = 0; which < 2; ++which) {
    const auto in_series = which == 0 ? std::function<bool(double)>(in_atan_series)
                                      : std::function<bool(double)>(in_d_series);
    // Bisection for the last s inside the series branch, then step ulp by ulp.
    double lo = 1e-3, hi = 0.9999;
    for (int i = 0; i < 200; ++i) {
      const double mid = 0.5 * (lo + hi);
      (in_series(mid) ? lo : hi) = mid;
    }
    while (!in_series(lo)) lo = std::nextafter(lo, 0.0);
    while (in_series(std::nextafter(lo, 1.0))) lo = std::nextafter(lo, 1.0);
    const double s_hi = std::nextafter(lo, 1.0);
    ASSERT_TRUE(in_series(lo));
    ASSERT_FALSE(in_series(s_hi));
    Vector6d xi[2];
    int k = 0;
    for (double s : {lo, s_hi}) {
      const DualQuaterniond q = poseWithRealX(s, t);
      xi[k] = q.log();
      const test::Vector6l ref = test::logReferenceL(q);
      EXPECT_LE(static_cast<double>((xi[k].cast<long double>() - ref).cwiseAbs().maxCoeff()),
                4 * kEps * ref.norm())
          << "threshold " << which << " s = " << s;
      ++k;
    }
    EXPECT_LE((xi[1] - xi[0]).cwiseAbs().maxCoeff(), 8 * kEps * xi[0].norm())
        << "threshold " << which;
  }
}

TEST(DqLog, DenseAroundDualThreshold) {
  // log switches its dual coefficient at (theta/2)^2 = 2; sample theta densely across it.
  const double theta0 = 2.0 * std::sqrt(2.0);
  std::mt19937_64 rng(5);
  for (int k = -20; k <= 20; ++k) {
    const double theta = theta0 * (1 + k * 4 * kEps);
    const Vector6d xi = test::twist(Eigen::Vector3d(1.0, 2.0, -0.5), theta * test::randomUnit(rng));
    const DualQuaterniond q = DualQuaterniond::exp(xi);
    const test::Vector6l ref = test::logReferenceL(q);
    EXPECT_LE(static_cast<double>((q.log().cast<long double>() - ref).cwiseAbs().maxCoeff()),
              16 * kEps * xi.norm());
  }
}

// ---------------------------------------------------------------------------------------
// float and Jet

TEST(DqExpLog, FloatInstantiation) {
  const double feps = std::numeric_limits<float>::epsilon();
  for (const test::TwistSample& s : test::sampleTwists()) {
    SCOPED_TRACE(s.name);
    const Eigen::Matrix<float, 6, 1> xf = s.xi.cast<float>();
    const dq::DualQuaternionf q = dq::DualQuaternionf::exp(xf);
    EXPECT_LE(test::poseErrorL(q, test::expReferenceL(xf.cast<double>())), 8 * feps);
    const double theta = s.xi.tail<3>().norm();
    if (theta < 3.0) {
      EXPECT_LE((q.log() - xf).cast<double>().cwiseAbs().maxCoeff(),
                16 * feps * std::max(1.0, s.xi.norm()));
    }
  }
}

using Jet6 = ceres::Jet<double, 6>;
using Jet8 = ceres::Jet<double, 8>;

Eigen::VectorXd expCoeffs(const Eigen::VectorXd& x) {
  return DualQuaterniond::exp(Vector6d(x)).coeffs();
}

Eigen::VectorXd logOfCoeffs(const Eigen::VectorXd& c) {
  return DualQuaterniond::fromCoeffs(Eigen::Matrix<double, 8, 1>(c)).log();
}

Eigen::MatrixXd expJacobianJet(const Vector6d& xi) {
  Eigen::Matrix<Jet6, 6, 1> x;
  for (int i = 0; i < 6; ++i) x[i] = Jet6(xi[i], i);
  const Eigen::Matrix<Jet6, 8, 1> c = dq::DualQuaternion<Jet6>::exp(x).coeffs();
  Eigen::MatrixXd J(8, 6);
  for (int i = 0; i < 8; ++i) J.row(i) = c[i].v.transpose();
  return J;
}

Eigen::MatrixXd logJacobianJet(const Eigen::Matrix<double, 8, 1>& c) {
  Eigen::Matrix<Jet8, 8, 1> x;
  for (int i = 0; i < 8; ++i) x[i] = Jet8(c[i], i);
  const Eigen::Matrix<Jet8, 6, 1> xi = dq::DualQuaternion<Jet8>::fromCoeffs(x).log();
  Eigen::MatrixXd J(6, 8);
  for (int i = 0; i < 6; ++i) J.row(i) = xi[i].v.transpose();
  return J;
}

TEST(DqExpLog, JetExpDerivativeMatchesCentralDifferences) {
  std::mt19937_64 rng(6);
  const Eigen::Vector3d v(0.5, -2.0, 1.0);
  for (double a :
       {0.0, 1e-8, 1e-4, 0.5, 2.0 * std::sqrt(0.1), 2.0 * std::sqrt(2.0), 3.0, M_PI - 1e-3, M_PI}) {
    const Vector6d xi = test::twist(v, a * test::randomUnit(rng));
    const Eigen::MatrixXd J = expJacobianJet(xi);
    EXPECT_TRUE(J.allFinite()) << "angle " << a;
    const Eigen::MatrixXd Jn = test::centralDiff(expCoeffs, xi, 1e-5);
    EXPECT_LE(test::relativeError(J, Jn), 1e-9) << "angle " << a;
    // Values equal the double evaluation.
    const Eigen::Matrix<Jet6, 6, 1> xj = xi.cast<Jet6>();
    for (int i = 0; i < 8; ++i) {
      EXPECT_NEAR(dq::DualQuaternion<Jet6>::exp(xj).coeffs()[i].a,
                  DualQuaterniond::exp(xi).coeffs()[i], 2 * kEps * std::max(1.0, xi.norm()));
    }
  }
}

TEST(DqExpLog, JetLogDerivativeMatchesCentralDifferences) {
  std::mt19937_64 rng(7);
  const Eigen::Vector3d v(0.5, -2.0, 1.0);
  for (double a : {0.0, 1e-8, 1e-4, 0.5, 2.0 * std::sqrt(2.0), 3.0, M_PI - 1e-3}) {
    const Vector6d xi = test::twist(v, a * test::randomUnit(rng));
    const Eigen::Matrix<double, 8, 1> c = DualQuaterniond::exp(xi).coeffs();
    const Eigen::MatrixXd J = logJacobianJet(c);
    EXPECT_TRUE(J.allFinite()) << "angle " << a;
    const Eigen::MatrixXd Jn = test::centralDiff(logOfCoeffs, c, 1e-6);
    EXPECT_LE(test::relativeError(J, Jn), 1e-7) << "angle " << a;
  }
  // Pure translation and identity: the derivative of the rotation part is 2 I on r.v.
  for (const Eigen::Vector3d& t :
       {Eigen::Vector3d::Zero().eval(), Eigen::Vector3d(3.0, -4.0, 1e3)}) {
    const Eigen::Matrix<double, 8, 1> c = DualQuaterniond::fromTranslation(t).coeffs();
    const Eigen::MatrixXd J = logJacobianJet(c);
    EXPECT_TRUE(J.allFinite());
    EXPECT_LE((J.block<3, 3>(3, 0) - 2.0 * Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 0.0);
    const Eigen::MatrixXd Jn = test::centralDiff(logOfCoeffs, c, 1e-6);
    EXPECT_LE(test::relativeError(J, Jn), 1e-7);
  }
}

TEST(DqExpLog, JetPowDerivativeInT) {
  // d/dt q^t = q^t * (xi as a pure dual quaternion)/2 in body form: check against differences.
  std::mt19937_64 rng(8);
  for (int i = 0; i < 10; ++i) {
    const DualQuaterniond q = test::randomPose(rng);
    using Jet1 = ceres::Jet<double, 1>;
    const double t = 0.37;
    const Eigen::Matrix<Jet1, 8, 1> c = q.cast<Jet1>().pow(Jet1(t, 0)).coeffs();
    const auto f = [&](double s) { return Eigen::VectorXd(q.pow(s).coeffs()); };
    const Eigen::VectorXd d = test::centralDiff1(f, t, 1e-6);
    for (int k = 0; k < 8; ++k) EXPECT_NEAR(c[k].v[0], d[k], 1e-8 * std::max(1.0, d.norm()));
  }
}

}  // namespace
