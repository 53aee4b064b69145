// The fit-level observability check of fitWithCalibration (fusion/calib/fuse_calibration.h): a
// parameter the fit refines but the motion does not excite is held at its prior, reported
// unobservable (Calibration::observable, the YAML's `observable:`) and warned about, instead of
// coming back as noise. Here the calibration is handed to the fit as if the initializer had found
// everything observable, so the fit's own check is the one that must catch it.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "dq/exp_log.h"
#include "fusion/calib/fuse_calibration.h"
#include "fusion/calib_testing.h"

using namespace dqpose;

namespace {

using fusion::calib::FuseCalibration;
using ::testing::HasSubstr;

/// A FuseCalibration as prepareFuseCalibration leaves it after an initializer that found the
/// time offset, extrinsic and gravity observable, its values the truth off by a small amount.
struct Prepared {
  FuseCalibration fc;
  fusion::FitOptions options;
};

Prepared prepared(const test::calib::Recording& rec) {
  Prepared p;
  fusion::calib::Calibration& c = p.fc.calibration;
  p.fc.has_imu = true;
  c.time_offset_ns = rec.offset_ns;
  c.marker_R_imu = rec.truth.marker_R_imu * dq::quatExp(Eigen::Vector3d(0.002, -0.001, 0.002));
  c.marker_p_imu = rec.truth.marker_p_imu + Eigen::Vector3d(0.002, -0.001, 0.003);
  c.gravity_world = rec.truth.gravity;
  c.estimated.time_offset = c.estimated.extrinsic_rotation = c.estimated.lever_arm =
      c.estimated.gravity = true;
  c.observable = c.estimated;
  fusion::FitOptions& o = p.options;
  o.time_offset_ns = c.time_offset_ns;
  o.marker_R_imu = c.marker_R_imu;
  o.marker_p_imu = c.marker_p_imu;
  o.gravity_world = c.gravity_world;
  o.estimate_extrinsic_rotation = o.estimate_lever_arm = true;
  o.estimate_gravity = true;
  return p;
}

fusion::FitInputs inputs(const test::calib::Recording& rec) {
  fusion::FitInputs in;
  in.streams.push_back({rec.poses});
  in.imu = rec.imu;
  return in;
}

TEST(FitCalibrationObservability, YawOnlyMotionKeepsTheLeverArmAtItsPrior) {
  // Rotation about the world z axis only (calib_testing.h yawOnlyTruth): the accelerometer's
  // lever-arm terms alpha x l + w x (w x l) do not see l along the turn axis (the IMU's frame
  // turned by the extrinsic), so the lever arm is not determined by the fit.
  const test::calib::RecordingSpec spec = test::calib::noisySpec(8.0);
  const test::calib::Recording rec =
      test::calib::makeRecording(spec, test::calib::yawOnlyTruth(spec, 163));
  Prepared p = prepared(rec);
  const fusion::FitResult r = fusion::calib::fitWithCalibration(inputs(rec), p.options, &p.fc);
  const fusion::calib::Calibration& c = p.fc.calibration;
  for (const std::string& w : r.warnings) std::printf("[yaw only] %s\n", w.c_str());
  EXPECT_FALSE(c.observable.lever_arm);
  EXPECT_EQ(c.marker_p_imu, p.options.marker_p_imu);  // the prior, bit for bit
  EXPECT_FALSE(c.std_dev.translation_m.has_value());
  bool warned = false;
  for (const std::string& w : r.warnings)
    warned = warned || w.find("lever arm not observable in the fit") != std::string::npos;
  EXPECT_TRUE(warned) << ::testing::PrintToString(r.warnings);
  EXPECT_FALSE(fusion::calib::imuModelObservable(c));
}

TEST(FitCalibrationObservability, RichMotionKeepsEverythingObservable) {
  // The control: the same check on the default random 3-D motion flags nothing.
  const test::calib::Recording rec = test::calib::makeRecording(test::calib::noisySpec(12.0));
  Prepared p = prepared(rec);
  const fusion::FitResult r = fusion::calib::fitWithCalibration(inputs(rec), p.options, &p.fc);
  const fusion::calib::Calibration& c = p.fc.calibration;
  EXPECT_TRUE(c.observable.lever_arm && c.observable.extrinsic_rotation && c.observable.gravity);
  for (const std::string& w : r.warnings)
    EXPECT_THAT(w, ::testing::Not(HasSubstr("not observable")));
  ASSERT_TRUE(c.std_dev.translation_m.has_value());
  EXPECT_LT((c.marker_p_imu - rec.truth.marker_p_imu).norm(),
            4.0 * c.std_dev.translation_m->norm() + 1e-4);
}

}  // namespace
