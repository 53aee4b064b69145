// fitTrajectory recovers a known trajectory (basalt's test pattern): a random smooth
// ground-truth spline with the fit's own order and knots, exact poses and exact IMU samples
// from its analytic derivatives (known constant biases, tilted gravity, a 7 cm / 40 deg IMU
// extrinsic) -> the fit returns the same trajectory, biases and gravity to near machine
// precision, for every order 3 .. 6; poses only and poses + an orientation stream as well.
//
// Why exact recovery is possible: the truth lies in the model (same spline space, constant
// biases = one bias knot, gravity magnitude given, extrinsic given), the smoothness prior is
// off (--smoothness 0: a prior on acceleration would pull the fit away from a truth that
// accelerates) and the noise levels are given (estimating them from zero residuals is
// degenerate), so the global minimum has cost 0 at the truth.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "dq/exp_log.h"
#include "fusion/fit/fit.h"
#include "fusion/fit_synthetic.h"
#include "support/quat_testing.h"

using namespace dqpose;

namespace {

using test::fit::Truth;

constexpr double kKnotDt = 0.05;
constexpr double kDuration = 6.0;

fusion::FitOptions exactOptions(int order) {
  fusion::FitOptions o;
  o.order = order;
  o.knot_dt_s = kKnotDt;
  o.smoothness = 0.0;
  o.imu_noise.accel = 2e-3;  // densities; discrete = density / sqrt(2.5 ms)
  o.imu_noise.gyro = 2e-4;
  o.imu_noise.accel_walk = 1e-3;
  o.imu_noise.gyro_walk = 1e-5;
  // Exact data: the given densities are the weights (--imu-noise-fixed), no model-error
  // inflation to choose (the cross-validation would pick one on noise-free poses).
  o.inflate_imu_noise = false;
  o.num_threads = 1;
  // Ceres' stopping rules at 1e-14 instead of the defaults (1e-7 relative cost decrease,
  // 1e-9 relative step), which may stop a step early: measured 5e-11 m with the solver of
  // 13 Dec 11:40, 1e-15 m with that of 12:45 (DefaultTolerances below asserts 1e-10); here
  // the test asks what the model and solver can reach.
  o.function_tolerance = 1e-14;
  o.parameter_tolerance = 1e-14;
  return o;
}

fusion::FitInputs exactInputs(const Truth& truth, bool imu) {
  fusion::FitInputs in;
  fusion::PoseStream s;
  s.log = test::fit::samplePoses(truth, test::fit::grid(10'000'000, 6'000'000'000));
  s.rotation_noise_rad = 1e-3;
  s.translation_noise_m = 1e-3;
  in.streams.push_back(s);
  if (imu) in.imu = test::fit::sampleImu(truth, test::fit::grid(2'500'000, 6'000'000'000));
  return in;
}

/// Angle between two vectors, accurate near 0 (atan2 of |a x b| and a . b, not acos).
double angleBetween(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

struct Recovery {
  test::fit::TrajectoryError pose;
  double omega = 0, alpha = 0, vel = 0, acc = 0;  // max derivative errors
};

Recovery measure(const Truth& truth, const fusion::FitResult& r) {
  Recovery out;
  const std::vector<double> times = test::fit::linspace(0.0, kDuration, 1201);
  out.pose = test::fit::compare(
      truth, [&](double t) { return r.trajectory->evaluate(t, 0); }, times);
  for (double t : times) {
    const dq::PoseSample<double> a = truth.spline.evaluate(t, 2), b = r.trajectory->evaluate(t, 2);
    out.omega = std::max(out.omega, (a.angular_velocity - b.angular_velocity).norm());
    out.alpha = std::max(out.alpha, (a.angular_acceleration - b.angular_acceleration).norm());
    out.vel = std::max(out.vel, (a.velocity - b.velocity).norm());
    out.acc = std::max(out.acc, (a.acceleration - b.acceleration).norm());
  }
  return out;
}

class FitRecovery : public ::testing::TestWithParam<int> {};

TEST_P(FitRecovery, ExactPosesAndImuWithExtrinsicGiveTheTruth) {
  const int order = GetParam();
  Truth truth =
      test::fit::makeTruth(order, kKnotDt, kDuration, 100u + static_cast<unsigned>(order));
  test::fit::setExtrinsic(&truth);
  fusion::FitOptions o = exactOptions(order);
  o.marker_R_imu = truth.marker_R_imu;
  o.marker_p_imu = truth.marker_p_imu;
  const fusion::FitInputs in = exactInputs(truth, true);
  const fusion::FitResult r = fusion::fitTrajectory(in, o);

  // The fit has the truth's spline space.
  ASSERT_EQ(r.order, order);
  EXPECT_NEAR(r.knot_dt_s, kKnotDt, 1e-15);
  EXPECT_EQ(r.num_control_points, truth.spline.rotationSpline().numControlPoints());
  ASSERT_TRUE(r.has_imu);
  ASSERT_EQ(r.gyro_bias.size(), 1u);  // 6 s < 2 x the 10 s bias knot spacing: constant

  const Recovery e = measure(truth, r);
  const double g_angle = angleBetween(r.gravity, truth.gravity);
  const double bg = (r.gyro_bias[0] - truth.gyro_bias).norm();
  const double ba = (r.accel_bias[0] - truth.accel_bias).norm();
  std::printf(
      "[order %d] rot %.3g rad, pos %.3g m, omega %.3g rad/s, alpha %.3g, vel %.3g m/s, acc %.3g, "
      "gravity %.3g rad, |g| err %.3g, b_g %.3g rad/s, b_a %.3g m/s^2, cost %.3g, %d iterations\n",
      order, e.pose.max_rot, e.pose.max_pos, e.omega, e.alpha, e.vel, e.acc, g_angle,
      std::fabs(r.gravity.norm() - 9.81), bg, ba, r.final_cost, r.iterations);
  // Near machine precision (eps = 2.2e-16; measured max over the orders: 1e-15 rad, 2.5e-15
  // m, 1e-14 rad/s, 3.6e-13 m/s^2): values O(1) to ~50 eps, first derivatives (x 1/dt = 20)
  // and second derivatives (x 1/dt^2 = 400) with the same margin.
  EXPECT_LT(e.pose.max_rot, 1e-14);
  EXPECT_LT(e.pose.max_pos, 1e-14);
  EXPECT_LT(e.omega, 1e-13);
  EXPECT_LT(e.vel, 1e-13);
  EXPECT_LT(e.alpha, 2e-12);
  EXPECT_LT(e.acc, 2e-12);
  EXPECT_LT(g_angle, 1e-14);
  EXPECT_NEAR(r.gravity.norm(), 9.81, 1e-14);
  EXPECT_LT(bg, 1e-14);
  EXPECT_LT(ba, 1e-13);
  EXPECT_LT(r.final_cost, 1e-18);
  EXPECT_LE(r.iterations, 20);     // Gauss-Newton-like convergence, not a crawl
  EXPECT_GT(r.initial_cost, 1.0);  // the start was not the answer
}

INSTANTIATE_TEST_SUITE_P(Orders, FitRecovery, ::testing::Values(3, 4, 5, 6),
                         [](const ::testing::TestParamInfo<int>& i) {
                           std::string name = "K";  // (not "K" + ...: GCC 12's false -Wrestrict)
                           name += std::to_string(i.param);
                           return name;
                         });

TEST(FitRecoveryDefaultTolerances, StopWithin1e10OfTheTruth) {
  // The shipped stopping rules (FitOptions defaults) on the same problem (order 4).
  Truth truth = test::fit::makeTruth(4, kKnotDt, kDuration, 104);
  test::fit::setExtrinsic(&truth);
  fusion::FitOptions o = exactOptions(4);
  const fusion::FitOptions defaults;
  o.function_tolerance = defaults.function_tolerance;
  o.parameter_tolerance = defaults.parameter_tolerance;
  o.marker_R_imu = truth.marker_R_imu;
  o.marker_p_imu = truth.marker_p_imu;
  const fusion::FitResult r = fusion::fitTrajectory(exactInputs(truth, true), o);
  const Recovery e = measure(truth, r);
  std::printf("[default tolerances] rot %.3g rad, pos %.3g m, gravity %.3g rad, b_a %.3g\n",
              e.pose.max_rot, e.pose.max_pos, angleBetween(r.gravity, truth.gravity),
              (r.accel_bias[0] - truth.accel_bias).norm());
  EXPECT_LT(e.pose.max_rot, 1e-10);
  EXPECT_LT(e.pose.max_pos, 1e-10);
  EXPECT_LT(angleBetween(r.gravity, truth.gravity), 1e-10);
  EXPECT_LT((r.gyro_bias[0] - truth.gyro_bias).norm(), 1e-10);
  EXPECT_LT((r.accel_bias[0] - truth.accel_bias).norm(), 1e-9);
}

TEST(FitRecoveryNoImu, ExactPosesGiveTheTruth) {
  const Truth truth = test::fit::makeTruth(4, kKnotDt, kDuration, 7);
  const fusion::FitResult r = fusion::fitTrajectory(exactInputs(truth, false), exactOptions(4));
  EXPECT_FALSE(r.has_imu);
  const Recovery e = measure(truth, r);
  std::printf("[no imu] rot %.3g rad, pos %.3g m, omega %.3g, acc %.3g\n", e.pose.max_rot,
              e.pose.max_pos, e.omega, e.acc);
  EXPECT_LT(e.pose.max_rot, 1e-14);
  EXPECT_LT(e.pose.max_pos, 1e-14);
  EXPECT_LT(e.omega, 1e-13);
  EXPECT_LT(e.acc, 2e-12);
}

TEST(FitRecoveryNoImu, ExactPosesAndAnOrientationStream) {
  const Truth truth = test::fit::makeTruth(4, kKnotDt, kDuration, 8);
  fusion::FitInputs in = exactInputs(truth, false);
  // A rotation-only stream at 150 Hz offset by 1 ms, in every other row sign-flipped; its
  // positions are garbage (it constrains rotation only).
  fusion::PoseStream o;
  std::vector<std::int64_t> t;
  for (std::int64_t x = 1'000'000; x < 6'000'000'000; x += 6'666'667)
    t.push_back(test::fit::kOrigin + x);
  o.log = test::fit::samplePoses(truth, t);
  o.log.path = "orientations.tum";
  for (std::size_t k = 0; k < o.log.size(); ++k) {
    if (k % 2 == 1) o.log.rotation[k] = dq::negated(o.log.rotation[k]);
    o.log.position[k] = Eigen::Vector3d(100.0 + k, -50.0, 3.0);
  }
  o.rotation_only = true;
  o.rotation_noise_rad = 1e-3;
  in.streams.push_back(o);
  const fusion::FitResult r = fusion::fitTrajectory(in, exactOptions(4));
  ASSERT_EQ(r.streams.size(), 2u);
  EXPECT_EQ(r.streams[1].kind, "orientations");
  EXPECT_EQ(r.streams[1].samples, o.log.size());
  const Recovery e = measure(truth, r);
  EXPECT_LT(e.pose.max_rot, 1e-14);
  EXPECT_LT(e.pose.max_pos, 1e-14);
}

}  // namespace
