// Pose-measurement residuals (fusion/fit/model/pose_residual.h), orders 3 .. 6: analytic Jacobians
// against central differences (tangent space of the right-perturbation manifold, and ambient
// space against the templated functor), at ordinary, identity, tiny and near-pi rotations, at
// both segment ends and inside; the residual is log(q_meas^-1 R(t)) / sigma and sign-invariant
// (q_meas -> -q_meas or any control point -> -q_i changes nothing), reads its 1/sigma through
// the pointer and is silenced by its gate.
#include <gtest/gtest.h>

#include <random>

#include "dq/exp_log.h"
#include "dq/spline/segment.h"
#include "fusion/fit/model/pose_residual.h"
#include "fusion/residual_testing.h"

using namespace dqpose;

namespace {

using test::Params;

template <typename KType>
class PoseResidual : public ::testing::Test {};
TYPED_TEST_SUITE(PoseResidual, test::Orders);

TYPED_TEST(PoseResidual, RotationJacobiansMatchCentralDifferences) {
  constexpr int K = TypeParam::value;
  std::mt19937_64 rng(10 + K);
  const double inv_sigma = 1.0 / 3e-3;
  for (const test::Scenario& sc : test::scenarios()) {
    for (double u : test::segmentTimes()) {
      const Params p = test::rotationBlocks<K>(sc, rng);
      const dq::CumulativeBasis<K> b = dq::uniformCumulativeBasis<K>(u, test::kInvDt, 0);
      const auto pp = test::pointers(p);
      const Eigen::Quaterniond R =
          dq::segmentEvaluate<dq::So3Group<double>, K>(pp.data(), b, 0).rotation;
      // Measurement with error of the scenario's size: residual = log(q_meas^-1 R) = +phi.
      const Eigen::Vector3d phi = sc.residual_angle * test::randomUnit(rng);
      const Eigen::Quaterniond meas = (R * dq::quatExp(Eigen::Vector3d(-phi))).normalized();
      const fusion::RotationMeasurementCost<K> cost(b, meas, &inv_sigma);
      const fusion::RotationMeasurementFunctor<K> f{b, meas, inv_sigma};
      const std::string what = sc.name + " u=" + std::to_string(u);
      // The residual is the whitened error vector itself (cross-checks the log convention).
      const test::Evaluation e = test::evaluate(cost, p, false);
      EXPECT_LT((e.r - inv_sigma * phi).norm(), 1e-8 * inv_sigma) << what;
      EXPECT_LT((cost.rawResidual(pp.data()) - phi).norm(), 1e-8) << what;
      test::checkJacobians(
          cost, p, std::vector<bool>(K, true),
          [&](const Params& x) { return test::callFunctor(f, x, 3); }, 1e-6, what);
    }
  }
}

TYPED_TEST(PoseResidual, PositionJacobiansMatchCentralDifferences) {
  constexpr int K = TypeParam::value;
  std::mt19937_64 rng(20 + K);
  const double inv_sigma = 1.0 / 2e-3;
  for (double u : test::segmentTimes()) {
    const Params p = test::positionBlocks<K>(rng);
    const dq::CumulativeBasis<K> b = dq::uniformCumulativeBasis<K>(u, test::kInvDt, 0);
    const Eigen::Vector3d meas(0.1, -0.2, 0.05);
    const fusion::PositionMeasurementCost<K> cost(b, meas, &inv_sigma);
    const fusion::PositionMeasurementFunctor<K> f{b, meas, inv_sigma};
    test::checkJacobians(
        cost, p, std::vector<bool>(K, false),
        [&](const Params& x) { return test::callFunctor(f, x, 3); }, 1e-7,
        "u=" + std::to_string(u));
    // p(t) - p_meas with the spline position.
    const auto pp = test::pointers(p);
    const Eigen::Vector3d pos = dq::r3SegmentEvaluate<K, double>(pp.data(), b, 0).position;
    EXPECT_LT((cost.rawResidual(pp.data()) - (pos - meas)).norm(), 1e-14);
  }
}

TYPED_TEST(PoseResidual, SignInvariant) {
  constexpr int K = TypeParam::value;
  std::mt19937_64 rng(30 + K);
  const double inv_sigma = 100.0;
  for (const test::Scenario& sc : test::scenarios()) {
    SCOPED_TRACE(sc.name);
    const Params p = test::rotationBlocks<K>(sc, rng);
    const dq::CumulativeBasis<K> b = dq::uniformCumulativeBasis<K>(0.61, test::kInvDt, 0);
    const auto pp = test::pointers(p);
    const Eigen::Quaterniond R =
        dq::segmentEvaluate<dq::So3Group<double>, K>(pp.data(), b, 0).rotation;
    const Eigen::Quaterniond meas =
        (R * dq::quatExp(Eigen::Vector3d(sc.residual_angle * test::randomUnit(rng)))).normalized();
    const fusion::RotationMeasurementCost<K> cost(b, meas, &inv_sigma);
    const fusion::RotationMeasurementCost<K> flipped_meas(b, dq::negated(meas), &inv_sigma);
    const test::Evaluation e = test::evaluate(cost, p);
    const test::Evaluation em = test::evaluate(flipped_meas, p);
    const double tol = 1e-12 * inv_sigma;
    EXPECT_LT((e.r - em.r).cwiseAbs().maxCoeff(), tol);
    for (int i = 0; i < K; ++i)
      EXPECT_LT((e.J[i] - em.J[i]).cwiseAbs().maxCoeff(), 1e-9 * inv_sigma) << i;
    // Any control point negated: same residual, same tangent Jacobian (J_a(-q) P(-q) = J_a P).
    for (int i = 0; i < K; ++i) {
      Params x = p;
      for (double& c : x[i]) c = -c;
      const test::Evaluation ex = test::evaluate(cost, x);
      EXPECT_LT((e.r - ex.r).cwiseAbs().maxCoeff(), tol) << i;
      for (int j = 0; j < K; ++j) {
        const Eigen::MatrixXd t0 =
            e.J[j] * fusion::RightQuaternionManifold::plusJacobian(p[j].data());
        const Eigen::MatrixXd t1 =
            ex.J[j] * fusion::RightQuaternionManifold::plusJacobian(x[j].data());
        EXPECT_LT((t0 - t1).cwiseAbs().maxCoeff(), 1e-9 * inv_sigma) << i << " " << j;
      }
    }
  }
}

TEST(PoseResidualScaleAndGate, NoiseReadThroughThePointerGateSilences) {
  std::mt19937_64 rng(40);
  const Params p = test::rotationBlocks<4>(test::scenarios()[0], rng);
  const dq::CumulativeBasis<4> b = dq::uniformCumulativeBasis<4>(0.5, test::kInvDt, 0);
  double inv_sigma = 10.0;
  const Eigen::Quaterniond meas = dq::quatExp(Eigen::Vector3d(0.2, 0.1, -0.3));
  fusion::RotationMeasurementCost<4> cost(b, meas, &inv_sigma);
  const test::Evaluation e10 = test::evaluate(cost, p);
  inv_sigma = 30.0;  // the fitter re-estimates noise between rounds without rebuilding
  const test::Evaluation e30 = test::evaluate(cost, p);
  EXPECT_LT((e30.r - 3.0 * e10.r).norm(), 1e-12 * e30.r.norm());
  EXPECT_LT((e30.J[2] - 3.0 * e10.J[2]).norm(), 1e-12 * e30.J[2].norm());
  EXPECT_GT(e30.r.norm(), 0.0);
  cost.setGate(0.0);
  EXPECT_EQ(cost.gate(), 0.0);
  const test::Evaluation g = test::evaluate(cost, p);
  EXPECT_EQ(g.r.norm(), 0.0);
  for (const auto& J : g.J) EXPECT_EQ(J.norm(), 0.0);
  // rawResidual ignores the gate and the noise.
  const auto pp = test::pointers(p);
  EXPECT_GT(cost.rawResidual(pp.data()).norm(), 0.1);

  const Params pos = test::positionBlocks<4>(rng);
  fusion::PositionMeasurementCost<4> pc(b, Eigen::Vector3d(1, 2, 3), &inv_sigma);
  EXPECT_GT(test::evaluate(pc, pos).r.norm(), 0.0);
  pc.setGate(0.0);
  const test::Evaluation pg = test::evaluate(pc, pos);
  EXPECT_EQ(pg.r.norm(), 0.0);
  for (const auto& J : pg.J) EXPECT_EQ(J.norm(), 0.0);
}

}  // namespace
