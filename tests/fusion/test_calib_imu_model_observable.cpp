// fusion::calib::imuModelObservable: false exactly when an estimated extrinsic rotation, lever arm
// or gravity was found unobservable (the post-fit sanity check then skips its IMU checks).
#include <gtest/gtest.h>

#include "fusion/calib/fuse_calibration.h"

using namespace dqpose;

namespace {

using fusion::calib::Calibration;
using fusion::calib::imuModelObservable;

TEST(ImuModelObservable, NothingEstimatedOrEverythingObservable) {
  Calibration c;
  EXPECT_TRUE(imuModelObservable(c));
  c.estimated.extrinsic_rotation = c.estimated.lever_arm = c.estimated.gravity = true;
  c.observable.extrinsic_rotation = c.observable.lever_arm = c.observable.gravity = true;
  EXPECT_TRUE(imuModelObservable(c));
}

TEST(ImuModelObservable, EachEstimatedButUnobservablePartTurnsItOff) {
  for (int part = 0; part < 3; ++part) {
    Calibration c;
    c.estimated.extrinsic_rotation = c.estimated.lever_arm = c.estimated.gravity = true;
    c.observable.extrinsic_rotation = part != 0;
    c.observable.lever_arm = part != 1;
    c.observable.gravity = part != 2;
    EXPECT_FALSE(imuModelObservable(c)) << "part " << part;
  }
}

TEST(ImuModelObservable, UnobservableButNotEstimatedDoesNotCount) {
  Calibration c;  // given values: the motion's excitation does not matter
  c.observable.extrinsic_rotation = c.observable.lever_arm = c.observable.gravity = false;
  EXPECT_TRUE(imuModelObservable(c));
  c.estimated.time_offset = true;  // the time offset is not part of the IMU model checks
  c.observable.time_offset = false;
  EXPECT_TRUE(imuModelObservable(c));
}

}  // namespace
