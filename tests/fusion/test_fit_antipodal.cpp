// The antipodal-minimum case of the original study: a body spinning ~3 turns in 6 s, measured
// at 30 Hz with the quaternion sign flipping between rows (canonical w >= 0 as many trackers
// write it, q / -q alternating, random signs; also in an orientation stream). The fit must take
// the short path between rows: no 360-degree spin (its max angular rate is bounded by the
// truth's), the same curve whatever the signs, and the truth to within the noise, with and
// without IMU.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "dq/exp_log.h"
#include "fusion/fit/fit.h"
#include "fusion/fit_synthetic.h"
#include "support/quat_testing.h"

using namespace dqpose;

namespace {

using test::fit::Truth;

/// R(t) ~ exp(3 rad/s * t * axis) with a wobble, through w = 0 several times; smooth position.
Truth spinTruth() {
  const double dt = 0.05, duration = 6.0;
  const int n = static_cast<int>(std::lround(duration / dt)) + 3;
  const dq::KnotVector kv = dq::KnotVector::uniform(4, 0.0, dt, n);
  std::vector<Eigen::Quaterniond> q;
  std::vector<Eigen::Vector3d> p;
  const Eigen::Vector3d axis = Eigen::Vector3d(0.2, 0.3, 1.0).normalized();
  for (int i = 0; i < n; ++i) {
    const double t = (i - 1.0) * dt;
    q.push_back(
        (dq::quatExp(Eigen::Vector3d(3.0 * t * axis)) *
         dq::quatExp(Eigen::Vector3d(0.3 * std::sin(1.7 * t), 0.2 * std::cos(2.3 * t), 0.0)))
            .normalized());
    p.emplace_back(0.5 * std::sin(0.8 * t), 0.3 * std::cos(1.1 * t), 1.0 + 0.1 * t);
  }
  Truth truth;
  truth.spline = dq::PoseSpline<double>(kv, q, p);
  truth.duration = duration;
  return truth;
}

enum class Signs { kContinuous, kPositiveW, kAlternating, kRandom };

fusion::PoseLog withSigns(fusion::PoseLog log, Signs s, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::bernoulli_distribution coin(0.5);
  // Continuous signs first (as the truth gives them), then the requested pattern.
  for (std::size_t k = 1; k < log.size(); ++k)
    if (log.rotation[k].coeffs().dot(log.rotation[k - 1].coeffs()) < 0)
      log.rotation[k] = dq::negated(log.rotation[k]);
  for (std::size_t k = 0; k < log.size(); ++k) {
    Eigen::Quaterniond& q = log.rotation[k];
    switch (s) {
      case Signs::kContinuous:
        break;
      case Signs::kPositiveW:
        q = dq::positiveW(q);
        break;
      case Signs::kAlternating:
        if (k % 2 == 1) q = dq::negated(q);
        break;
      case Signs::kRandom:
        if (coin(rng)) q = dq::negated(q);
        break;
    }
  }
  return log;
}

int signFlips(const fusion::PoseLog& log) {
  int n = 0;
  for (std::size_t k = 1; k < log.size(); ++k)
    n += log.rotation[k].coeffs().dot(log.rotation[k - 1].coeffs()) < 0;
  return n;
}

double maxAngularRate(const fusion::Trajectory& traj, const std::vector<double>& times) {
  double m = 0;
  for (double t : times) m = std::max(m, traj.evaluate(t, 1).angular_velocity.norm());
  return m;
}

double maxAngularRate(const Truth& truth, const std::vector<double>& times) {
  double m = 0;
  for (double t : times) m = std::max(m, truth.spline.evaluate(t, 1).angular_velocity.norm());
  return m;
}

void checkShortPath(bool with_imu) {
  const Truth truth = spinTruth();
  const std::vector<std::int64_t> pose_t = test::fit::grid(33'333'333, 6'000'000'000);  // 30 Hz
  const fusion::PoseLog clean = test::fit::samplePoses(truth, pose_t, 1e-3, 1e-3, 11);
  const std::vector<double> times = test::fit::linspace(0.0, test::fit::sec(pose_t.back()), 3001);
  const double truth_rate = maxAngularRate(truth, times);
  // Consecutive rows are ~0.1 rad apart: w crosses zero several times in 3 turns.
  ASSERT_GT(truth_rate, 2.9);
  fusion::FitOptions o;
  o.num_threads = 1;
  if (with_imu) o.knot_dt_s = 0.02;
  fusion::FitInputs base;
  if (with_imu)
    base.imu =
        test::fit::sampleImu(truth, test::fit::grid(5'000'000, 6'000'000'000), 2e-3, 2e-2, 12);
  std::vector<std::string> reference;
  for (Signs s : {Signs::kContinuous, Signs::kPositiveW, Signs::kAlternating, Signs::kRandom}) {
    SCOPED_TRACE(static_cast<int>(s));
    fusion::FitInputs in = base;
    fusion::PoseStream ps;
    ps.log = withSigns(clean, s, 13);
    if (s != Signs::kContinuous) {
      // w >= 0 flips once per turn (3 turns); the others on most rows.
      EXPECT_GE(signFlips(ps.log), s == Signs::kPositiveW ? 2 : 50);
    }
    in.streams.push_back(ps);
    if (s == Signs::kAlternating) {
      // The study's second rotation stream ("IMU poses"), flipped the other way round.
      fusion::PoseStream os;
      os.log = withSigns(
          test::fit::samplePoses(truth, test::fit::grid(20'000'000, 6'000'000'000), 2e-3, 0.0, 14),
          Signs::kAlternating, 0);
      os.log.rotation[0] = dq::negated(os.log.rotation[0]);
      os.rotation_only = true;
      in.streams.push_back(os);
    }
    const fusion::FitResult r = fusion::fitTrajectory(in, o);
    const double rate = maxAngularRate(*r.trajectory, times);
    const test::fit::TrajectoryError e = test::fit::compare(
        truth, [&](double t) { return r.trajectory->evaluate(t, 0); }, times);
    std::printf(
        "[%s signs %d] max rate %.4g (truth %.4g) rad/s, rot err max %.3g rms %.3g rad, pos max "
        "%.3g m\n",
        with_imu ? "imu" : "no imu", static_cast<int>(s), rate, truth_rate, e.max_rot, e.rms_rot,
        e.max_pos);
    // No spin: a 2 pi detour between two 33 ms rows would need ~190 rad/s.
    EXPECT_LT(rate, 1.1 * truth_rate);
    EXPECT_LT(e.max_rot, 0.01);  // 10 x the 1 mrad noise
    EXPECT_LT(e.rms_rot, 2e-3);
    EXPECT_LT(e.max_pos, 0.01);
    // The sign pattern of the input never changes the curve (same rows up to sign).
    const fusion::PoseLog out = fusion::sampleTrajectory(r, pose_t);
    if (s == Signs::kContinuous || s == Signs::kPositiveW || s == Signs::kRandom) {
      reference.push_back(fusion::formatTum(out));
      if (reference.size() > 1) {
        EXPECT_EQ(reference.back(), reference.front());
      }
    }
  }
}

TEST(FitAntipodal, SignFlipsTakeTheShortPathWithoutImu) { checkShortPath(false); }
TEST(FitAntipodal, SignFlipsTakeTheShortPathWithImu) { checkShortPath(true); }

}  // namespace
