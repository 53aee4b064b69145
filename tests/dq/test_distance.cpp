// Tests of dq/distance.h: geodesic angle against a long double reference over decades and
// near pi, q/-q invariance, symmetry and the triangle inequality, chordal distances against
// their closed forms and the rotation matrices, float and Jet instantiations.
#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <cfloat>
#include <random>

#include "dq/distance.h"
#include "dq/exp_log.h"
#include "support/quat_testing.h"
#include "support/rotation_reference.h"

using namespace dqpose;

namespace {

using Qd = Eigen::Quaterniond;
using test::Ld;
constexpr double kEps = DBL_EPSILON;

TEST(GeodesicAngle, MatchesLongDoubleAcrossDecades) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0, 1);
  for (int i = 0; i < 20000; ++i) {
    const double theta = i % 100 == 0 ? M_PI : std::pow(10.0, -12 + 12.5 * u(rng));
    const Qd q0 = test::randomQuat(rng);
    Qd q1 = q0 * dq::quatExp(Eigen::Vector3d(std::min(theta, M_PI) * test::randomUnit(rng)));
    q1.coeffs() /= q1.coeffs().norm();
    if (i % 2) q1 = dq::negated(q1);
    const double a = dq::geodesicAngle(q0, q1);
    const Ld ref = test::angleBetweenLd(test::toLd(q0), test::toLd(q1));
    ASSERT_LE(std::fabs(a - static_cast<double>(ref)), 4 * kEps) << theta;
    EXPECT_EQ(a, dq::geodesicAngle(q0, dq::negated(q1)));
    EXPECT_EQ(a, dq::geodesicAngle(q1, q0));
    EXPECT_LE(a, M_PI);
  }
  const Qd q = test::randomQuat(rng);
  EXPECT_EQ(dq::geodesicAngle(q, q), 0.0);
  EXPECT_EQ(dq::geodesicAngle(q, dq::negated(q)), 0.0);
  EXPECT_NEAR(dq::geodesicAngle(Qd::Identity(), dq::quatFromXyzw(0.0, 0.0, 1.0, 0.0)), M_PI,
              2 * kEps);
}

TEST(GeodesicAngle, TriangleInequality) {
  std::mt19937_64 rng(4);
  for (int i = 0; i < 1000; ++i) {
    const Qd a = test::randomQuat(rng), b = test::randomQuat(rng), c = test::randomQuat(rng);
    EXPECT_LE(dq::geodesicAngle(a, c),
              dq::geodesicAngle(a, b) + dq::geodesicAngle(b, c) + 8 * kEps);
  }
}

TEST(ChordalDistances, ClosedFormsAndMatrices) {
  std::mt19937_64 rng(5);
  for (int i = 0; i < 2000; ++i) {
    const Qd q0 = test::randomQuat(rng), q1 = i % 3 ? test::randomQuat(rng) : q0;
    const double theta = dq::geodesicAngle(q0, q1);
    EXPECT_NEAR(dq::chordalDistance(q0, q1), 2 * std::sin(theta / 4), 4 * kEps);
    EXPECT_EQ(dq::chordalDistance(q0, q1), dq::chordalDistance(q0, dq::negated(q1)));
    const double fro = dq::rotationChordalDistance(q0, q1);
    EXPECT_NEAR(fro, 2 * std::sqrt(2.0) * std::sin(theta / 2), 8 * kEps);
    EXPECT_NEAR(fro,
                dq::rotationChordalDistance(Eigen::Matrix3d(q0.toRotationMatrix()),
                                            Eigen::Matrix3d(q1.toRotationMatrix())),
                16 * kEps);
    EXPECT_EQ(fro, dq::rotationChordalDistance(dq::negated(q0), q1));
  }
  // Antipodal rotations (theta = pi): sqrt(2) chord, 2 sqrt(2) Frobenius.
  const Qd a = Qd::Identity(), b = dq::quatFromXyzw(1.0, 0.0, 0.0, 0.0);
  EXPECT_NEAR(dq::chordalDistance(a, b), std::sqrt(2.0), 2 * kEps);
  EXPECT_NEAR(dq::rotationChordalDistance(a, b), 2 * std::sqrt(2.0), 4 * kEps);
}

TEST(Distance, FloatAndJet) {
  const Eigen::Quaternionf f0 = Eigen::Quaternionf::Identity();
  const Eigen::Quaternionf f1 = dq::quatExp(Eigen::Vector3f(1e-4f, 0, 0));
  EXPECT_NEAR(dq::geodesicAngle(f0, f1), 1e-4f, 2e-4f * FLT_EPSILON);
  using J = ceres::Jet<double, 3>;
  const Eigen::Vector3d phi(0.3, -0.4, 1.1);
  Eigen::Matrix<J, 3, 1> pj;
  for (int i = 0; i < 3; ++i) pj[i] = J(phi[i], i);
  const Eigen::Quaternion<J> q = dq::quatExp(pj);
  const J a = dq::geodesicAngle(dq::quatIdentity<J>(), q);
  // theta = |phi|: gradient phi / |phi|.
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(a.v[i], phi[i] / phi.norm(), 1e-14);
  const J c = dq::rotationChordalDistance(dq::quatIdentity<J>(), q);
  const double th = phi.norm();
  for (int i = 0; i < 3; ++i)
    EXPECT_NEAR(c.v[i], std::sqrt(2.0) * std::cos(th / 2) * phi[i] / th, 1e-14);
}

}  // namespace
