// The fitter's solver paths and its first-round outlier gates:
//  - FitSolver::kBanded (fusion/fit/solver/banded_solver.h) and FitSolver::kCeres (ceres::Solve)
//  give the
//    same fit (poses + IMU with noise and a dropout, both couplings), solved tightly;
//  - detail::firstRoundGates gates gross outliers (alone, in pairs, at the ends, beside a gap)
//    and keeps their neighbours, clean data and clean data of fast motion at a low rate.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "dq/exp_log.h"
#include "fusion/fit/fit.h"
#include "fusion/fit/fit_internal.h"
#include "fusion/fit_synthetic.h"
#include "support/quat_testing.h"

using namespace dqpose;

namespace {

using test::fit::Truth;

constexpr double kDeg = M_PI / 180.0;

TEST(FitSolver, BandedAndCeresGiveTheSameFit) {
  Truth truth = test::fit::makeTruth(4, 0.1, 4.0, 31, 0.04, 0.03);
  test::fit::setExtrinsic(&truth);
  fusion::PoseStream ps;
  const fusion::PoseLog all = test::fit::samplePoses(
      truth, test::fit::grid(20'000'000, 4'000'000'000), 0.3 * kDeg, 1e-3, 32);
  for (std::size_t k = 0; k < all.size(); ++k) {  // a 0.5 s dropout
    const double t = test::fit::sec(all.t_ns[k]);
    if (t > 1.5 && t < 2.0) continue;
    ps.log.t_ns.push_back(all.t_ns[k]);
    ps.log.rotation.push_back(all.rotation[k]);
    ps.log.position.push_back(all.position[k]);
    ps.log.line.push_back(all.line[k]);
  }
  fusion::FitInputs in;
  in.streams.push_back(ps);
  in.imu = test::fit::sampleImu(truth, test::fit::grid(5'000'000, 4'000'000'000), 2e-3, 2e-2, 33);
  for (fusion::Coupling coupling : {fusion::Coupling::kSplit, fusion::Coupling::kDualQuaternion}) {
    SCOPED_TRACE(coupling == fusion::Coupling::kSplit ? "split" : "dq");
    fusion::FitOptions o;
    o.coupling = coupling;
    o.marker_R_imu = truth.marker_R_imu;
    o.marker_p_imu = truth.marker_p_imu;
    o.function_tolerance = 1e-13;
    o.parameter_tolerance = 1e-13;
    o.max_iterations = 100;
    o.num_threads = 2;
    o.solver = fusion::FitSolver::kBanded;
    const fusion::FitResult banded = fusion::fitTrajectory(in, o);
    o.solver = fusion::FitSolver::kCeres;
    const fusion::FitResult ceres = fusion::fitTrajectory(in, o);
    EXPECT_NE(banded.linear_solver, ceres.linear_solver);
    ASSERT_EQ(banded.rounds.size(), ceres.rounds.size());
    EXPECT_NEAR(banded.final_cost, ceres.final_cost, 1e-8 * ceres.final_cost);
    double dp = 0.0, dr = 0.0;
    for (double t :
         test::fit::linspace(banded.trajectory->tMin(), banded.trajectory->tMax(), 400)) {
      const dq::PoseSample<double> a = banded.trajectory->evaluate(t, 0),
                                   b = ceres.trajectory->evaluate(t, 0);
      dp = std::max(dp, (a.position - b.position).norm());
      dr = std::max(dr, static_cast<double>(test::angleBetween(a.rotation, b.rotation)));
    }
    EXPECT_LT(dp, 1e-7);
    EXPECT_LT(dr, 1e-7);
    EXPECT_NEAR(banded.streams[0].translation_sigma, ceres.streams[0].translation_sigma,
                1e-6 * ceres.streams[0].translation_sigma);
  }
}

/// A 30 Hz stream of smooth motion (frequencies x speed) with 1 mm / 0.3 deg noise (seed), as the
/// fitter prepares it.
fusion::detail::PreparedStream smoothStream(unsigned seed, double speed = 1.0, int n = 300) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  fusion::detail::PreparedStream s;
  s.median_period = 1.0 / 30.0;
  for (int k = 0; k < n; ++k) {
    const double t = k / 30.0;
    if (t > 5.0 && t < 6.0) continue;  // a 1 s gap
    s.t.push_back(t);
    const double x = speed * t;
    const Eigen::Vector3d phi(std::sin(x), 0.5 * std::cos(1.3 * x), 0.2 * x);
    s.q.push_back(dq::quatExp(phi) *
                  dq::quatExp(Eigen::Vector3d(
                      0.3 * kDeg * Eigen::Vector3d(noise(rng), noise(rng), noise(rng)))));
    s.p.push_back(Eigen::Vector3d(0.5 * std::sin(2 * x), 0.3 * x, std::cos(x)) +
                  1e-3 * Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
  }
  return s;
}

TEST(FitSolver, FirstRoundGatesCatchGrossOutliersOnly) {
  const double sp = 1e-3, sr = 0.3 * kDeg;
  // Clean data: nothing is gated, also when the motion is so fast (8x: 128 m/s^2, 64 rad/s^2)
  // that every prediction from 30 Hz neighbours misses by more than 10 sigma of the noise.
  for (double speed : {1.0, 8.0}) {
    const fusion::detail::PreparedStream fast = smoothStream(43, speed);
    for (bool rotation : {true, false}) {
      const std::vector<double> g =
          fusion::detail::firstRoundGates(fast, rotation, rotation ? sr : sp, 10.0);
      ASSERT_EQ(g.size(), fast.t.size());
      for (double v : g)
        EXPECT_EQ(v, 1.0) << "speed " << speed << (rotation ? " rotation" : " position");
    }
  }
  fusion::detail::PreparedStream s = smoothStream(41);
  // Gross outliers (5 cm = 50 sigma, 10 deg = 33 sigma): alone, a pair, the first and last
  // sample, the sample before the gap. (Milder ones, near the ~12-14 sigma the two criteria
  // imply, are left to the IRLS weights of the later rounds: FitOutliers.)
  std::size_t before_gap = 0;
  while (s.t[before_gap + 1] <= 5.0) ++before_gap;
  const std::vector<std::size_t> bad = {0, 40, 100, 101, before_gap, s.t.size() - 1};
  std::mt19937_64 rng(42);
  for (std::size_t k : bad) {
    s.p[k] += 0.05 * test::randomUnit(rng);
    s.q[k] = s.q[k] * dq::quatExp(Eigen::Vector3d(10.0 * kDeg * test::randomUnit(rng)));
  }
  for (bool rotation : {true, false}) {
    SCOPED_TRACE(rotation ? "rotation" : "position");
    const std::vector<double> g =
        fusion::detail::firstRoundGates(s, rotation, rotation ? sr : sp, 10.0);
    for (std::size_t k = 0; k < g.size(); ++k) {
      const bool is_bad = std::find(bad.begin(), bad.end(), k) != bad.end();
      EXPECT_EQ(g[k], is_bad ? 0.0 : 1.0) << "sample " << k << " at " << s.t[k] << " s";
    }
  }
}

}  // namespace
