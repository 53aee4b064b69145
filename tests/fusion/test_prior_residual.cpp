// The fitter's priors and global parametrizations: bias random walk (BiasWalkCost) and the
// linear bias spline (BiasKnots), the 2-DoF gravity direction (GravityModel: Jacobian,
// templated = double, recentring), and the smoothness prior (PositionSmoothnessCost exactly
// lambda * integral |p''|^2, RotationSmoothnessCost its Gauss-Legendre quadrature of
// |alpha|^2) with Jacobians against central differences for every order 3 .. 6 and at
// ordinary, identity, tiny and near-pi rotations.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "dq/exp_log.h"
#include "dq/spline/r3_segment.h"
#include "dq/spline/segment.h"
#include "fusion/fit/model/bias_model.h"
#include "fusion/fit/model/gravity.h"
#include "fusion/fit/model/smoothness_residual.h"
#include "fusion/residual_testing.h"

using namespace dqpose;

namespace {

using test::Params;

TEST(BiasWalk, ResidualAndJacobians) {
  double inv_sigma = 1.0 / (1e-3 * std::sqrt(10.0));
  const fusion::BiasWalkCost cost(&inv_sigma);
  const Params p = {{0.1, -0.2, 0.3}, {0.12, -0.25, 0.31}};
  test::checkJacobians(cost, p, {false, false}, nullptr, 1e-8, "walk");
  const test::Evaluation e = test::evaluate(cost, p, false);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(e.r[k], inv_sigma * (p[1][k] - p[0][k]), 1e-12);
  inv_sigma *= 2.0;  // read through the pointer
  EXPECT_NEAR(test::evaluate(cost, p, false).r[1], 2.0 * e.r[1], 1e-12);
}

TEST(BiasKnots, ConstantForShortSpansLinearOtherwise) {
  const fusion::BiasKnots c = fusion::BiasKnots::make(0.0, 15.0, 10.0);  // < 2 x spacing
  EXPECT_TRUE(c.constant());
  EXPECT_EQ(c.count(), 1);
  const fusion::BiasKnots::Weights w0 = c.weights(7.0);
  EXPECT_EQ(w0.count, 1);
  EXPECT_EQ(w0.w[0], 1.0);

  const fusion::BiasKnots b = fusion::BiasKnots::make(2.0, 62.5, 10.0);
  EXPECT_FALSE(b.constant());
  EXPECT_EQ(b.count(), 7);                              // round(60.5 / 10) = 6 intervals
  EXPECT_NEAR(b.knotTime(b.count() - 1), 62.5, 1e-12);  // shrunk to end exactly
  EXPECT_NEAR(b.knotTime(0), 2.0, 0.0);
  // Linear interpolation: weights sum to 1, exact at knots, continuous across them, clamped
  // to the end intervals outside.
  for (double t = 2.0; t <= 62.5; t += 0.37) {
    const fusion::BiasKnots::Weights w = b.weights(t);
    ASSERT_EQ(w.count, 2);
    EXPECT_NEAR(w.w[0] + w.w[1], 1.0, 1e-15);
    EXPECT_GE(w.w[0], -1e-12);
    EXPECT_GE(w.w[1], -1e-12);
    EXPECT_NEAR(b.knotTime(w.first) * w.w[0] + b.knotTime(w.first + 1) * w.w[1], t,
                1e-9);  // reproduces t
  }
  for (int k = 1; k + 1 < b.count(); ++k) {
    const double t = b.knotTime(k);
    const auto below = b.weights(t - 1e-9), at = b.weights(t);
    // Weight on knot k from both sides ~1.
    EXPECT_NEAR(below.first + 1 == k ? below.w[1] : below.w[0], 1.0, 1e-9);
    EXPECT_NEAR(at.first == k ? at.w[0] : at.w[1], 1.0, 1e-9);
  }
  EXPECT_EQ(b.weights(-5.0).first, 0);
  EXPECT_EQ(b.weights(100.0).first, b.count() - 2);
}

TEST(Gravity, TwoDofJacobianAndTemplatedAgree) {
  std::mt19937_64 rng(80);
  for (const Eigen::Vector3d& dir :
       {Eigen::Vector3d(0, 0, -1), Eigen::Vector3d(0.3, -0.2, -1), Eigen::Vector3d(0, 0, 1),
        Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(test::randomUnit(rng))}) {
    const fusion::GravityModel gm = fusion::GravityModel::fromDirection(dir, 9.81);
    for (const Eigen::Vector2d& d :
         {Eigen::Vector2d(0, 0), Eigen::Vector2d(1e-8, -1e-8), Eigen::Vector2d(0.2, -0.1),
          Eigen::Vector2d(1.5, 2.0), Eigen::Vector2d(M_PI - 1e-3, 0)}) {
      SCOPED_TRACE(::testing::Message() << "dir " << dir.transpose() << " d " << d.transpose());
      Eigen::Matrix<double, 3, 2> J;
      const Eigen::Vector3d g = gm.gravity(d.data(), &J);
      EXPECT_NEAR(g.norm(), 9.81, 1e-12);
      EXPECT_LT((gm.gravity<double>(d.data()) - g).norm(), 1e-13);
      const Eigen::MatrixXd num = test::centralDiff(
          [&](const Eigen::VectorXd& x) { return Eigen::VectorXd(gm.gravity(x.data(), nullptr)); },
          Eigen::VectorXd(d));
      EXPECT_LT(test::relativeError(J, num), 1e-8) << J << "\n" << num;
      // The two columns are independent directions (2 DoF), tangent to the sphere.
      EXPECT_GT(J.col(0).cross(J.col(1)).norm(), 1e-3);
      EXPECT_LT(std::fabs(J.col(0).dot(g)), 1e-9);
      EXPECT_LT(std::fabs(J.col(1).dot(g)), 1e-9);
    }
    const Eigen::Vector2d zero(0, 0);
    EXPECT_LT((gm.direction(zero.data()) - dir.normalized()).norm(), 1e-15);
  }
}

TEST(Gravity, RecenterKeepsTheVectorAndZeroesD) {
  fusion::GravityModel gm =
      fusion::GravityModel::fromDirection(Eigen::Vector3d(0.1, 0.4, -1), 9.81);
  double d[2] = {0.7, -1.2};
  const Eigen::Vector3d g = gm.gravity(d, nullptr);
  gm.recenter(d);
  EXPECT_EQ(d[0], 0.0);
  EXPECT_EQ(d[1], 0.0);
  EXPECT_LT((gm.gravity(d, nullptr) - g).norm(), 1e-14);
  // After recentring the chart is again regular at d = 0 (full-rank Jacobian).
  Eigen::Matrix<double, 3, 2> J;
  gm.gravity(d, &J);
  EXPECT_NEAR(J.col(0).cross(J.col(1)).norm(), 9.81 * 9.81, 1e-9);
}

template <typename KType>
class SmoothnessResidual : public ::testing::Test {};
TYPED_TEST_SUITE(SmoothnessResidual, test::Orders);

TYPED_TEST(SmoothnessResidual, PositionIsExactlyTheAccelerationIntegral) {
  constexpr int K = TypeParam::value;
  std::mt19937_64 rng(90 + K);
  const double dt = 0.05;
  const Eigen::Matrix<double, K - 2, K> F = fusion::positionSmoothnessFactor<K>(dt);
  double sqrt_lambda = std::sqrt(3.0);
  const fusion::PositionSmoothnessCost<K> cost(F, &sqrt_lambda);
  const Params p = test::positionBlocks<K>(rng);
  test::checkJacobians(cost, p, std::vector<bool>(K, false), nullptr, 1e-8, "position smoothness");
  // Reference: composite Simpson on the segment of integral |p''|^2 (p'' of degree K-3:
  // Simpson is exact for K <= 5, and to 1e-12 with 2000 panels for K = 6).
  const auto pp = test::pointers(p);
  const int n = 2000;
  double ref = 0.0;
  for (int i = 0; i <= n; ++i) {
    const double u = static_cast<double>(i) / n;
    const double w = (i == 0 || i == n) ? 1.0 : (i % 2 == 1 ? 4.0 : 2.0);
    const dq::R3Sample<double> s = dq::r3SegmentEvaluate<K, double>(
        pp.data(), dq::uniformCumulativeBasis<K>(u, 1.0 / dt, 2), 2);
    ref += w * s.acceleration.squaredNorm();
  }
  ref *= dt / (3.0 * n);
  ASSERT_GT(ref, 0.0);
  EXPECT_NEAR(cost.integral(pp.data()), ref, 1e-10 * ref);
  const test::Evaluation e = test::evaluate(cost, p, false);
  EXPECT_NEAR(e.r.squaredNorm(), 3.0 * ref, 1e-10 * ref);
  // Linear motion (control points on a line, uniform): zero acceleration, zero prior.
  Params line;
  for (int i = 0; i < K; ++i) line.push_back({0.1 * i, -0.2 * i, 1.0});
  // (to roundoff: |F| |c| eps, F ~ dt^-1.5 = 90)
  EXPECT_LT(test::evaluate(cost, line, false).r.norm(), 1e-14 * F.cwiseAbs().sum() * K);
}

TYPED_TEST(SmoothnessResidual, RotationJacobiansAndQuadrature) {
  constexpr int K = TypeParam::value;
  std::mt19937_64 rng(100 + K);
  const double dt = 0.05;
  const fusion::GaussLegendre gl = fusion::GaussLegendre::onUnitInterval(3);
  std::vector<dq::CumulativeBasis<K>> bases;
  std::vector<double> scales;
  for (std::size_t q = 0; q < gl.nodes.size(); ++q) {
    bases.push_back(dq::uniformCumulativeBasis<K>(gl.nodes[q], 1.0 / dt, 2));
    scales.push_back(std::sqrt(gl.weights[q] * dt));
  }
  double sqrt_lambda = 0.5;
  const fusion::RotationSmoothnessCost<K> cost(&bases, &scales, &sqrt_lambda);
  const fusion::RotationSmoothnessFunctor<K> f{bases, scales, sqrt_lambda};
  for (const test::Scenario& sc : test::scenarios()) {
    const Params p = test::rotationBlocks<K>(sc, rng);
    test::checkJacobians(
        cost, p, std::vector<bool>(K, true),
        [&](const Params& x) { return test::callFunctor(f, x, 9); }, 1e-6, sc.name);
    const auto pp = test::pointers(p);
    double quad = 0.0;
    for (std::size_t q = 0; q < bases.size(); ++q)
      quad += gl.weights[q] * dt *
              dq::segmentEvaluate<dq::So3Group<double>, K>(pp.data(), bases[q], 2)
                  .angular_acceleration.squaredNorm();
    EXPECT_NEAR(cost.integral(pp.data()), quad, 1e-12 * std::max(1.0, quad)) << sc.name;
    EXPECT_NEAR(test::evaluate(cost, p, false).r.squaredNorm(), 0.25 * quad,
                1e-12 * std::max(1.0, quad));
  }
}

TEST(GaussLegendreRule, IntegratesPolynomialsExactly) {
  for (int n = 1; n <= 5; ++n) {
    const fusion::GaussLegendre g = fusion::GaussLegendre::onUnitInterval(n);
    ASSERT_EQ(static_cast<int>(g.nodes.size()), n);
    for (int deg = 0; deg <= 2 * n - 1; ++deg) {
      double s = 0.0;
      for (int q = 0; q < n; ++q) s += g.weights[q] * std::pow(g.nodes[q], deg);
      EXPECT_NEAR(s, 1.0 / (deg + 1), 1e-15) << n << " " << deg;
    }
  }
}

}  // namespace
