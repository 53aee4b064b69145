// IMU log reader: the real MoCap2GT file, the EuRoC imu0 layout, strict validation.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "fusion/input_error_testing.h"
#include "fusion/io/pose_log.h"
#include "support/run_binary.h"
#include "support/test_paths.h"

using namespace dqpose;

namespace {

using fusion::ImuLog;
using fusion::InputError;

const std::string kData = test::testDataDir();

using test::inputErrorMessage;

TEST(ReadImu, RealMocap2gtFile) {
  // `t_ns, wx, wy, wz, ax, ay, az` with ", " separators and no header.
  const ImuLog log = fusion::readImuLog(kData + "/mocap2gt/real/imu_data.txt");
  ASSERT_EQ(log.size(), 32925u);
  EXPECT_EQ(log.t_ns[0], 1034777188403999);
  EXPECT_EQ(log.t_ns[1], 1034777190379999);
  EXPECT_EQ(log.gyro[0], Eigen::Vector3d(-0.00247252, 0.00388727, -0.00412735));
  EXPECT_EQ(log.accel[0], Eigen::Vector3d(-0.0410465, -9.77941, -0.133548));
  EXPECT_EQ(log.line.front(), 1);
  EXPECT_EQ(log.line.back(), 32925);
  for (std::size_t i = 1; i < log.size(); ++i) {
    ASSERT_GT(log.t_ns[i], log.t_ns[i - 1]);
    ASSERT_TRUE(log.gyro[i].allFinite() && log.accel[i].allFinite());
  }
  // At rest the accelerometer reads about +g (specific force), as the file's first rows do.
  EXPECT_NEAR(log.accel[0].norm(), 9.78, 0.01);
}

TEST(ReadImu, EurocHeaderAndCrlf) {
  const ImuLog log = fusion::readImuLog(kData + "/io/euroc_imu.csv");
  ASSERT_EQ(log.size(), 4u);
  EXPECT_EQ(log.t_ns, (std::vector<std::int64_t>{1403636579758555392, 1403636579763555584,
                                                 1403636579768555520, 1403636579773555456}));
  EXPECT_EQ(log.line, (std::vector<int>{2, 3, 4, 5}));
  EXPECT_EQ(log.gyro[0], Eigen::Vector3d(-0.0991347, 0.1473058, 0.0272271));
  EXPECT_EQ(log.accel[0], Eigen::Vector3d(8.1476917, -0.3759216, -2.4026292));
  EXPECT_EQ(log.accel[3].y(), -0.0759216);
}

TEST(ReadImu, BlanksAroundCommasAndComments) {
  const test::ScratchDir dir;
  const std::string path = dir.write("imu.csv",
                                     "# made by hand\n"
                                     "\n"
                                     "  -5 ,1,2,3 , 4,5,6\n"
                                     "10,\t-1e-3, 0, 0, 0, 0, 9.81\n");
  const ImuLog log = fusion::readImuLog(path);
  ASSERT_EQ(log.size(), 2u);
  EXPECT_EQ(log.t_ns, (std::vector<std::int64_t>{-5, 10}));
  EXPECT_EQ(log.line, (std::vector<int>{3, 4}));
  EXPECT_EQ(log.gyro[0], Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(log.accel[0], Eigen::Vector3d(4, 5, 6));
  EXPECT_EQ(log.gyro[1], Eigen::Vector3d(-1e-3, 0, 0));
}

TEST(ReadImu, RefusesBadInputWithFileLineAndReason) {
  const struct {
    const char* what;
    const char* content;
    const char* message;
  } cases[] = {
      {"6 columns", "1,0,0,0,0,0\n",
       ":1: expected 7 comma-separated columns (t[ns], wx, wy, wz, ax, ay, az), found 6"},
      {"8 columns", "#h\n1,0,0,0,0,0,0\n2,0,0,0,0,0,0,0\n",
       ":3: expected 7 comma-separated columns (t[ns], wx, wy, wz, ax, ay, az), found 8"},
      {"blank separated", "1 0 0 0 0 0 0\n",
       ":1: expected 7 comma-separated columns (t[ns], wx, wy, wz, ax, ay, az), found 1"},
      {"header without #", "timestamp,wx,wy,wz,ax,ay,az\n1,0,0,0,0,0,0\n",
       ":1: column 1 (t[ns]): not a number: 'timestamp' (IMU timestamps are integer nanoseconds)"},
      {"non-numeric", "1,0,0,x,0,0,0\n", ":1: column 4 (wz): not a number: 'x'"},
      {"nan", "1,0,0,0,NaN,0,0\n", ":1: column 5 (ax): not finite: 'NaN'"},
      {"inf", "1,0,0,0,0,0,inf\n", ":1: column 7 (az): not finite: 'inf'"},
      {"empty field", "1,0,0,0,0,,0\n", ":1: column 6 (ay): empty"},
      {"seconds timestamp", "1.5,0,0,0,0,0,0\n",
       ":1: column 1 (t[ns]): not an integer: '1.5' (IMU timestamps are integer nanoseconds)"},
      {"duplicate", "7,0,0,0,0,0,0\n7,1,1,1,1,1,1\n",
       ":2: duplicate timestamp 7 ns (same as line 1)"},
      {"decreasing", "8,0,0,0,0,0,0\n\n7,0,0,0,0,0,0\n",
       ":3: timestamp 7 ns is before line 1's 8 ns (timestamps must increase)"},
      {"huge gyro", "1,0,1e200,0,0,0,0\n",
       ":1: column 3 (wy): '1e200' is too large (|value| above 1000000000000 is refused)"},
      {"huge accel", "1,0,0,0,0,0,-1e155\n",
       ":1: column 7 (az): '-1e155' is too large (|value| above 1000000000000 is refused)"},
      {"empty", "", ": no data rows (empty file, or only comments)"},
      {"header only", "#timestamp [ns],w_RS_S_x [rad s^-1]\n",
       ": no data rows (empty file, or only comments)"},
  };
  const test::ScratchDir dir;
  for (const auto& c : cases) {
    SCOPED_TRACE(c.what);
    const std::string path = dir.write("bad.csv", c.content);
    EXPECT_EQ(inputErrorMessage([&] { fusion::readImuLog(path); }), path + c.message);
  }
  const std::string missing = dir.file("none.csv");
  EXPECT_EQ(inputErrorMessage([&] { fusion::readImuLog(missing); }),
            missing + ": cannot open: No such file or directory");
}

TEST(ReadImu, InMemoryTextAndIntegerSecondsWarning) {
  const std::string text = "#t,wx,wy,wz,ax,ay,az\n10,1,2,3,4,5,6\n11,1,2,3,4,5,6\n12,1,2,3,4,5,6\n";
  const ImuLog log = fusion::readImuLogText(text, "imu-buffer");
  EXPECT_EQ(log.path, "imu-buffer");
  EXPECT_EQ(log.t_ns, (std::vector<std::int64_t>{10, 11, 12}));
  ASSERT_EQ(log.warnings.size(), 1u);
  EXPECT_EQ(
      log.warnings[0],
      "imu-buffer:2: timestamps are 1 ns apart on average (1000 MHz): this format's timestamps "
      "are integer nanoseconds; are they seconds? (read as nanoseconds)");
  EXPECT_TRUE(fusion::readImuLog(kData + "/mocap2gt/real/imu_data.txt")
                  .warnings.empty());  // 500 Hz: no warning
  EXPECT_EQ(inputErrorMessage([] { fusion::readImuLogText("1,2\n", "mem"); }),
            "mem:1: expected 7 comma-separated columns (t[ns], wx, wy, wz, ax, ay, az), found 2");
}

}  // namespace
