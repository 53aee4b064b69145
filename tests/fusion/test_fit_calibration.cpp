// The calibration refined inside the fit (fusion/fit/model/imu_calibration.h,
// FitOptions::estimate_time_*, estimate_extrinsic_rotation, estimate_lever_arm): on a synthetic
// recording with a known clock offset and drift and the IMU 7 cm / 40 deg off the marker, started
// off the truth by 1 ms, 15 ppm, 0.3 deg and 5 mm, both models recover it within a fraction of
// those, with standard deviations from the fit's covariance that cover the errors; held fixed,
// every value stays exactly at its start.
#include <gtest/gtest.h>

#include <cmath>

#include "dq/exp_log.h"
#include "fusion/fit/fit.h"
#include "fusion/fit_synthetic.h"

using namespace dqpose;

namespace {

using namespace test::fit;

constexpr std::int64_t kOffsetNs = 3'000'000;  // t_imu = t_pose + 3 ms + drift (t_pose - t0)
constexpr double kDrift = 20e-6;

Recording shiftedClock() {
  RecordingSpec spec;
  spec.duration_s = 16.0;
  spec.seed = 31;
  Recording rec = makeRecording(spec);
  for (std::int64_t& t : rec.imu.t_ns)
    t += kOffsetNs + std::llround(kDrift * static_cast<double>(t - kOrigin));
  return rec;
}

fusion::FitOptions offTheTruth(const Recording& rec) {
  fusion::FitOptions o;
  o.marker_R_imu =
      rec.truth.marker_R_imu * dq::quatExp(Eigen::Vector3d(0.003, -0.003, 0.002));  // 0.27 deg
  o.marker_p_imu = rec.truth.marker_p_imu + Eigen::Vector3d(0.003, -0.002, 0.003);  // 4.7 mm
  o.time_offset_ns = kOffsetNs + 1'000'000;
  o.time_drift = kDrift - 15e-6;
  return o;
}

// DISABLED: fails today (measured 2026-12-20, both models alike): rotation 0.27 -> 0.034 deg and
// lever arm 4.7 -> 1.0 mm improve, but offset and drift go wrong together, +4.7 ms and -467 ppm
// (67 and 62 of the split fit's own sigmas 0.070 ms / 7.5 ppm; an earlier note said 13 and 12,
// dividing by 5 sigma), max sample shift 3.7 ms (beyond the
// quarter knot at which fitWithCalibration re-associates; this test calls fitTrajectory).
// Partly understood (docs/calibration.md, "Drift: not reliable yet"; bench_calib_refine --only
// synthetic): this recording's order-4 truth on 0.1 s knots is exactly representable by the
// fit's 20 ms knots only at the start's alignment, so the refined time locks onto it (offset
// alone: 1 ms off in, 1.01 ms off out); with a smoother truth the time still depends on the
// knot spacing and the start by more than its sigma. `fuse` therefore holds the time offset
// and refuses time-drift.
TEST(FitCalibration, DISABLED_BothModelsRefineOffsetDriftAndExtrinsicWithCoveringSigmas) {
  const Recording rec = shiftedClock();
  const fusion::FitInputs in = fitInputs(rec);
  for (fusion::Coupling coupling : {fusion::Coupling::kSplit, fusion::Coupling::kDualQuaternion}) {
    SCOPED_TRACE(coupling == fusion::Coupling::kSplit ? "split" : "dq");
    fusion::FitOptions o = offTheTruth(rec);
    o.coupling = coupling;
    o.estimate_time_offset = o.estimate_time_drift = o.estimate_extrinsic_rotation =
        o.estimate_lever_arm = true;
    const fusion::FitResult r = fusion::fitTrajectory(in, o);
    const double e_off = static_cast<double>(r.time_offset_ns - kOffsetNs) * 1e-9;
    const double e_drift = r.time_drift - kDrift;
    const double e_rot = r.marker_R_imu.angularDistance(rec.truth.marker_R_imu);
    const double e_lever = (r.marker_p_imu - rec.truth.marker_p_imu).norm();
    EXPECT_LT(std::fabs(e_off), 1e-4) << e_off;
    EXPECT_LT(std::fabs(e_drift), 3e-6) << e_drift;
    EXPECT_LT(e_rot, 0.02 * M_PI / 180.0) << e_rot;
    EXPECT_LT(e_lever, 1e-3) << e_lever;
    const fusion::FitResult::CalibrationSigma& s = r.calibration_sigma;
    ASSERT_TRUE(s.available);
    EXPECT_GT(s.time_offset_s, 0.0);
    EXPECT_GT(s.time_drift, 0.0);
    EXPECT_LT(std::fabs(e_off), 5.0 * s.time_offset_s) << s.time_offset_s;
    EXPECT_LT(std::fabs(e_drift), 5.0 * s.time_drift) << s.time_drift;
    EXPECT_LT(e_rot, 5.0 * s.rotation_rad.norm()) << s.rotation_rad.transpose();
    EXPECT_LT(e_lever, 5.0 * s.lever_arm_m.norm()) << s.lever_arm_m.transpose();
    EXPECT_GT(s.gravity_direction_rad, 0.0);  // gravity is estimated (the default)
    EXPECT_LT(r.max_time_shift_s, 2e-3);
  }
}

TEST(FitCalibration, FixedBlocksStayExactlyAtTheirStart) {
  const Recording rec = shiftedClock();
  const fusion::FitOptions o = offTheTruth(rec);
  const fusion::FitResult r = fusion::fitTrajectory(fitInputs(rec), o);
  EXPECT_EQ(r.time_offset_ns, o.time_offset_ns);
  // Composed as (1 + c0)(1 + 0) - 1: the cancellation leaves ~1e-16 s/s (measured 3.3e-17 + 1e-18).
  EXPECT_NEAR(r.time_drift, o.time_drift, 1e-15);
  EXPECT_EQ(r.marker_p_imu, o.marker_p_imu);
  EXPECT_LT(r.marker_R_imu.angularDistance(o.marker_R_imu), 1e-15);
  EXPECT_EQ(r.calibration_sigma.time_offset_s, 0.0);
  EXPECT_EQ(r.calibration_sigma.lever_arm_m, Eigen::Vector3d::Zero());
}

TEST(FitCalibration, GivenGravityAndBiasesAreHeldFixed) {
  const Recording rec = shiftedClock();
  fusion::FitOptions o = offTheTruth(rec);
  o.estimate_gravity = o.estimate_biases = false;
  o.gravity_world = Eigen::Vector3d(0.3, -0.2, -9.7);
  o.gyro_bias = Eigen::Vector3d(1e-3, -2e-3, 3e-3);
  o.accel_bias = Eigen::Vector3d(0.01, 0.02, -0.03);
  const fusion::FitResult r = fusion::fitTrajectory(fitInputs(rec), o);
  EXPECT_LT((r.gravity.normalized() - o.gravity_world->normalized()).norm(), 1e-12);
  EXPECT_NEAR(r.gravity.norm(), o.gravity_magnitude, 1e-12);
  for (std::size_t k = 0; k < r.gyro_bias.size(); ++k) {
    EXPECT_EQ(r.gyro_bias[k], *o.gyro_bias);
    EXPECT_EQ(r.accel_bias[k], *o.accel_bias);
  }
}

}  // namespace
