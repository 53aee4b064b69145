// The rotation control points' manifold (fusion/fit/model/quaternion_manifold.h): Plus(q, d) = q
// exp(d), Minus(y, q) = log(q^-1 y) (sign-invariant), PlusJacobian / MinusJacobian against central
// differences, MinusJacobian * PlusJacobian = I, Ceres' own manifold invariants, and the
// ambient-Jacobian helper (J_a P = J_t, J_a q = 0), at identity, tiny, ordinary and near-pi
// rotations (w = 1e-12, w = 0, w < 0).
#include <ceres/manifold_test_utils.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "dq/exp_log.h"
#include "fusion/fit/model/quaternion_manifold.h"
#include "support/numdiff.h"
#include "support/quat_testing.h"

using namespace dqpose;

namespace {

using fusion::RightQuaternionManifold;

/// Base points: identity, tiny, ordinary, near pi (w = 1e-12, w = 0, w < 0), random.
std::vector<Eigen::Quaterniond> basePoints() {
  std::mt19937_64 rng(3);
  std::vector<Eigen::Quaterniond> out;
  out.push_back(Eigen::Quaterniond::Identity());
  out.push_back(dq::quatExp(Eigen::Vector3d(1e-8 * test::randomUnit(rng))));
  out.push_back(dq::quatExp(Eigen::Vector3d(0.9 * test::randomUnit(rng))));
  const Eigen::Vector3d a = test::randomUnit(rng);
  out.push_back(dq::quatFromXyzw(a.x() * std::sqrt(1 - 1e-24), a.y() * std::sqrt(1 - 1e-24),
                                 a.z() * std::sqrt(1 - 1e-24), 1e-12));
  out.push_back(dq::quatFromXyzw(a.x(), a.y(), a.z(), 0.0));
  out.push_back(dq::negated(dq::quatExp(Eigen::Vector3d(2.0 * test::randomUnit(rng)))));  // w < 0
  for (int i = 0; i < 3; ++i) out.push_back(test::randomQuat(rng));
  return out;
}

std::vector<Eigen::Vector3d> deltas() {
  std::mt19937_64 rng(4);
  std::vector<Eigen::Vector3d> out;
  for (double a : {0.0, 1e-12, 1e-8, 1e-4, 0.5, 2.0, M_PI - 1e-6})
    out.push_back(a * test::randomUnit(rng));
  return out;
}

TEST(FitManifold, PlusIsRightMultiplicationByExp) {
  const RightQuaternionManifold m;
  EXPECT_EQ(m.AmbientSize(), 4);
  EXPECT_EQ(m.TangentSize(), 3);
  for (const Eigen::Quaterniond& q : basePoints()) {
    for (const Eigen::Vector3d& d : deltas()) {
      double out[4];
      ASSERT_TRUE(m.Plus(q.coeffs().data(), d.data(), out));
      const Eigen::Quaterniond got = dq::quatFromXyzw(out[0], out[1], out[2], out[3]);
      const Eigen::Quaterniond want = q * dq::quatExp(d);
      EXPECT_LT((got.coeffs() - want.coeffs()).cwiseAbs().maxCoeff(), 1e-15)
          << q.coeffs().transpose() << " " << d.transpose();
      EXPECT_NEAR(got.norm(), 1.0, 1e-15);
      // Minus undoes Plus (|d| < pi), for y and -y alike, and is the principal log.
      double back[3];
      ASSERT_TRUE(m.Minus(out, q.coeffs().data(), back));
      EXPECT_LT((Eigen::Map<Eigen::Vector3d>(back) - d).norm(), 1e-12) << d.transpose();
      const Eigen::Vector4d neg = -Eigen::Map<Eigen::Vector4d>(out);
      double back_neg[3];
      ASSERT_TRUE(m.Minus(neg.data(), q.coeffs().data(), back_neg));
      EXPECT_EQ(Eigen::Vector3d(back_neg[0], back_neg[1], back_neg[2]),
                Eigen::Vector3d(back[0], back[1], back[2]));
    }
  }
}

TEST(FitManifold, JacobiansMatchCentralDifferences) {
  const RightQuaternionManifold m;
  for (const Eigen::Quaterniond& q : basePoints()) {
    SCOPED_TRACE(::testing::Message() << q.coeffs().transpose());
    double Pj[12], Mj[12];
    ASSERT_TRUE(m.PlusJacobian(q.coeffs().data(), Pj));
    ASSERT_TRUE(m.MinusJacobian(q.coeffs().data(), Mj));
    const Eigen::Map<const Eigen::Matrix<double, 4, 3, Eigen::RowMajor>> P(Pj);
    const Eigen::Map<const Eigen::Matrix<double, 3, 4, Eigen::RowMajor>> M(Mj);
    const Eigen::Matrix<double, 4, 3> P_static =
        RightQuaternionManifold::plusJacobian(q.coeffs().data());
    EXPECT_EQ(P, P_static);
    const Eigen::MatrixXd num_plus = test::centralDiff(
        [&](const Eigen::VectorXd& d) {
          Eigen::Vector4d out;
          m.Plus(q.coeffs().data(), d.data(), out.data());
          return Eigen::VectorXd(out);
        },
        Eigen::VectorXd::Zero(3));
    EXPECT_LT(test::relativeError(P, num_plus), 1e-9) << P << "\n" << num_plus;
    // Minus(y, q) in the ambient coordinates of y at y = q (Minus is scale-invariant in y, so
    // the radial direction is annihilated, as 4 P^T does).
    const Eigen::MatrixXd num_minus = test::centralDiff(
        [&](const Eigen::VectorXd& y) {
          Eigen::Vector3d out;
          m.Minus(y.data(), q.coeffs().data(), out.data());
          return Eigen::VectorXd(out);
        },
        Eigen::VectorXd(q.coeffs()));
    EXPECT_LT(test::relativeError(M, num_minus), 1e-8) << M << "\n" << num_minus;
    EXPECT_LT((M * P - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-15);
    EXPECT_LT((P.transpose() * q.coeffs()).norm(), 1e-15);  // tangent vectors are orthogonal to q
  }
}

TEST(FitManifold, CeresInvariantsHold) {
  using namespace ceres;  // the invariant matchers are unqualified in Ceres' macro
  const fusion::RightQuaternionManifold manifold;
  std::mt19937_64 rng(5);
  for (const Eigen::Quaterniond& q : basePoints()) {
    SCOPED_TRACE(::testing::Message() << q.coeffs().transpose());
    const Vector x = q.coeffs();
    const Vector delta = Eigen::Vector3d(0.7 * test::randomUnit(rng));
    // y in x's hemisphere: Plus(x, Minus(y, x)) returns the representative x exp(log(x^-1 y)).
    const Eigen::Quaterniond yq = q * dq::quatExp(Eigen::Vector3d(1.1 * test::randomUnit(rng)));
    const Vector y = yq.coeffs();
    EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD(manifold, x, delta, y, 1e-9);
  }
}

template <int Rows>
void checkAmbient(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  for (const Eigen::Quaterniond& q : basePoints()) {
    Eigen::Matrix<double, Rows, 3> Jt;
    for (int r = 0; r < Rows; ++r)
      for (int c = 0; c < 3; ++c) Jt(r, c) = n(rng);
    Eigen::Matrix<double, Rows, 4, Eigen::RowMajor> Ja;
    fusion::ambientFromTangent<Rows>(q.coeffs().data(), Jt, Ja.data());
    const Eigen::Matrix<double, 4, 3> P = RightQuaternionManifold::plusJacobian(q.coeffs().data());
    EXPECT_LT((Ja * P - Jt).cwiseAbs().maxCoeff(), 1e-14 * Jt.cwiseAbs().maxCoeff());
    EXPECT_LT((Ja * q.coeffs()).cwiseAbs().maxCoeff(), 1e-14 * Jt.cwiseAbs().maxCoeff());
    // Equal to J_t 4 P^T (the documented formula).
    EXPECT_LT((Ja - 4.0 * Jt * P.transpose()).cwiseAbs().maxCoeff(),
              1e-14 * Jt.cwiseAbs().maxCoeff());
  }
}

TEST(FitManifold, AmbientFromTangent) {
  std::mt19937_64 rng(6);
  checkAmbient<3>(rng);
  checkAmbient<6>(rng);
}

}  // namespace
