// The post-fit sanity check (fusion/fit/fit_sanity.h): silent on clean recordings (synthetic with
// and without vibration, the real MoCap2GT walk-through), and a named contradiction for faults
// that pass every input check: an IMU from another recording, a wrong extrinsic, a gyro in deg/s,
// a diverged (non-finite) result, a trajectory far from its poses.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "dq/exp_log.h"
#include "fit_synthetic.h"
#include "fusion/fit/fit.h"
#include "fusion/fit/fit_sanity.h"
#include "fusion/io/input_error.h"

using namespace dqpose;

namespace {

/// 12 s of 30 Hz poses and a 200 Hz IMU (made once per seed; std::map keeps the references valid).
const test::fit::Recording& recording(unsigned seed) {
  static std::map<unsigned, test::fit::Recording> cache;
  auto it = cache.find(seed);
  if (it == cache.end()) {
    test::fit::RecordingSpec spec;
    spec.duration_s = 12.0;
    spec.pose_hz = 30.0;
    spec.seed = seed;
    it = cache.emplace(seed, test::fit::makeRecording(spec)).first;
  }
  return it->second;
}

std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const std::string& x : v) s += x + "\n";
  return s;
}

/// Fits in, prints and returns its contradictions.
std::vector<std::string> contradictionsOf(const fusion::FitInputs& in, const fusion::FitOptions& o,
                                          const char* what) {
  const fusion::FitResult fit = fusion::fitTrajectory(in, o);
  const std::vector<std::string> c = fusion::fitContradictions(in, fit);
  std::printf("[%s] %zu contradictions\n%s", what, c.size(), joined(c).c_str());
  return c;
}

bool mentions(const std::vector<std::string>& c, const std::string& word) {
  for (const std::string& x : c)
    if (x.find(word) != std::string::npos) return true;
  return false;
}

}  // namespace

TEST(FitSanity, CleanSyntheticFitsContradictNothing) {
  const test::fit::Recording& r = recording(7);
  EXPECT_TRUE(contradictionsOf(test::fit::fitInputs(r), test::fit::trueExtrinsicOptions(r), "clean")
                  .empty());
  const test::fit::Recording v = test::fit::makeRecording(test::fit::vibratingSpec(12.0, 3));
  EXPECT_TRUE(
      contradictionsOf(test::fit::fitInputs(v), test::fit::trueExtrinsicOptions(v), "vibrating")
          .empty());
  fusion::FitInputs poses_only = test::fit::fitInputs(r);
  poses_only.imu.reset();
  EXPECT_TRUE(contradictionsOf(poses_only, fusion::FitOptions{}, "poses only").empty());
}

TEST(FitSanity, ImuOfAnotherRecordingIsNamed) {
  const test::fit::Recording& a = recording(7);
  const test::fit::Recording& b = recording(11);
  fusion::FitInputs in = test::fit::fitInputs(a);
  in.imu = b.imu;
  in.imu->path = "other.csv";
  const std::vector<std::string> c =
      contradictionsOf(in, test::fit::trueExtrinsicOptions(a), "other recording's IMU");
  ASSERT_FALSE(c.empty());
  EXPECT_TRUE(mentions(c, "'other.csv'")) << joined(c);
}

TEST(FitSanity, WrongExtrinsicRotationIsNamed) {
  const test::fit::Recording& r = recording(7);
  fusion::FitOptions o = test::fit::trueExtrinsicOptions(r);
  o.marker_R_imu = o.marker_R_imu * dq::quatExp(Eigen::Vector3d(0.0, 0.0, M_PI / 2));  // 90 deg off
  const std::vector<std::string> c =
      contradictionsOf(test::fit::fitInputs(r), o, "extrinsic 90 deg off");
  ASSERT_FALSE(c.empty());
  EXPECT_TRUE(mentions(c, "gyro") || mentions(c, "accel")) << joined(c);
}

TEST(FitSanity, GyroInDegreesPerSecondIsNamed) {
  const test::fit::Recording& r = recording(7);
  fusion::FitInputs in = test::fit::fitInputs(r);
  for (Eigen::Vector3d& w : in.imu->gyro) w *= 180.0 / M_PI;
  const std::vector<std::string> c =
      contradictionsOf(in, test::fit::trueExtrinsicOptions(r), "gyro in deg/s");
  ASSERT_FALSE(c.empty());
  EXPECT_TRUE(mentions(c, "gyro")) << joined(c);
}

TEST(FitSanity, NonFiniteResultAndTrajectoryFarFromThePosesAreNamed) {
  const test::fit::Recording& r = recording(7);
  const fusion::FitInputs in = test::fit::fitInputs(r);
  fusion::FitResult fit = fusion::fitTrajectory(in, test::fit::trueExtrinsicOptions(r));
  ASSERT_TRUE(fusion::fitContradictions(in, fit).empty());
  // The same result judged against poses 100 m away: it lies outside their bounding box.
  fusion::FitInputs moved = in;
  for (Eigen::Vector3d& p : moved.streams[0].log.position) p += Eigen::Vector3d(100.0, 0.0, 0.0);
  const std::vector<std::string> far = fusion::fitContradictions(moved, fit);
  EXPECT_TRUE(mentions(far, "outside the bounding box")) << joined(far);
  EXPECT_THROW(fusion::requireConsistentFit(moved, fit), fusion::InputError);
  fit.gravity.x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(mentions(fusion::fitContradictions(in, fit), "not finite"));
  EXPECT_THROW(fusion::requireConsistentFit(in, fit), fusion::InputError);
}
