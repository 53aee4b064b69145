// Coarse time offset search (fusion/calib/time_offset_search.h): any offset and epoch, a lag
// larger than the overlap, sub-step accuracy, and each failure with its message.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>

#include "dq/exp_log.h"
#include "fusion/calib/rate_samples.h"
#include "fusion/calib/time_offset_search.h"
#include "fusion/calib_testing.h"

using namespace dqpose;

namespace {

using fusion::calib::gyroRates;
using fusion::calib::OffsetSearchResult;
using fusion::calib::OffsetSearchStatus;
using fusion::calib::poseBodyRates;
using fusion::calib::searchTimeOffset;
using test::calib::makeRecording;
using test::calib::Recording;
using test::calib::RecordingSpec;

OffsetSearchResult search(const Recording& r) {
  return searchTimeOffset(poseBodyRates(r.poses), gyroRates(r.imu));
}

/// The search's answer as t_imu - t_pose [s] (it works in seconds since each log's start).
double offsetFound(const Recording& r, const OffsetSearchResult& s) {
  return static_cast<double>(r.imu.t_ns.front() - r.poses.t_ns.front()) * 1e-9 + s.offset_s;
}

/// The truth minus the answer [s], computed in integer ns where the numbers are large.
double offsetError(const Recording& r, const OffsetSearchResult& s) {
  const std::int64_t start_diff = r.imu.t_ns.front() - r.poses.t_ns.front();
  return static_cast<double>(r.offset_ns - start_diff) * 1e-9 - s.offset_s;
}

TEST(CalibTimeOffset, SameClock) {
  RecordingSpec spec;
  const Recording r = makeRecording(spec);
  const OffsetSearchResult s = search(r);
  ASSERT_EQ(s.status, OffsetSearchStatus::kOk) << s.message;
  EXPECT_NEAR(offsetFound(r, s), 0.0, 3e-4);
  EXPECT_GT(s.correlation, 0.999);
  EXPECT_GT(s.peak_ratio, 1.15);
  EXPECT_NEAR(s.rate_ratio, 1.0, 0.01);
  EXPECT_NEAR(s.overlap_s, 30.0, 0.2);
}

TEST(CalibTimeOffset, AnyOffsetAndEpoch) {
  // A device clock near 0 against epoch nanoseconds, a sub-step offset, and +-7 s.
  for (const std::int64_t offset :
       {std::int64_t{-test::fit::kOrigin + 12'345'678'901}, std::int64_t{2'347'913},
        std::int64_t{-7'300'000'000}, std::int64_t{7'300'000'001},
        std::int64_t{1'034'771'506'637'179}}) {
    RecordingSpec spec;
    spec.offset_ns = offset;
    spec.imu_begin_s = 3.0;  // the IMU starts later and ends earlier: unaligned starts
    spec.imu_end_s = 26.0;
    const Recording r = makeRecording(spec);
    const OffsetSearchResult s = search(r);
    ASSERT_EQ(s.status, OffsetSearchStatus::kOk) << s.message;
    EXPECT_NEAR(offsetError(r, s), 0.0, 3e-4) << "offset " << offset;
    EXPECT_GT(s.correlation, 0.999);
  }
}

TEST(CalibTimeOffset, LagLargerThanTheOverlap) {
  // Poses over [0, 40] s of the motion, IMU over [28, 60]: after aligning the starts the lag is
  // 28 s, the overlap 12 s.
  RecordingSpec spec;
  spec.duration_s = 60.0;
  spec.pose_end_s = 40.0;
  spec.imu_begin_s = 28.0;
  spec.offset_ns = 55'555'555;
  const Recording r = makeRecording(spec);
  const OffsetSearchResult s = search(r);
  ASSERT_EQ(s.status, OffsetSearchStatus::kOk) << s.message;
  EXPECT_NEAR(offsetError(r, s), 0.0, 3e-4);
  EXPECT_NEAR(s.overlap_s, 12.0, 0.3);
}

TEST(CalibTimeOffset, OverlapBelowTheMinimumIsNotGuessed) {
  // Only 3 s of common motion (< min_overlap_s = 5): no lag may claim a match.
  RecordingSpec spec;
  spec.duration_s = 40.0;
  spec.pose_end_s = 20.0;
  spec.imu_begin_s = 17.0;
  const Recording r = makeRecording(spec);
  const OffsetSearchResult s = search(r);
  EXPECT_NE(s.status, OffsetSearchStatus::kOk)
      << "offset " << offsetFound(r, s) << " correlation " << s.correlation;
  EXPECT_NE(s.message.find("5.000 s of overlap"), std::string::npos) << s.message;
}

TEST(CalibTimeOffset, SubStepAccuracyWithNoise) {
  // 1 mm / 2 mrad poses at 100 Hz, a noisy 200 Hz gyro: the parabolic peak lands within a
  // tenth of the 5 ms step.
  RecordingSpec spec;
  spec.rot_sigma = 2e-3;
  spec.pos_sigma = 1e-3;
  spec.gyro_sigma = 0.02;
  spec.offset_ns = 1'234'567;
  const Recording r = makeRecording(spec);
  const OffsetSearchResult s = search(r);
  ASSERT_EQ(s.status, OffsetSearchStatus::kOk) << s.message;
  EXPECT_NEAR(offsetError(r, s), 0.0, 5e-4);
  EXPECT_GT(s.correlation, 0.98);
}

TEST(CalibTimeOffset, DegreesPerSecondShowInTheRateRatio) {
  RecordingSpec spec;
  Recording r = makeRecording(spec);
  for (Eigen::Vector3d& w : r.imu.gyro) w *= 180.0 / M_PI;
  const OffsetSearchResult s = search(r);
  ASSERT_EQ(s.status, OffsetSearchStatus::kOk)
      << s.message;  // the correlation does not care about scale
  EXPECT_NEAR(s.rate_ratio, 57.2958, 0.6);
  EXPECT_NEAR(offsetFound(r, s), 0.0, 3e-4);
}

TEST(CalibTimeOffset, NoRotationIsDegenerate) {
  RecordingSpec spec;
  spec.rot_step = 0.0;  // pure translation
  const Recording r = makeRecording(spec);
  const OffsetSearchResult s = search(r);
  EXPECT_EQ(s.status, OffsetSearchStatus::kNoRotation);
  EXPECT_NE(s.message.find("no rotation (degenerate motion)"), std::string::npos) << s.message;
  EXPECT_LT(s.pose_rate_std, 1e-9);
}

TEST(CalibTimeOffset, LogsShorterThanTheMinimumOverlap) {
  RecordingSpec spec;
  spec.duration_s = 4.0;
  const Recording r = makeRecording(spec);
  const OffsetSearchResult s = search(r);
  EXPECT_EQ(s.status, OffsetSearchStatus::kTooShort);
  EXPECT_NE(s.message.find("at least 5.000 s of overlap"), std::string::npos) << s.message;
}

TEST(CalibTimeOffset, DifferentRecordingsDoNotMatch) {
  // The IMU saw another motion (another seed): there is no offset at which the logs overlap.
  RecordingSpec spec;
  const Recording a = makeRecording(spec);
  spec.seed = 99;
  const Recording b = makeRecording(spec);
  const OffsetSearchResult s = searchTimeOffset(poseBodyRates(a.poses), gyroRates(b.imu));
  EXPECT_EQ(s.status, OffsetSearchStatus::kNoMatch)
      << "correlation " << s.correlation << " ratio " << s.peak_ratio;
  EXPECT_NE(s.message.find("do not overlap in time at any offset"), std::string::npos) << s.message;
}

TEST(CalibTimeOffset, PeriodicMotionIsAmbiguous) {
  // A closed loop of control points repeated every 2.5 s: every period matches equally well.
  const int per = 25, cycles = 12;
  const double knot_dt = 0.1;
  std::vector<Eigen::Quaterniond> q;
  std::vector<Eigen::Vector3d> p;
  for (int i = 0; i < per * cycles + 3; ++i) {
    const double a = 2.0 * M_PI * (i % per) / per;
    q.push_back(dq::quatExp(
        Eigen::Vector3d(0.6 * std::sin(a), 0.4 * std::sin(2 * a + 1.0), 0.5 * std::cos(a))));
    p.push_back(Eigen::Vector3d(0.2 * std::cos(a), 0.1 * std::sin(a), 0.05 * std::sin(2 * a)));
  }
  test::fit::Truth truth;
  truth.spline = dq::PoseSpline<double>(
      dq::KnotVector::uniform(4, 0.0, knot_dt, static_cast<int>(q.size())), q, p);
  truth.duration = per * cycles * knot_dt;
  test::fit::setExtrinsic(&truth);
  RecordingSpec spec;
  spec.duration_s = truth.duration;
  spec.offset_ns = 400'000'000;
  const Recording r = makeRecording(spec, truth);
  const OffsetSearchResult s = search(r);
  EXPECT_EQ(s.status, OffsetSearchStatus::kAmbiguous) << "ratio " << s.peak_ratio;
  EXPECT_LT(s.peak_ratio, 1.05);
  EXPECT_NEAR(std::remainder(std::abs(s.offset_s - s.second_offset_s), 2.5), 0.0, 0.02);
  EXPECT_NE(s.message.find("the time offset is ambiguous"), std::string::npos) << s.message;
  EXPECT_NE(s.message.find("motion repeats itself"), std::string::npos) << s.message;
}

}  // namespace
