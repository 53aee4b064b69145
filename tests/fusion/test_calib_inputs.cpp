// What the initializer does to its inputs before estimating: the rate samples
// (fusion/calib/rate_samples.h), unit detection (sensor_units.h) and the gross pose outliers
// (pose_outliers.h).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "dq/exp_log.h"
#include "fusion/calib/pose_outliers.h"
#include "fusion/calib/rate_samples.h"
#include "fusion/calib/sensor_units.h"
#include "fusion/calib_testing.h"

using namespace dqpose;

namespace {

using namespace fusion::calib;

fusion::PoseLog constantRate(const Eigen::Vector3d& w_body, std::size_t n, std::int64_t dt_ns) {
  fusion::PoseLog log;
  log.path = "spin.tum";
  const Eigen::Quaterniond q0 = dq::quatExp(Eigen::Vector3d(0.4, -1.0, 2.5));
  for (std::size_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * static_cast<double>(dt_ns) * 1e-9;
    log.t_ns.push_back(test::fit::kOrigin + static_cast<std::int64_t>(k) * dt_ns);
    log.rotation.push_back(q0 * dq::quatExp(Eigen::Vector3d(w_body * t)));
    log.position.push_back(Eigen::Vector3d(0.1 * t, 0.0, 1.0));
    log.line.push_back(0);
  }
  return log;
}

TEST(CalibRateSamples, ConstantBodyRateIsExactAtEveryMidpoint) {
  for (const Eigen::Vector3d& w :
       {Eigen::Vector3d::Zero().eval(), Eigen::Vector3d(1e-8, 0.0, -1e-8),
        Eigen::Vector3d(0.3, -2.0, 5.0), Eigen::Vector3d(0.0, 0.0, 0.99 * M_PI / 0.01)}) {
    fusion::PoseLog log = constantRate(w, 50, 10'000'000);
    for (std::size_t k = 1; k < log.size(); k += 3)
      log.rotation[k].coeffs() *= -1.0;  // antipodal rows
    const RateSamples r = poseBodyRates(log);
    ASSERT_EQ(r.t_s.size(), 49u);
    for (std::size_t k = 0; k < r.t_s.size(); ++k) {
      EXPECT_NEAR(r.t_s[k], 0.005 + 0.01 * static_cast<double>(k), 1e-12);
      EXPECT_LT((r.omega[k] - w).norm(), 1e-9 * (1.0 + w.norm())) << k << " " << w.transpose();
    }
  }
  EXPECT_TRUE(poseBodyRates(constantRate(Eigen::Vector3d::Ones(), 1, 1)).t_s.empty());
}

TEST(CalibRateSamples, GyroSamplesOnTheirOwnClock) {
  fusion::ImuLog imu;
  imu.t_ns = {1'034'777'188'403'999, 1'034'777'190'379'999, 1'034'777'192'354'000};
  imu.gyro = {Eigen::Vector3d(1, 2, 3), Eigen::Vector3d(4, 5, 6), Eigen::Vector3d(7, 8, 9)};
  imu.accel.assign(3, Eigen::Vector3d::Zero());
  const RateSamples r = gyroRates(imu);
  ASSERT_EQ(r.t_s.size(), 3u);
  EXPECT_EQ(r.t_s[0], 0.0);
  EXPECT_DOUBLE_EQ(r.t_s[1], 0.001976);
  EXPECT_DOUBLE_EQ(r.t_s[2], 0.003950001);
  EXPECT_EQ(r.omega, imu.gyro);
}

TEST(CalibSensorUnits, GyroRatioClasses) {
  EXPECT_EQ(classifyGyroRatio(1.0), GyroUnit::kRadPerSecond);
  EXPECT_EQ(classifyGyroRatio(0.75), GyroUnit::kRadPerSecond);
  EXPECT_EQ(classifyGyroRatio(1.25), GyroUnit::kRadPerSecond);
  EXPECT_EQ(classifyGyroRatio(std::nextafter(1.25, 2.0)), GyroUnit::kUnknown);
  EXPECT_EQ(classifyGyroRatio(57.2958), GyroUnit::kDegPerSecond);
  EXPECT_EQ(classifyGyroRatio(45.0), GyroUnit::kDegPerSecond);
  EXPECT_EQ(classifyGyroRatio(3.0), GyroUnit::kUnknown);
  EXPECT_EQ(classifyGyroRatio(0.0), GyroUnit::kUnknown);
  EXPECT_EQ(classifyGyroRatio(1000.0), GyroUnit::kUnknown);
}

TEST(CalibSensorUnits, AccelerometerMedianAndClasses) {
  fusion::ImuLog imu;
  for (double a : {9.7, 9.8, 30.0, 9.9, 0.0}) {
    imu.t_ns.push_back(static_cast<std::int64_t>(imu.t_ns.size()));
    imu.gyro.push_back(Eigen::Vector3d::Zero());
    imu.accel.push_back(Eigen::Vector3d(0.0, a * 0.6, -a * 0.8));
  }
  EXPECT_NEAR(medianAccelNorm(imu), 9.8, 1e-12);  // a spike and a dead sample do not move it
  EXPECT_EQ(medianAccelNorm(fusion::ImuLog{}), 0.0);
  EXPECT_EQ(classifyAccelNorm(9.8, 9.81), AccelUnit::kMetresPerSecond2);
  EXPECT_EQ(classifyAccelNorm(1.0, 9.81), AccelUnit::kG);
  EXPECT_EQ(classifyAccelNorm(4.0, 9.81), AccelUnit::kUnknown);
  EXPECT_EQ(classifyAccelNorm(0.0, 9.81), AccelUnit::kUnknown);
  EXPECT_EQ(classifyAccelNorm(981.0, 9.81), AccelUnit::kUnknown);
  const fusion::ImuLog s = scaledImu(imu, 2.0, 0.5);
  EXPECT_EQ(s.gyro[0], Eigen::Vector3d::Zero());
  EXPECT_EQ(s.accel[1], 0.5 * imu.accel[1]);
  EXPECT_EQ(s.t_ns, imu.t_ns);
}

TEST(CalibPoseOutliers, GrossOutliersGoAndNothingElse) {
  test::calib::RecordingSpec spec;
  spec.rot_sigma = 1e-3;
  spec.pos_sigma = 1e-3;
  test::calib::Recording r = test::calib::makeRecording(spec);
  for (std::size_t k = 0; k < r.poses.size(); k += 2)
    r.poses.rotation[k].coeffs() *= -1.0;  // antipodal rows
  const std::vector<char> none = grossPoseOutliers(r.poses);
  EXPECT_EQ(std::count(none.begin(), none.end(), 1), 0);
  EXPECT_EQ(withoutRows(r.poses, none).t_ns, r.poses.t_ns);
  std::mt19937 rng(2);
  std::uniform_int_distribution<std::size_t> pick(3, r.poses.size() - 4);
  std::vector<std::int64_t> bad;
  for (int i = 0; i < 15; ++i) {
    const std::size_t k = pick(rng);
    if (i % 2 == 0) {
      r.poses.position[k] += Eigen::Vector3d(0.03, -0.04, 0.0);
    } else {
      r.poses.rotation[k] = r.poses.rotation[k] * dq::quatExp(Eigen::Vector3d(0.0, 0.09, 0.0));
    }
    bad.push_back(r.poses.t_ns[k]);
  }
  std::sort(bad.begin(), bad.end());
  bad.erase(std::unique(bad.begin(), bad.end()), bad.end());
  const std::vector<char> out = grossPoseOutliers(r.poses);
  EXPECT_EQ(static_cast<std::size_t>(std::count(out.begin(), out.end(), 1)), bad.size());
  const fusion::PoseLog kept = withoutRows(r.poses, out);
  for (std::int64_t t : bad) EXPECT_EQ(std::count(kept.t_ns.begin(), kept.t_ns.end(), t), 0) << t;
  EXPECT_EQ(kept.size() + bad.size(), r.poses.size());
  EXPECT_EQ(kept.path, r.poses.path);
}

}  // namespace
