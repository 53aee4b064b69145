// IMU residuals (fusion/fit/model/imu_residual.h), orders 3 .. 6: gyro ((I + E_g) R_MI^T w + b_g -
// w_meas) and accelerometer ((I + E_a) R_MI^T [R^T (a_W - g_W) + alpha x l + w x (w x l)] + b_a -
// a_meas) against central differences in every parameter block (rotations in the tangent and
// ambient spaces, positions, one or two bias knots, gravity d, intrinsics E), with a nonzero lever
// arm and extrinsic rotation (and without: the no-lever-arm branch), zero and nonzero E, at
// ordinary, identity, tiny and near-pi rotations; the residual values against an independent
// evaluation of the measurement model from the spline sample.
#include <gtest/gtest.h>

#include <random>

#include "dq/exp_log.h"
#include "dq/spline/r3_segment.h"
#include "dq/spline/segment.h"
#include "fusion/fit/model/imu_residual.h"
#include "fusion/residual_testing.h"

using namespace dqpose;

namespace {

using test::Params;

struct ImuCase {
  std::string name;
  bool lever;
  bool intrinsics;
  int bias_count;
};

std::vector<ImuCase> imuCases() {
  return {{"lever arm, E, 2 bias knots", true, true, 2},
          {"lever arm, E = 0, 1 bias knot", true, false, 1},
          {"no lever arm, E, 1 bias knot", false, true, 1}};
}

fusion::ImuExtrinsic extrinsic(bool lever) {
  fusion::ImuExtrinsic x;
  x.R_MI = dq::quatExp(Eigen::Vector3d(0.4, -0.7, 0.2)).toRotationMatrix();
  if (lever) x.p_MI = Eigen::Vector3d(0.08, -0.05, 0.12);
  return x;
}

fusion::BiasKnots::Weights biasWeights(int count) {
  fusion::BiasKnots::Weights w;
  w.count = count;
  if (count == 2) {
    w.first = 3;
    w.w[0] = 0.35;
    w.w[1] = 0.65;
  }
  return w;
}

std::vector<double> intrinsicBlock(bool nonzero, std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 0.02);
  std::vector<double> e(9, 0.0);
  if (nonzero)
    for (double& x : e) x = n(rng);
  return e;
}

template <typename KType>
class ImuResidual : public ::testing::Test {};
TYPED_TEST_SUITE(ImuResidual, test::Orders);

TYPED_TEST(ImuResidual, GyroJacobiansMatchCentralDifferences) {
  constexpr int K = TypeParam::value;
  std::mt19937_64 rng(50 + K);
  const double inv_sigma = 1.0 / 4e-3;
  for (const ImuCase& ic : imuCases()) {
    for (const test::Scenario& sc : test::scenarios()) {
      for (double u : test::segmentTimes()) {
        const std::string what = ic.name + ", " + sc.name + ", u=" + std::to_string(u);
        const fusion::ImuExtrinsic x = extrinsic(ic.lever);
        const fusion::BiasKnots::Weights bw = biasWeights(ic.bias_count);
        Params p = test::rotationBlocks<K>(sc, rng);
        for (int c = 0; c < bw.count; ++c) p.push_back({0.01 * (c + 1), -0.02, 0.005 * c});
        p.push_back(intrinsicBlock(ic.intrinsics, rng));
        const dq::CumulativeBasis<K> b = dq::uniformCumulativeBasis<K>(u, test::kInvDt, 1);
        const Eigen::Vector3d meas(0.3, -0.1, 0.2);
        const fusion::GyroCost<K> cost(b, meas, bw, x.R_MI, &inv_sigma);
        const fusion::GyroFunctor<K> f{b, meas, bw, x, inv_sigma};
        std::vector<bool> quat(p.size(), false);
        for (int i = 0; i < K; ++i) quat[i] = true;
        test::checkJacobians(
            cost, p, quat, [&](const Params& y) { return test::callFunctor(f, y, 3); }, 1e-6, what);
        // Independent model evaluation.
        const auto pp = test::pointers(p);
        const dq::So3Sample<double> s =
            dq::segmentEvaluate<dq::So3Group<double>, K>(pp.data(), b, 1);
        const Eigen::Matrix3d E =
            Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(p.back().data());
        Eigen::Vector3d bias = bw.w[0] * Eigen::Map<const Eigen::Vector3d>(p[K].data());
        if (bw.count == 2) bias += bw.w[1] * Eigen::Map<const Eigen::Vector3d>(p[K + 1].data());
        const Eigen::Vector3d want =
            (Eigen::Matrix3d::Identity() + E) * x.R_MI.transpose() * s.angular_velocity + bias -
            meas;
        EXPECT_LT((cost.rawResidual(pp.data()) - want).norm(), 1e-12 * std::max(1.0, want.norm()))
            << what;
      }
    }
  }
}

TYPED_TEST(ImuResidual, AccelJacobiansMatchCentralDifferences) {
  constexpr int K = TypeParam::value;
  std::mt19937_64 rng(60 + K);
  const double inv_sigma = 1.0 / 2e-2;
  const fusion::GravityModel gm =
      fusion::GravityModel::fromDirection(Eigen::Vector3d(0.1, 0.2, -1.0), 9.81);
  for (const ImuCase& ic : imuCases()) {
    for (const test::Scenario& sc : test::scenarios()) {
      for (double u : test::segmentTimes()) {
        const std::string what = ic.name + ", " + sc.name + ", u=" + std::to_string(u);
        const fusion::ImuExtrinsic x = extrinsic(ic.lever);
        const fusion::BiasKnots::Weights bw = biasWeights(ic.bias_count);
        // Smaller increments for the near-pi case would hide nothing: keep the scenario's,
        // but scale positions so p'' is O(10 m/s^2) (dt = 50 ms).
        Params p =
            test::concat(test::rotationBlocks<K>(sc, rng), test::positionBlocks<K>(rng, 0.01));
        for (int c = 0; c < bw.count; ++c) p.push_back({0.05 * (c + 1), -0.03, 0.02 * c});
        p.push_back({0.03, -0.05});  // gravity d
        p.push_back(intrinsicBlock(ic.intrinsics, rng));
        const dq::CumulativeBasis<K> b = dq::uniformCumulativeBasis<K>(u, test::kInvDt, 2);
        const Eigen::Vector3d meas(0.5, -9.6, 0.8);
        const fusion::AccelCost<K> cost(b, meas, bw, x, &gm, &inv_sigma);
        const fusion::AccelFunctor<K> f{b, meas, bw, x, gm, inv_sigma};
        std::vector<bool> quat(p.size(), false);
        for (int i = 0; i < K; ++i) quat[i] = true;
        test::checkJacobians(
            cost, p, quat, [&](const Params& y) { return test::callFunctor(f, y, 3); }, 1e-6, what);
        // Independent model evaluation: f_I from the spline sample.
        const auto pp = test::pointers(p);
        const dq::So3Sample<double> s =
            dq::segmentEvaluate<dq::So3Group<double>, K>(pp.data(), b, 2);
        const dq::R3Sample<double> ps = dq::r3SegmentEvaluate<K, double>(pp.data() + K, b, 2);
        const Eigen::Vector3d g = gm.gravity(p[2 * K + bw.count].data(), nullptr);
        const Eigen::Vector3d& w = s.angular_velocity;
        const Eigen::Vector3d& l = x.p_MI;
        const Eigen::Vector3d f_M = s.rotation.conjugate() * (ps.acceleration - g) +
                                    s.angular_acceleration.cross(l) + w.cross(w.cross(l));
        const Eigen::Matrix3d E =
            Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(p.back().data());
        Eigen::Vector3d bias = bw.w[0] * Eigen::Map<const Eigen::Vector3d>(p[2 * K].data());
        if (bw.count == 2) bias += bw.w[1] * Eigen::Map<const Eigen::Vector3d>(p[2 * K + 1].data());
        const Eigen::Vector3d want =
            (Eigen::Matrix3d::Identity() + E) * x.R_MI.transpose() * f_M + bias - meas;
        EXPECT_LT((cost.rawResidual(pp.data()) - want).norm(), 1e-12 * std::max(1.0, want.norm()))
            << what;
      }
    }
  }
}

TEST(ImuResidualModel, AccelAtRestReadsMinusGravityInTheImuFrame) {
  // All control points equal: no motion; f_I = R_IM R^T (-g_W) + b_a, independent of the lever arm.
  const Eigen::Quaterniond q = dq::quatExp(Eigen::Vector3d(0.2, -1.1, 0.4));
  Params p;
  for (int i = 0; i < 4; ++i) p.push_back(test::block(q));
  for (int i = 0; i < 4; ++i) p.push_back({1.0, 2.0, 3.0});
  p.push_back({0.1, 0.2, 0.3});
  p.push_back({0.0, 0.0});
  p.push_back(std::vector<double>(9, 0.0));
  const fusion::GravityModel gm =
      fusion::GravityModel::fromDirection(Eigen::Vector3d(0, 0, -1), 9.81);
  const fusion::ImuExtrinsic x = extrinsic(true);
  const double inv_sigma = 1.0;
  const fusion::AccelCost<4> cost(dq::uniformCumulativeBasis<4>(0.3, test::kInvDt, 2),
                                  Eigen::Vector3d::Zero(), biasWeights(1), x, &gm, &inv_sigma);
  const auto pp = test::pointers(p);
  const Eigen::Vector3d want = x.R_MI.transpose() * (q.conjugate() * Eigen::Vector3d(0, 0, 9.81)) +
                               Eigen::Vector3d(0.1, 0.2, 0.3);
  EXPECT_LT((cost.rawResidual(pp.data()) - want).norm(), 1e-12);
  // The accelerometer at rest reads +g "up": 9.81 along the body's view of world +z.
  EXPECT_NEAR((cost.rawResidual(pp.data()) - Eigen::Vector3d(0.1, 0.2, 0.3)).norm(), 9.81, 1e-12);
}

TEST(ImuResidualModel, IntrinsicPriorJacobian) {
  const fusion::IntrinsicPriorCost cost(0.02);
  std::mt19937_64 rng(70);
  const Params p = {intrinsicBlock(true, rng)};
  test::checkJacobians(cost, p, {false}, nullptr, 1e-8, "prior");
  const test::Evaluation e = test::evaluate(cost, p, false);
  for (int k = 0; k < 9; ++k) EXPECT_NEAR(e.r[k], p[0][k] / 0.02, 1e-12);
}

}  // namespace
