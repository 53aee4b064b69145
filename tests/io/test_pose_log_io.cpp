// Pose log readers / writer: the text scanner (exact seconds -> ns, shortest doubles),
// TUM / EuRoC / KITTI reading, strict validation with exact messages, writeTum round trips
// and its no-file-left-behind guarantee.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <unistd.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "dq/exp_log.h"
#include "dq/quaternion.h"
#include "fusion/input_error_testing.h"
#include "fusion/io/output_file.h"
#include "fusion/io/pose_log.h"
#include "fusion/io/text_scan.h"
#include "support/quat_testing.h"
#include "support/run_binary.h"
#include "support/sanitizer.h"
#include "support/test_paths.h"

using namespace dqpose;

namespace {

using fusion::InputError;
using fusion::PoseFormat;
using fusion::PoseLog;
using fusion::text::NumberStatus;
using ::testing::HasSubstr;
using ::testing::StartsWith;

const std::string kData = test::testDataDir();
const std::string kMocap = kData + "/mocap2gt/real/mocap_data.txt";
constexpr std::int64_t kMax = std::numeric_limits<std::int64_t>::max();
constexpr std::int64_t kMin = std::numeric_limits<std::int64_t>::min();

using test::inputErrorMessage;

::testing::AssertionResult sameBits(double a, double b) {
  if (std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b))
    return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure()
         << std::hexfloat << a << " and " << b << " differ in their bits";
}

void expectSameLog(const PoseLog& a, const PoseLog& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    SCOPED_TRACE("row " + std::to_string(i));
    ASSERT_EQ(a.t_ns[i], b.t_ns[i]);
    for (int k = 0; k < 4; ++k)
      ASSERT_TRUE(sameBits(a.rotation[i].coeffs()[k], b.rotation[i].coeffs()[k]));
    for (int k = 0; k < 3; ++k) ASSERT_TRUE(sameBits(a.position[i][k], b.position[i][k]));
  }
}

using test::slurp;

// ---------------------------------------------------------------- text scanner

TEST(TextScan, SecondsToNsExact) {
  const struct {
    const char* text;
    std::int64_t ns;
  } cases[] = {
      {"0", 0},
      {"-0", 0},
      {"1", 1000000000},
      {"1.5", 1500000000},
      {"-1.5", -1500000000},
      {"+2.25", 2250000000},
      {"5.", 5000000000},
      {".5", 500000000},
      {"000001.000", 1000000000},
      {"0.000000001", 1},
      {"0.0000000005", 1},  // half: away from zero
      {"0.00000000049999999999", 0},
      {"-0.0000000005", -1},
      {"-0.0000000004", 0},
      {"0.0000000015", 2},
      {"0.9999999995", 1000000000},  // rounding carries into the seconds
      {"9.99999999951", 10000000000},
      {"0.0033333333333333335", 3333333},
      {"0.006666666666666667", 6666667},
      {"1403636580.838555648", 1403636580838555648},
      {"1034777.438403999", 1034777438403999},
      {"1e-9", 1},
      {"1.036676e-01", 103667600},
      {"0.000000e+00", 0},
      {"1.5E+2", 150000000000},
      {"15e-1", 1500000000},
      {"0e999999", 0},
      {"1e-30", 0},
      {"9223372036.854775807", kMax},
      {"-9223372036.854775808", kMin},
      {"9223372036.8547758074", kMax},
  };
  for (const auto& c : cases) {
    std::int64_t ns = 12345;
    EXPECT_EQ(fusion::text::parseSecondsToNs(c.text, ns), NumberStatus::kOk) << c.text;
    EXPECT_EQ(ns, c.ns) << c.text;
  }
}

TEST(TextScan, SecondsToNsRefusals) {
  const struct {
    const char* text;
    NumberStatus status;
  } cases[] = {
      {"", NumberStatus::kNotNumber},
      {"-", NumberStatus::kNotNumber},
      {".", NumberStatus::kNotNumber},
      {"abc", NumberStatus::kNotNumber},
      {"1.2.3", NumberStatus::kNotNumber},
      {"1e", NumberStatus::kNotNumber},
      {"1e+", NumberStatus::kNotNumber},
      {"0x10", NumberStatus::kNotNumber},
      {"1,5", NumberStatus::kNotNumber},
      {"1 ", NumberStatus::kNotNumber},
      {"--1", NumberStatus::kNotNumber},
      {"nan", NumberStatus::kNotFinite},
      {"NaN", NumberStatus::kNotFinite},
      {"inf", NumberStatus::kNotFinite},
      {"-Infinity", NumberStatus::kNotFinite},
      {"9223372036.854775808", NumberStatus::kOutOfRange},
      {"1e10", NumberStatus::kOutOfRange},
      {"9223372036.8547758075", NumberStatus::kOutOfRange},
      {"-9223372036.8547758085", NumberStatus::kOutOfRange},
  };
  for (const auto& c : cases) {
    std::int64_t ns = 0;
    EXPECT_EQ(fusion::text::parseSecondsToNs(c.text, ns), c.status) << "'" << c.text << "'";
  }
}

TEST(TextScan, SecondsRoundTripRandomNs) {
  std::mt19937_64 rng(11);
  std::vector<std::int64_t> values = {0,          1,    -1,   999999999,          -999999999,
                                      1000000000, kMax, kMin, 1403636580838555648};
  for (int i = 0; i < 2000; ++i) values.push_back(static_cast<std::int64_t>(rng()));
  for (int i = 0; i < 2000; ++i)
    values.push_back(static_cast<std::int64_t>(rng() % 4000000000000000000ull));
  for (std::int64_t v : values) {
    std::string s;
    fusion::text::appendSeconds(s, v);
    std::int64_t back = 0;
    ASSERT_EQ(fusion::text::parseSecondsToNs(s, back), NumberStatus::kOk) << s;
    ASSERT_EQ(back, v) << s;
    // Digits below the nanosecond round to the nearest: ...4999 down, ...5 away from zero.
    if (v > 0 && v < kMax) {
      ASSERT_EQ(fusion::text::parseSecondsToNs(s + "4999", back), NumberStatus::kOk);
      ASSERT_EQ(back, v) << s;
      ASSERT_EQ(fusion::text::parseSecondsToNs(s + "5", back), NumberStatus::kOk);
      ASSERT_EQ(back, v + 1) << s;
    }
  }
}

TEST(TextScan, AppendSecondsFormat) {
  EXPECT_EQ(fusion::formatTimestamp(0), "0.000000000");
  EXPECT_EQ(fusion::formatTimestamp(-1), "-0.000000001");
  EXPECT_EQ(fusion::formatTimestamp(-1500000000), "-1.500000000");
  EXPECT_EQ(fusion::formatTimestamp(1403636580838555648), "1403636580.838555648");
  EXPECT_EQ(fusion::formatTimestamp(kMax), "9223372036.854775807");
  EXPECT_EQ(fusion::formatTimestamp(kMin), "-9223372036.854775808");
}

TEST(TextScan, ParseDouble) {
  double v = 0;
  EXPECT_EQ(fusion::text::parseDouble("1", v), NumberStatus::kOk);
  EXPECT_EQ(v, 1.0);
  EXPECT_EQ(fusion::text::parseDouble("+1.5", v), NumberStatus::kOk);
  EXPECT_EQ(v, 1.5);
  EXPECT_EQ(fusion::text::parseDouble("-0", v), NumberStatus::kOk);
  EXPECT_TRUE(std::signbit(v));
  EXPECT_EQ(fusion::text::parseDouble("0.5149595339999999", v), NumberStatus::kOk);
  EXPECT_EQ(v, 0.5149595339999999);
  EXPECT_EQ(fusion::text::parseDouble("1e400", v), NumberStatus::kOutOfRange);
  EXPECT_EQ(fusion::text::parseDouble("nan", v), NumberStatus::kNotFinite);
  EXPECT_EQ(fusion::text::parseDouble("-inf", v), NumberStatus::kNotFinite);
  EXPECT_EQ(fusion::text::parseDouble("1.5x", v), NumberStatus::kNotNumber);
  EXPECT_EQ(fusion::text::parseDouble("", v), NumberStatus::kNotNumber);
  EXPECT_EQ(fusion::text::parseDouble("+-1", v), NumberStatus::kNotNumber);
  EXPECT_EQ(fusion::text::parseDouble("0x1p3", v), NumberStatus::kNotNumber);
}

TEST(TextScan, ParseInt64) {
  std::int64_t v = 0;
  EXPECT_EQ(fusion::text::parseInt64("1403636580838555648", v), NumberStatus::kOk);
  EXPECT_EQ(v, 1403636580838555648);
  EXPECT_EQ(fusion::text::parseInt64("-9223372036854775808", v), NumberStatus::kOk);
  EXPECT_EQ(v, kMin);
  EXPECT_EQ(fusion::text::parseInt64("+7", v), NumberStatus::kOk);
  EXPECT_EQ(v, 7);
  EXPECT_EQ(fusion::text::parseInt64("9223372036854775808", v), NumberStatus::kOutOfRange);
  EXPECT_EQ(fusion::text::parseInt64("1.5", v), NumberStatus::kNotInteger);
  EXPECT_EQ(fusion::text::parseInt64("1e3", v), NumberStatus::kNotInteger);
  EXPECT_EQ(fusion::text::parseInt64("nan", v), NumberStatus::kNotFinite);
  EXPECT_EQ(fusion::text::parseInt64("12a", v), NumberStatus::kNotNumber);
}

TEST(TextScan, ShortestDoublesRoundTripBitwise) {
  std::mt19937_64 rng(5);
  std::vector<double> values = {0.0,
                                -0.0,
                                1.0,
                                0.1,
                                1.0 / 3.0,
                                std::numeric_limits<double>::min(),
                                std::numeric_limits<double>::denorm_min(),
                                std::numeric_limits<double>::max(),
                                -std::numeric_limits<double>::max(),
                                std::nextafter(1.0, 2.0),
                                std::nextafter(1.0, 0.0)};
  while (values.size() < 20000) {
    const double d = std::bit_cast<double>(rng());
    if (std::isfinite(d)) values.push_back(d);
  }
  for (double d : values) {
    std::string s;
    fusion::text::appendShortest(s, d);
    double back = 0;
    ASSERT_EQ(fusion::text::parseDouble(s, back), NumberStatus::kOk) << s;
    ASSERT_TRUE(sameBits(back, d)) << s;
  }
}

TEST(TextScan, Splitting) {
  std::string_view f[4];
  ASSERT_EQ(fusion::text::splitCommas(" 1, 2 ,3\t", f, 4), 3u);
  EXPECT_EQ(f[0], "1");
  EXPECT_EQ(f[1], "2");
  EXPECT_EQ(f[2], "3");
  ASSERT_EQ(fusion::text::splitCommas("1,,2,", f, 4), 4u);
  EXPECT_EQ(f[1], "");
  EXPECT_EQ(f[3], "");
  EXPECT_EQ(fusion::text::splitCommas("1,2,3,4,5,6", f, 4), 6u);  // counts past the stored ones
  ASSERT_EQ(fusion::text::splitBlanks("\t a  b\tc ", f, 4), 3u);
  EXPECT_EQ(f[0], "a");
  EXPECT_EQ(f[2], "c");
  EXPECT_EQ(fusion::text::splitBlanks("   ", f, 4), 0u);
}

TEST(TextScan, Lines) {
  fusion::text::LineReader lines("a\r\n\nb\nc");
  std::string_view line;
  std::vector<std::pair<int, std::string>> got;
  while (lines.next(line)) got.emplace_back(lines.number(), std::string(line));
  const std::vector<std::pair<int, std::string>> want = {{1, "a"}, {2, ""}, {3, "b"}, {4, "c"}};
  EXPECT_EQ(got, want);
  fusion::text::LineReader bom(
      "\xEF\xBB\xBF"
      "1 2\n");
  ASSERT_TRUE(bom.next(line));
  EXPECT_EQ(line, "1 2");
  fusion::text::LineReader empty("");
  EXPECT_FALSE(empty.next(line));
  fusion::text::LineReader one("x\n");
  EXPECT_TRUE(one.next(line));
  EXPECT_FALSE(one.next(line));
  EXPECT_EQ(fusion::text::dataPart("  # comment"), "");
  EXPECT_EQ(fusion::text::dataPart(" 1 2 \r"), "1 2");
}

TEST(TextScan, ReadFileGrowsForFilesWithoutASize) {
  // /proc files report size 0: the buffer must grow while reading.
  const fusion::text::FileBuffer b = fusion::text::readFile("/proc/self/status");
  EXPECT_EQ(b.view().substr(0, 5), "Name:");
  EXPECT_GT(b.view().size(), 100u);
}

// ---------------------------------------------------------------- TUM

TEST(ReadTum, LargeFileAfterALongHeader) {
  // > 4 MiB (the mapped buffer) with 300 KiB of comments first, so the row estimate taken
  // from the first 256 KiB is far too low and the vectors must grow.
  std::string text;
  const std::string comment = "# " + std::string(1000, 'c') + "\n";
  while (text.size() < 300000) text += comment;
  const int rows = 150000;
  for (int k = 0; k < rows; ++k) {
    fusion::text::appendSeconds(text, 1403636580000000000 + 3333333LL * k);
    text += " 1.5 -2.25 3 0 0 0.6 0.8\n";
  }
  ASSERT_GT(text.size(), std::size_t{4} << 20);
  const test::ScratchDir dir;
  const PoseLog log = fusion::readPoseLog(dir.write("big.tum", text));
  ASSERT_EQ(log.size(), static_cast<std::size_t>(rows));
  const int first_line =
      static_cast<int>(300000 / comment.size()) + (300000 % comment.size() ? 1 : 0) + 1;
  EXPECT_EQ(log.line.front(), first_line);
  EXPECT_EQ(log.line.back(), first_line + rows - 1);
  EXPECT_EQ(log.t_ns.back(), 1403636580000000000 + 3333333LL * (rows - 1));
  EXPECT_EQ(log.position.back(), Eigen::Vector3d(1.5, -2.25, 3));
  EXPECT_EQ(log.rotation.back().coeffs(), Eigen::Vector4d(0, 0, 0.6, 0.8));
}

TEST(ReadTum, CommentsBlankLinesTabsCrlf) {
  const test::ScratchDir dir;
  const std::string path = dir.write("a.tum",
                                     "# timestamp tx ty tz qx qy qz qw\r\n"
                                     "\r\n"
                                     "   # indented comment\n"
                                     "1.25\t0.5 -1 2e-3 0 0 0 1\r\n"
                                     "  1.5  1 2 3  0 0 0.6 0.8\n"
                                     "\n"
                                     "1403636580.838555648 0 0 0 1 0 0 0");  // no final newline
  const PoseLog log = fusion::readPoseLog(path);
  ASSERT_EQ(log.size(), 3u);
  EXPECT_EQ(log.path, path);
  EXPECT_EQ(log.t_ns, (std::vector<std::int64_t>{1250000000, 1500000000, 1403636580838555648}));
  EXPECT_EQ(log.line, (std::vector<int>{4, 5, 7}));
  EXPECT_EQ(log.position[0], Eigen::Vector3d(0.5, -1, 2e-3));
  EXPECT_EQ(log.rotation[1].coeffs(), Eigen::Vector4d(0, 0, 0.6, 0.8));  // x y z w
  EXPECT_EQ(log.rotation[2].coeffs(), Eigen::Vector4d(1, 0, 0, 0));
}

TEST(ReadTum, RealMocapData) {
  const PoseLog log = fusion::readPoseLog(kMocap);
  ASSERT_EQ(log.size(), 22562u);
  EXPECT_EQ(log.t_ns[0], 3333333);   // 0.0033333333333333335
  EXPECT_EQ(log.t_ns[1], 6666667);   // 0.006666666666666667
  EXPECT_EQ(log.t_ns[2], 10000000);  // 0.01
  EXPECT_EQ(log.line.front(), 1);
  EXPECT_EQ(log.line.back(), 22562);
  EXPECT_EQ(log.position[1], Eigen::Vector3d(-1.358748535, 0.5149595339999999, 0.50594043));
  for (std::size_t i = 0; i < log.size(); ++i) {
    ASSERT_NEAR(log.rotation[i].norm(), 1.0, 1e-15) << i;
    if (i > 0) {
      ASSERT_GT(log.t_ns[i], log.t_ns[i - 1]);
    }
  }
  // Row 0 is normalized (its file norm is 1 - 3e-7), in the file's x y z w order.
  const Eigen::Vector4d file_q(0.031769, -0.000847, -0.069482, 0.997077);
  EXPECT_LT((log.rotation[0].coeffs() - file_q / file_q.norm()).norm(), 1e-15);
}

TEST(ReadTum, SignFlipsKeptAsRead) {
  const test::ScratchDir dir;
  const std::string path = dir.write("flip.tum",
                                     "0 0 0 0 0.6 0 0 0.8\n"
                                     "1 0 0 0 -0.6 0 0 -0.8\n"
                                     "2 0 0 0 0.6 0 0 0.8\n");
  const PoseLog log = fusion::readPoseLog(path);
  ASSERT_EQ(log.size(), 3u);
  EXPECT_EQ(log.rotation[0].w(), 0.8);
  EXPECT_EQ(log.rotation[1].w(), -0.8);
  EXPECT_EQ(log.rotation[1].x(), -0.6);
  EXPECT_EQ(log.rotation[2].w(), 0.8);
}

TEST(ReadTum, QuaternionNormalization) {
  const test::ScratchDir dir;
  const std::string path = dir.write("n.tum",
                                     "0 0 0 0 0 0 0 1.05\n"
                                     "1 0 0 0 0 0 0 0.9\n"
                                     "2 0 0 0 0 0 0 1.1\n"
                                     "3 0 0 0 0.5 0.5 0.5 0.5\n"
                                     "4 0 0 0 0.0316 0 0 0.9995\n");
  const PoseLog log = fusion::readPoseLog(path);
  ASSERT_EQ(log.size(), 5u);
  EXPECT_EQ(log.rotation[0].coeffs(), Eigen::Vector4d(0, 0, 0, 1));
  EXPECT_EQ(log.rotation[1].coeffs(), Eigen::Vector4d(0, 0, 0, 1));  // norm exactly 0.9: accepted
  EXPECT_EQ(log.rotation[2].coeffs(), Eigen::Vector4d(0, 0, 0, 1));
  EXPECT_EQ(log.rotation[3].coeffs(),
            Eigen::Vector4d(0.5, 0.5, 0.5, 0.5));  // unit: kept bit for bit
  const double n = std::sqrt(0.0316 * 0.0316 + 0.9995 * 0.9995);
  EXPECT_EQ(log.rotation[4].x(), 0.0316 / n);
  EXPECT_EQ(log.rotation[4].w(), 0.9995 / n);
}

TEST(ReadTum, NormalizationIsIdempotentForRandomQuaternions) {
  // A quaternion normalized once is "unit to rounding": reading it again keeps its bits.
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> scale(0.92, 1.08);
  const test::ScratchDir dir;
  std::string text;
  std::vector<Eigen::Quaterniond> normalized;
  for (int i = 0; i < 2000; ++i) {
    const Eigen::Quaterniond q = test::randomQuat(rng);
    const double s = scale(rng);
    const Eigen::Vector4d c = q.coeffs() * s;
    fusion::text::appendSeconds(text, i);
    text += " 0 0 0";
    for (int k = 0; k < 4; ++k) {
      text += ' ';
      fusion::text::appendShortest(text, c[k]);
    }
    text += '\n';
  }
  const PoseLog once = fusion::readPoseLog(dir.write("q.tum", text));
  fusion::writeTum(dir.file("q2.tum"), once);
  const PoseLog twice = fusion::readPoseLog(dir.file("q2.tum"));
  expectSameLog(once, twice);
  for (const Eigen::Quaterniond& q : once.rotation) ASSERT_NEAR(q.squaredNorm(), 1.0, 1e-15);
}

// ---------------------------------------------------------------- EuRoC

TEST(ReadEuroc, GroundTruthFixture) {
  const PoseLog log = fusion::readPoseLog(kData + "/io/euroc_groundtruth.csv");
  ASSERT_EQ(log.size(), 5u);
  EXPECT_EQ(log.t_ns[0], 1403636580838555648);
  EXPECT_EQ(log.t_ns[4], 1403636580858555392);
  EXPECT_EQ(log.line, (std::vector<int>{2, 3, 4, 5, 6}));
  EXPECT_EQ(log.position[0], Eigen::Vector3d(4.688319, -1.786938, 0.783338));
  // File row 1: qw qx qy qz = 0.995004, 0.030009, -0.050014, 0.081023 (w first).
  const Eigen::Vector4d xyzw(0.030009, -0.050014, 0.081023, 0.995004);
  EXPECT_LT((log.rotation[0].coeffs() - xyzw / xyzw.norm()).norm(), 1e-15);
  // The rows were made as a rotation of 0.2 + 0.01 k rad (6 decimals in the file).
  for (std::size_t k = 0; k < log.size(); ++k) {
    EXPECT_NEAR(static_cast<double>(dq::rotationAngle(log.rotation[k])),
                0.2 + 0.01 * static_cast<double>(k), 3e-6);
  }
}

TEST(ReadEuroc, EightColumnsWithBlanks) {
  const test::ScratchDir dir;
  const std::string path =
      dir.write("g.csv",
                "\xEF\xBB\xBF#timestamp [ns], p, q (a UTF-8 byte-order mark first)\n"
                "1034777188403999, 1, 2, 3, 0.8, 0.6, 0, 0\n"
                "1034777190379999 ,\t4 , 5, 6, 1, 0, 0, 0\n");
  const PoseLog log = fusion::readPoseLog(path);
  ASSERT_EQ(log.size(), 2u);
  EXPECT_EQ(log.t_ns[1], 1034777190379999);
  EXPECT_EQ(log.rotation[0].coeffs(), Eigen::Vector4d(0.6, 0, 0, 0.8));
  EXPECT_EQ(log.position[1], Eigen::Vector3d(4, 5, 6));
}

// ---------------------------------------------------------------- KITTI

Eigen::Quaterniond rotZ(double a) { return dq::quatExp(Eigen::Vector3d(0, 0, a)); }

TEST(ReadKitti, TimesFile) {
  fusion::PoseReadOptions options;
  options.kitti_times_path = kData + "/io/kitti_times.txt";
  const PoseLog log = fusion::readPoseLog(kData + "/io/kitti_poses.txt", options);
  ASSERT_EQ(log.size(), 4u);
  EXPECT_EQ(log.t_ns, (std::vector<std::int64_t>{0, 103667600, 207335200, 311002800}));
  for (std::size_t k = 0; k < 4; ++k) {
    const double kd = static_cast<double>(k);
    EXPECT_EQ(log.position[k], Eigen::Vector3d(0.5 * kd, -0.02 * kd, 1.25 * kd));
    EXPECT_LT(static_cast<double>(test::angleBetween(log.rotation[k], rotZ(0.1 * kd))),
              1e-6);  // 7 digits
    EXPECT_NEAR(log.rotation[k].norm(), 1.0, 1e-15);
  }
}

TEST(ReadKitti, RateAndForcedFormat) {
  fusion::PoseReadOptions options;
  options.format = PoseFormat::kKitti;
  options.kitti_rate_hz = 10.0;
  const PoseLog log = fusion::readPoseLog(kData + "/io/kitti_poses.txt", options);
  EXPECT_EQ(log.t_ns, (std::vector<std::int64_t>{0, 100000000, 200000000, 300000000}));
  options.kitti_rate_hz = 3.0;  // 1/3 s is not a whole number of ns: rounded
  EXPECT_EQ(fusion::readPoseLog(kData + "/io/kitti_poses.txt", options).t_ns,
            (std::vector<std::int64_t>{0, 333333333, 666666667, 1000000000}));
}

std::string kittiRow(const Eigen::Matrix3d& m, const Eigen::Vector3d& t) {
  std::string s;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) {
      if (!s.empty()) s += ' ';
      fusion::text::appendShortest(s, c < 3 ? m(r, c) : t[r]);
    }
  }
  return s + "\n";
}

TEST(ReadKitti, ProjectsOntoTheNearestRotation) {
  std::mt19937_64 rng(9);
  std::normal_distribution<double> noise(0.0, 1.0);
  const test::ScratchDir dir;
  std::string text;
  std::vector<Eigen::Quaterniond> truth;
  for (int i = 0; i < 50; ++i) {
    const Eigen::Quaterniond q = test::randomQuat(rng);
    const Eigen::Matrix3d r = q.toRotationMatrix();
    Eigen::Matrix3d m = r;
    if (i % 3 == 1) m = 1.02 * r;  // uniformly scaled
    if (i % 3 == 2) {              // R (I + eps S), S symmetric: the polar factor is R itself
      Eigen::Matrix3d s;
      for (int k = 0; k < 9; ++k) s(k / 3, k % 3) = noise(rng);
      m = r * (Eigen::Matrix3d::Identity() + 0.003 * (s + s.transpose()));
    }
    text += kittiRow(m, Eigen::Vector3d(i, -i, 0.5 * i));
    truth.push_back(q);
  }
  fusion::PoseReadOptions options;
  options.kitti_rate_hz = 10.0;
  const PoseLog log = fusion::readPoseLog(dir.write("k.txt", text), options);
  ASSERT_EQ(log.size(), truth.size());
  for (std::size_t i = 0; i < truth.size(); ++i) {
    EXPECT_TRUE(test::sameRotation(log.rotation[i], truth[i], 1e-14)) << i;
    EXPECT_NEAR(log.rotation[i].norm(), 1.0, 1e-15);
  }
}

TEST(ReadKitti, Refusals) {
  const test::ScratchDir dir;
  const std::string poses = kData + "/io/kitti_poses.txt";
  fusion::PoseReadOptions none;
  EXPECT_EQ(inputErrorMessage([&] { fusion::readPoseLog(poses, none); }),
            poses + ": a KITTI pose log has no timestamps: give a times file or a rate");
  fusion::PoseReadOptions both;
  both.kitti_rate_hz = 10;
  both.kitti_times_path = kData + "/io/kitti_times.txt";
  EXPECT_EQ(inputErrorMessage([&] { fusion::readPoseLog(poses, both); }),
            poses + ": KITTI timestamps: give either a times file or a rate, not both");
  fusion::PoseReadOptions bad_rate;
  bad_rate.kitti_rate_hz = -5;
  EXPECT_EQ(inputErrorMessage([&] { fusion::readPoseLog(poses, bad_rate); }),
            poses + ": KITTI rate must be a positive number of Hz, got -5");
  fusion::PoseReadOptions short_times;
  short_times.kitti_times_path = dir.write("t.txt", "0\n0.1\n0.2\n");
  EXPECT_EQ(inputErrorMessage([&] { fusion::readPoseLog(poses, short_times); }),
            poses + ": 4 KITTI poses but 3 timestamps in " + *short_times.kitti_times_path);
  fusion::PoseReadOptions bad_times;
  bad_times.kitti_times_path = dir.write("t2.txt", "0\n0.2\n0.1\n0.3\n");
  EXPECT_EQ(inputErrorMessage([&] { fusion::readPoseLog(poses, bad_times); }),
            *bad_times.kitti_times_path +
                ":3: timestamp 0.100000000 s is before line 2's 0.200000000 s (timestamps must "
                "increase)");

  fusion::PoseReadOptions rate;
  rate.kitti_rate_hz = 10;
  const std::string reflection = dir.write("r.txt", "1 0 0 0 0 1 0 0 0 0 -1 0\n");
  EXPECT_EQ(inputErrorMessage([&] { fusion::readPoseLog(reflection, rate); }),
            reflection + ":1: rotation block has determinant -1 (a reflection)");
  const std::string skewed =
      dir.write("s.txt", "1 0 0 0 0 1 0 0 0 0 1 0\n1.1 0 0 0 0 1.1 0 0 0 0 1.1 0\n");
  EXPECT_THAT(inputErrorMessage([&] { fusion::readPoseLog(skewed, rate); }),
              HasSubstr(skewed + ":2: rotation block is not orthonormal: ||R^T R - I|| = 0.36373"));
  const std::string short_row =
      dir.write("c.txt", "1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 0 0 1 0 0 0 0 1\n");
  fusion::PoseReadOptions forced = rate;
  forced.format = PoseFormat::kKitti;
  EXPECT_EQ(inputErrorMessage([&] { fusion::readPoseLog(short_row, forced); }),
            short_row + ":2: expected 12 columns (KITTI 3x4 [R|t], row-major), found 11");
}

// ---------------------------------------------------------------- detection and bad input

TEST(ReadPoseLog, DetectsTheFormat) {
  const test::ScratchDir dir;
  const std::string tum = dir.write("t", "# x\n1 0 0 0 0 0 0 1\n");
  const std::string euroc = dir.write("e", "#h\n1000,0,0,0,1,0,0,0\n");
  EXPECT_EQ(fusion::readPoseLog(tum).t_ns[0], 1000000000);
  EXPECT_EQ(fusion::readPoseLog(euroc).t_ns[0], 1000);
  fusion::PoseReadOptions as_tum;
  as_tum.format = PoseFormat::kTum;
  EXPECT_EQ(inputErrorMessage([&] { fusion::readPoseLog(euroc, as_tum); }),
            euroc +
                ":2: expected 8 columns (t tx ty tz qx qy qz qw), found 1 (the row has commas: "
                "EuRoC CSV?)");
  fusion::PoseReadOptions as_euroc;
  as_euroc.format = PoseFormat::kEuroc;
  EXPECT_EQ(inputErrorMessage([&] { fusion::readPoseLog(tum, as_euroc); }),
            tum +
                ":2: expected at least 8 comma-separated columns (t[ns], px, py, pz, qw, qx, qy, "
                "qz), found 1");
  EXPECT_EQ(fusion::parsePoseFormat("euroc"), PoseFormat::kEuroc);
  EXPECT_EQ(fusion::parsePoseFormat("EUROC"), std::nullopt);
  for (PoseFormat f :
       {PoseFormat::kAuto, PoseFormat::kTum, PoseFormat::kEuroc, PoseFormat::kKitti}) {
    EXPECT_EQ(fusion::parsePoseFormat(fusion::poseFormatName(f)), f);
  }
}

struct BadCase {
  const char* what;
  const char* content;
  const char* message;  // expected what() after "PATH"
};

TEST(ReadPoseLog, RefusesBadInputWithFileLineAndReason) {
  const BadCase cases[] = {
      {"tum too few columns", "1 0 0 0 0 0 0 1\n2 0 0 0 0 0 1\n",
       ":2: expected 8 columns (t tx ty tz qx qy qz qw), found 7"},
      {"first row unreadable", "1 0 0 0 0 0 1\n",
       ":1: cannot tell the pose log format from 7 columns (TUM has 8 blank-separated columns, "
       "KITTI 12; EuRoC CSV "
       "uses commas)"},
      {"tum too many columns", "# h\n1 0 0 0 0 0 0 1\n2 0 0 0 0 0 0 1 9\n",
       ":3: expected 8 columns (t tx ty tz qx qy qz qw), found 9"},
      {"non-numeric", "0 1 2 abc 0 0 0 1\n", ":1: column 4 (tz): not a number: 'abc'"},
      {"non-numeric time", "1.2.3 1 2 3 0 0 0 1\n", ":1: column 1 (t): not a number: '1.2.3'"},
      {"nan", "0 1 nan 3 0 0 0 1\n", ":1: column 3 (ty): not finite: 'nan'"},
      {"inf", "0 1 2 3 0 0 0 -inf\n", ":1: column 8 (qw): not finite: '-inf'"},
      {"nan time", "nan 1 2 3 0 0 0 1\n", ":1: column 1 (t): not finite: 'nan'"},
      {"overflow", "0 1e999 2 3 0 0 0 1\n", ":1: column 2 (tx): out of range: '1e999'"},
      // Finite but huge: squares overflow to inf far from this line (eval printed inf, exit 0).
      {"1e155", "0 1e155 2 3 0 0 0 1\n",
       ":1: column 2 (tx): '1e155' is too large (|value| above 1000000000000 is refused)"},
      {"1e308", "0 1 2 -1.7e308 0 0 0 1\n",
       ":1: column 4 (tz): '-1.7e308' is too large (|value| above 1000000000000 is refused)"},
      {"just above the bound", "0 1.0000000001e12 2 3 0 0 0 1\n",
       ":1: column 2 (tx): '1.0000000001e12' is too large (|value| above 1000000000000 is "
       "refused)"},
      {"huge quaternion component", "0 1 2 3 0 0 1e200 1\n",
       ":1: column 7 (qz): '1e200' is too large (|value| above 1000000000000 is refused)"},
      {"euroc huge", "1,0,0,1e300,1,0,0,0\n",
       ":1: column 4 (pz): '1e300' is too large (|value| above 1000000000000 is refused)"},
      {"control bytes shown", "0 1\x1b[2J 2 3 0 0 0 1\n",
       ":1: column 2 (tx): not a number: '1\\x1b[2J'"},
      {"nanoseconds in TUM", "1403636580838555648 1 2 3 0 0 0 1\n",
       ":1: column 1 (t): out of range: '1403636580838555648' (timestamps here are seconds: "
       "nanoseconds need a CSV "
       "file)"},
      {"zero quaternion", "0 1 2 3 0 0 0 0\n", ":1: quaternion is zero (x y z w) = (0 0 0 0)"},
      {"short quaternion", "0 1 2 3 0 0 0 0.5\n",
       ":1: quaternion norm 0.5 is outside [0.9, 1.1] (x y z w) = (0 0 0 0.5)"},
      {"long quaternion", "0 1 2 3 0 0 1.2 0\n",
       ":1: quaternion norm 1.2 is outside [0.9, 1.1] (x y z w) = (0 0 1.2 0)"},
      {"duplicate time", "1.0 0 0 0 0 0 0 1\n1.0 0 0 0 0 0 0 1\n",
       ":2: duplicate timestamp 1.000000000 s (same as line 1)"},
      {"duplicate after rounding", "1.0000000001 0 0 0 0 0 0 1\n\n1.0000000002 0 0 0 0 0 0 1\n",
       ":3: duplicate timestamp 1.000000000 s (same as line 1: '1.0000000001' and '1.0000000002' "
       "are equal to the "
       "nanosecond)"},
      {"decreasing time", "2 0 0 0 0 0 0 1\n1 0 0 0 0 0 0 1\n",
       ":2: timestamp 1.000000000 s is before line 1's 2.000000000 s (timestamps must increase)"},
      {"empty file", "", ": no data rows (empty file, or only comments)"},
      {"only comments", "# a\n\n   # b\r\n", ": no data rows (empty file, or only comments)"},
      {"unknown layout", "# h\n1 2 3 4 5\n",
       ":2: cannot tell the pose log format from 5 columns (TUM has 8 blank-separated columns, "
       "KITTI 12; EuRoC CSV "
       "uses commas)"},
      {"euroc columns", "1,2,3,4,5\n",
       ":1: expected at least 8 comma-separated columns (t[ns], px, py, pz, qw, qx, qy, qz), found "
       "5"},
      {"euroc seconds", "1.5,0,0,0,1,0,0,0\n",
       ":1: column 1 (t[ns]): not an integer: '1.5' (EuRoC CSV timestamps are integer "
       "nanoseconds)"},
      {"euroc time overflow", "99999999999999999999,0,0,0,1,0,0,0\n",
       ":1: column 1 (t[ns]): out of range: '99999999999999999999' (EuRoC CSV timestamps are "
       "integer nanoseconds)"},
      {"euroc empty field", "1,0,,0,1,0,0,0\n", ":1: column 3 (py): empty"},
      {"euroc zero quaternion (w first)", "1,0,0,0,0,0,0,0\n",
       ":1: quaternion is zero (x y z w) = (0 0 0 0)"},
      {"euroc short quaternion (w first)", "1,0,0,0,0.5,0,0,0\n",
       ":1: quaternion norm 0.5 is outside [0.9, 1.1] (x y z w) = (0 0 0 0.5)"},
      {"euroc duplicate", "#t\n5,0,0,0,1,0,0,0\n5,0,0,0,1,0,0,0\n",
       ":3: duplicate timestamp 5 ns (same as line 2)"},
      {"euroc decreasing", "6,0,0,0,1,0,0,0\n5,0,0,0,1,0,0,0\n",
       ":2: timestamp 5 ns is before line 1's 6 ns (timestamps must increase)"},
  };
  const test::ScratchDir dir;
  for (const BadCase& c : cases) {
    SCOPED_TRACE(c.what);
    const std::string path = dir.write("bad.txt", c.content);
    EXPECT_EQ(inputErrorMessage([&] { fusion::readPoseLog(path); }), path + c.message);
  }
}

TEST(ReadPoseLog, ValuesUpToTheBoundAreKept) {
  const test::ScratchDir dir;
  const PoseLog log = fusion::readPoseLog(dir.write("edge.tum", "0 1e12 -1e12 0 0 0 0 1\n"));
  EXPECT_EQ(log.position[0], Eigen::Vector3d(1e12, -1e12, 0));
  fusion::PoseReadOptions kitti;
  kitti.kitti_rate_hz = 10.0;
  EXPECT_EQ(inputErrorMessage(
                [&] { fusion::readPoseLogText("1 0 0 5e200 0 1 0 0 0 0 1 0\n", "k", kitti); }),
            "k:1: column 4 (tx): '5e200' is too large (|value| above 1000000000000 is refused)");
}

TEST(ReadPoseLog, NulBytesDoNotCutTheMessage) {
  const test::ScratchDir dir;
  const std::string path = dir.write("nul.tum", std::string("0 1\0x 2 3 0 0 0 1\n", 18));
  const std::string message = inputErrorMessage([&] { fusion::readPoseLog(path); });
  EXPECT_EQ(message, path + ":1: column 2 (tx): not a number: '1\\x00x'");
  EXPECT_EQ(std::string(message.c_str()), message);  // no NUL inside: what() is all of it
}

TEST(ReadPoseLog, InMemoryTextReadsLikeTheFile) {
  const test::ScratchDir dir;
  const std::string text = "# t\n0 1 2 3 0 0 0 1\n0.5 1 2 3 0 0 1 0\n";
  const PoseLog from_file = fusion::readPoseLog(dir.write("a.tum", text));
  const PoseLog from_text = fusion::readPoseLogText(text, "buffer");
  EXPECT_EQ(from_text.path, "buffer");
  EXPECT_EQ(from_text.t_ns, from_file.t_ns);
  EXPECT_EQ(from_text.line, from_file.line);
  for (std::size_t i = 0; i < from_file.size(); ++i) {
    EXPECT_EQ(from_text.rotation[i].coeffs(), from_file.rotation[i].coeffs());
    EXPECT_EQ(from_text.position[i], from_file.position[i]);
  }
  EXPECT_EQ(inputErrorMessage([] { fusion::readPoseLogText("0 1 2\n", "mem"); }),
            "mem:1: cannot tell the pose log format from 3 columns (TUM has 8 blank-separated "
            "columns, KITTI 12; EuRoC "
            "CSV uses commas)");
  EXPECT_EQ(fusion::readTimestampsText("1.5\n2\n", "times"),
            (std::vector<std::int64_t>{1500000000, 2000000000}));
  EXPECT_EQ(inputErrorMessage([] { fusion::readTimestampsText("", "times"); }),
            "times: no data rows (empty file, or only comments)");
}

TEST(ReadEuroc, IntegerSecondsAreWarnedAbout) {
  const test::ScratchDir dir;
  const std::string seconds = dir.write(
      "s.csv", "#t,px,py,pz,qw,qx,qy,qz\n1403636579,0,0,0,1,0,0,0\n1403636580,1,0,0,1,0,0,0\n");
  const PoseLog log = fusion::readPoseLog(seconds);
  ASSERT_EQ(log.warnings.size(), 1u);
  EXPECT_EQ(log.warnings[0],
            seconds +
                ":2: timestamps are 1 ns apart on average (1000 MHz): this format's timestamps "
                "are integer nanoseconds; are they seconds? (read as nanoseconds)");
  // Real nanoseconds (a 200 Hz EuRoC ground truth) and TUM seconds: no warning.
  EXPECT_TRUE(fusion::readPoseLog(kData + "/io/euroc_groundtruth.csv").warnings.empty());
  EXPECT_TRUE(fusion::readPoseLog(dir.write("t.tum", "0 0 0 0 0 0 0 1\n1 0 0 0 0 0 0 1\n"))
                  .warnings.empty());
}

// Out of memory: the read runs in a fresh process (this test binary again, running only the
// disabled test below) whose address space may grow by a few MB only. A fresh process, because
// after threads have run in this one glibc retries a failed allocation in another arena's
// already reserved space, and the limit would not bite.
TEST(ReadPoseLog, OutOfMemoryNamesTheFile) {
#if DQPOSE_TEST_ASAN
  // An address-space limit a few MB above the current size leaves AddressSanitizer's allocator
  // no room for its own mappings: it reports a fatal error (or deadlocks) instead of throwing
  // std::bad_alloc, so the reader's handler cannot be reached (measured: the child hangs).
  GTEST_SKIP() << "RLIMIT_AS out-of-memory test is meaningless under AddressSanitizer";
#endif
  const test::ScratchDir dir;
  std::string text;
  for (int i = 0; i < 200000; ++i)
    text += std::to_string(i) + ".5 1.25 2.5 3.75 0 0 0 1\n";  // ~6 MB
  const std::string path = dir.write("big.tum", text);
  // 12 MB: the file buffer fits, the rows' vectors (~13 MB) do not; 2 MB: not even the buffer.
  for (const char* headroom : {"12582912", "2097152"}) {
    SCOPED_TRACE(headroom);
    const test::RunResult r = test::runBinary(
        "/proc/self/exe",
        {"--gtest_also_run_disabled_tests",
         "--gtest_filter=ReadPoseLog.DISABLED_ReadWithLittleMemory",
         std::string("--oom_path=") + path, std::string("--oom_headroom=") + headroom});
    EXPECT_EQ(r.exit_code, 0) << r;
    EXPECT_THAT(r.out, HasSubstr("[  PASSED  ] 1 test")) << r;
  }
}

/// Run by OutOfMemoryNamesTheFile in a fresh process: --oom_path=FILE --oom_headroom=BYTES.
TEST(ReadPoseLog, DISABLED_ReadWithLittleMemory) {
  std::string path;
  long headroom = 0;
  for (const std::string& arg : ::testing::internal::GetArgvs()) {
    if (arg.rfind("--oom_path=", 0) == 0) path = arg.substr(11);
    if (arg.rfind("--oom_headroom=", 0) == 0) headroom = std::stol(arg.substr(15));
  }
  ASSERT_FALSE(path.empty());
  long pages = 0;
  FILE* f = std::fopen("/proc/self/statm", "r");
  ASSERT_NE(f, nullptr);
  ASSERT_EQ(std::fscanf(f, "%ld", &pages), 1);
  std::fclose(f);
  const rlim_t limit = static_cast<rlim_t>(pages * ::sysconf(_SC_PAGESIZE) + headroom);
  const rlimit r{limit, limit};
  ASSERT_EQ(::setrlimit(RLIMIT_AS, &r), 0);
  std::string message;
  try {
    fusion::readPoseLog(path);
  } catch (const InputError& e) {
    message = e.what();
  }
  EXPECT_THAT(message, StartsWith(path + ": out of memory while reading it"))
      << "(a bare std::bad_alloc would end the test)";
}

TEST(ReadPoseLog, MissingFileAndDirectory) {
  const test::ScratchDir dir;
  const std::string missing = dir.file("nope.tum");
  EXPECT_EQ(inputErrorMessage([&] { fusion::readPoseLog(missing); }),
            missing + ": cannot open: No such file or directory");
  EXPECT_EQ(inputErrorMessage([&] { fusion::readPoseLog(dir.path().string()); }),
            dir.path().string() + ": is a directory, not a file");
  EXPECT_EQ(inputErrorMessage([&] { fusion::readTimestamps(missing); }),
            missing + ": cannot open: No such file or directory");
}

// ---------------------------------------------------------------- readTimestamps

TEST(ReadTimestamps, PlainListsAndPoseLogs) {
  const test::ScratchDir dir;
  // A plain list keeps its order and duplicates (query times, "in the order given").
  EXPECT_EQ(fusion::readTimestamps(dir.write("a.txt", "# times\n0.5\n\n0.25\n0.25\n1e-3\n")),
            (std::vector<std::int64_t>{500000000, 250000000, 250000000, 1000000}));
  EXPECT_EQ(fusion::readTimestamps(kData + "/io/kitti_times.txt"),
            (std::vector<std::int64_t>{0, 103667600, 207335200, 311002800}));
  const std::vector<std::int64_t> mocap = fusion::readTimestamps(kMocap);
  EXPECT_EQ(mocap, fusion::readPoseLog(kMocap).t_ns);
  EXPECT_EQ(fusion::readTimestamps(kData + "/io/euroc_groundtruth.csv"),
            fusion::readPoseLog(kData + "/io/euroc_groundtruth.csv").t_ns);
  EXPECT_EQ(fusion::readTimestamps(kData + "/mocap2gt/real/imu_data.txt").front(),
            1034777188403999);
}

TEST(ReadTimestamps, Refusals) {
  const test::ScratchDir dir;
  const std::string kitti = kData + "/io/kitti_poses.txt";
  EXPECT_EQ(inputErrorMessage([&] { fusion::readTimestamps(kitti); }),
            kitti + ":1: a KITTI pose log (12 columns) has no timestamps");
  const std::string ragged = dir.write("r.txt", "1 2\n3 4\n5\n");
  EXPECT_EQ(inputErrorMessage([&] { fusion::readTimestamps(ragged); }),
            ragged + ":3: expected 2 columns like line 1, found 1");
  const std::string words = dir.write("w.txt", "1\nfoo\n");
  EXPECT_EQ(inputErrorMessage([&] { fusion::readTimestamps(words); }),
            words + ":2: column 1 (t): not a number: 'foo'");
  const std::string csv = dir.write("c.csv", "1.5, 2\n");
  EXPECT_EQ(inputErrorMessage([&] { fusion::readTimestamps(csv); }),
            csv +
                ":1: column 1 (t[ns]): not an integer: '1.5' (comma-separated files carry integer "
                "nanoseconds)");
  const std::string empty = dir.write("e.txt", "\n# nothing\n");
  EXPECT_EQ(inputErrorMessage([&] { fusion::readTimestamps(empty); }),
            empty + ": no data rows (empty file, or only comments)");
}

// ---------------------------------------------------------------- writeTum

PoseLog smallLog() {
  PoseLog log;
  log.path = "memory";
  log.t_ns = {-1, 0, 1500000000, 1403636580838555648};
  log.rotation = {dq::quatFromXyzw(0.0, 0.0, 0.0, 1.0), dq::quatFromXyzw(0.6, 0.0, 0.0, -0.8),
                  dq::quatFromXyzw(0.5, -0.5, 0.5, 0.5), dq::quatFromXyzw(1.0, 0.0, 0.0, 0.0)};
  log.position = {Eigen::Vector3d(0.1, -0.0, 1e-300), Eigen::Vector3d(1.0 / 3.0, 2, -3.5),
                  Eigen::Vector3d(123456.789, 0, 0),
                  Eigen::Vector3d(1e20, -2.5e-7, 0.5149595339999999)};
  log.line = {0, 0, 0, 0};
  return log;
}

TEST(WriteTum, ExactText) {
  const test::ScratchDir dir;
  const std::string path = dir.file("out.tum");
  fusion::writeTum(path, smallLog());
  const std::string expected =
      "# timestamp tx ty tz qx qy qz qw\n"
      "-0.000000001 0.1 -0 1e-300 0 0 0 1\n"
      "0.000000000 0.3333333333333333 2 -3.5 0.6 0 0 -0.8\n"
      "1.500000000 123456.789 0 0 0.5 -0.5 0.5 0.5\n"
      "1403636580.838555648 1e+20 -2.5e-07 0.5149595339999999 1 0 0 0\n";
  EXPECT_EQ(slurp(path), expected);
  EXPECT_EQ(fusion::formatTum(smallLog()), expected);
  EXPECT_EQ(dir.list(), std::vector<std::string>{"out.tum"});  // no temporary file left
}

TEST(WriteTum, RoundTripEveryFormat) {
  const test::ScratchDir dir;
  fusion::PoseReadOptions kitti;
  kitti.kitti_times_path = kData + "/io/kitti_times.txt";
  const std::vector<std::pair<std::string, fusion::PoseReadOptions>> inputs = {
      {kMocap, {}},
      {kData + "/mocap2gt/real/mocap2gt_traj.txt", {}},
      {kData + "/io/euroc_groundtruth.csv", {}},
      {kData + "/io/kitti_poses.txt", kitti},
      {dir.write("epoch.tum",
                 "-5.5 0 0 0 0 0 1 0\n"
                 "1403636580.8385556481234 1 2 3 0 0 0 1\n"
                 "1403636580.8385556485 1 2 3 0 0 0.7071067811865476 0.7071067811865476\n"),
       {}},
  };
  for (const auto& [path, options] : inputs) {
    SCOPED_TRACE(path);
    const PoseLog first = fusion::readPoseLog(path, options);
    fusion::writeTum(dir.file("rt.tum"), first);
    const PoseLog second = fusion::readPoseLog(dir.file("rt.tum"));
    expectSameLog(first, second);
    // Writing the re-read log gives the same bytes again.
    EXPECT_EQ(fusion::formatTum(second), slurp(dir.file("rt.tum")));
  }
  const PoseLog epoch = fusion::readPoseLog(dir.file("epoch.tum"));
  EXPECT_EQ(epoch.t_ns,
            (std::vector<std::int64_t>{-5500000000, 1403636580838555648, 1403636580838555649}));
}

TEST(WriteTum, RoundTripRandomPosesBitwise) {
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  PoseLog log;
  std::int64_t t = 1403636580838555648;
  for (int i = 0; i < 5000; ++i) {
    t += 1 + static_cast<std::int64_t>(rng() % 10000000);
    log.t_ns.push_back(t);
    log.rotation.push_back(test::randomQuat(rng));
    const double mag = std::pow(10.0, 12.0 * u(rng));
    log.position.emplace_back(mag * u(rng), mag * u(rng), mag * u(rng));
    log.line.push_back(0);
  }
  const test::ScratchDir dir;
  fusion::writeTum(dir.file("r.tum"), log);
  expectSameLog(log, fusion::readPoseLog(dir.file("r.tum")));
}

TEST(WriteTum, ReplacesAnExistingFileAtomically) {
  const test::ScratchDir dir;
  const std::string path = dir.write("out.tum", "old content\n");
  fusion::writeTum(path, smallLog());
  EXPECT_EQ(slurp(path), fusion::formatTum(smallLog()));
  EXPECT_EQ(dir.list(), std::vector<std::string>{"out.tum"});
  fusion::writeTum(path, PoseLog{});  // an empty log is a header only
  EXPECT_EQ(slurp(path), "# timestamp tx ty tz qx qy qz qw\n");
}

TEST(WriteTum, NoFileLeftBehindOnError) {
  const test::ScratchDir dir;
  // Folder does not exist.
  const std::string missing = dir.file("no/such/dir/out.tum");
  EXPECT_THAT([&] { fusion::writeTum(missing, smallLog()); },
              ::testing::ThrowsMessage<fusion::OutputError>(
                  missing + ": cannot write: No such file or directory"));
  // The target is a folder: refused before anything is written.
  std::filesystem::create_directory(dir.file("sub"));
  EXPECT_THAT([&] { fusion::writeTum(dir.file("sub"), smallLog()); },
              ::testing::ThrowsMessage<fusion::OutputError>(dir.file("sub") +
                                                            ": cannot write: is a directory"));
  EXPECT_EQ(dir.list(), std::vector<std::string>{"sub"});
  EXPECT_TRUE(std::filesystem::is_empty(dir.file("sub")));
  // A NaN pose: refused before anything is created; an existing file keeps its content.
  const std::string kept = dir.write("kept.tum", "keep me\n");
  PoseLog nan_log = smallLog();
  nan_log.position[2].y() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(fusion::writeTum(kept, nan_log), std::runtime_error);
  EXPECT_EQ(slurp(kept), "keep me\n");
  PoseLog ragged = smallLog();
  ragged.rotation.pop_back();
  EXPECT_THROW(fusion::writeTum(kept, ragged), std::invalid_argument);
  EXPECT_EQ(slurp(kept), "keep me\n");
  EXPECT_EQ(dir.list(), (std::vector<std::string>{"kept.tum", "sub"}));
}

}  // namespace
