// IMU log reader: physically impossible samples (issue 12, defect 3, input side) are refused at
// their line: |gyro| beyond 500 rad/s or |accel| beyond 2000 m/s^2 in an axis; the bounds
// themselves and the largest real values pass (the reader's other checks: test_imu_log_io.cpp).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

#include "fusion/input_error_testing.h"
#include "fusion/io/pose_log.h"
#include "support/run_binary.h"

using namespace dqpose;

namespace {

using test::inputErrorMessage;
using ::testing::StartsWith;

TEST(ReadImuPhysical, TheBoundsPassAndBeyondThemIsRefusedAtItsLine) {
  const test::ScratchDir dir;
  const std::string ok =
      dir.write("ok.csv", "1,500,-500,0,2000,-2000,9.81\n2,-349,0,1e-300,0,0,-2000\n");
  const fusion::ImuLog log = fusion::readImuLog(ok);
  ASSERT_EQ(log.size(), 2u);
  EXPECT_EQ(log.gyro[0], Eigen::Vector3d(500, -500, 0));
  EXPECT_EQ(log.accel[1].z(), -2000.0);
  struct Case {
    const char* what;
    const char* content;
    std::string message;
  };
  const Case cases[] = {
      {"gyro 1000 rad/s", "1,0,0,0,0,0,9.81\n2,0,1000,0,0,0,9.81\n",
       ":2: column 3 (wy): 1000 rad/s is beyond what any gyro measures (at most 500 rad/s per "
       "axis"},
      {"gyro just beyond", "1,-500.001,0,0,0,0,9.81\n",
       ":1: column 2 (wx): -500.001 rad/s is beyond"},
      {"accel 3000 m/s^2", "1,0,0,0,0,0,9.81\n2,0,0,0,0,0,9.81\n3,0,0,0,0,-3000,9.81\n",
       ":3: column 6 (ay): -3000 m/s^2 is beyond what any IMU accelerometer measures (at most 2000 "
       "m/s^2"},
      {"gyro 1e100", "1,1e100,0,0,0,0,9.81\n", ":1: column 2 (wx): '1e100' is too large"},
      {"nan", "1,0,0,nan,0,0,9.81\n", ":1: column 4 (wz): not finite"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    const std::string path = dir.write("bad.csv", c.content);
    EXPECT_THAT(inputErrorMessage([&] { fusion::readImuLog(path); }), StartsWith(path + c.message));
  }
}

}  // namespace
