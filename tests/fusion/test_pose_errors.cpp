// Per-pose error table (fusion/eval/pose_errors.h, `dqpose eval --errors`): values against errors
// put into a known trajectory, RPE pairs and their absence, the CSV round trip bit for bit
// (epoch nanoseconds included), and every kind of bad CSV refused with FILE:LINE.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "dq/exp_log.h"
#include "fusion/eval/eval.h"
#include "fusion/eval/pose_errors.h"
#include "fusion/input_error_testing.h"
#include "fusion/io/pose_log.h"
#include "support/run_binary.h"

using namespace dqpose;

namespace {

using fusion::PoseErrorRow;
using fusion::PoseErrorTable;
using fusion::PoseLog;
using test::inputErrorMessage;
using ::testing::HasSubstr;

constexpr double kDeg = 180.0 / M_PI;
constexpr std::int64_t kEpoch = 1403636580000000000;  // epoch ns: no precision may be lost

/// 10 Hz, n poses from kEpoch, a smooth non-planar motion.
PoseLog makeRef(int n) {
  PoseLog log;
  log.path = "ref.tum";
  for (int k = 0; k < n; ++k) {
    const double t = 0.1 * k;
    log.t_ns.push_back(kEpoch + 100'000'000LL * k);
    log.rotation.push_back(
        dq::quatExp(Eigen::Vector3d(0.3 * std::sin(t), 0.2 * t, 0.5 * std::cos(t))));
    log.position.push_back(Eigen::Vector3d(std::cos(t), std::sin(t), 0.1 * t));
    log.line.push_back(k + 1);
  }
  return log;
}

bool sameBits(double a, double b) { return std::memcmp(&a, &b, sizeof(double)) == 0; }

TEST(PoseErrors, RowsCarryTheErrorsPutIntoTheEstimate) {
  const PoseLog ref = makeRef(40);
  PoseLog est = ref;
  est.path = "est.tum";
  // Pose k is off by k mm along x and rotated by (k / 100) rad about z (in the body frame).
  for (std::size_t k = 0; k < est.size(); ++k) {
    est.position[k].x() += 1e-3 * static_cast<double>(k);
    est.rotation[k] =
        est.rotation[k] * Eigen::Quaterniond(Eigen::AngleAxisd(0.01 * static_cast<double>(k),
                                                               Eigen::Vector3d::UnitZ()));
  }
  fusion::EvalOptions options;
  options.rpe_delta_ns = 1'000'000'000;  // 1 s = 10 poses
  const fusion::EvalResult result = fusion::evaluate(ref, est, options);
  const PoseErrorTable table = fusion::poseErrors(result, ref);
  ASSERT_EQ(table.rows.size(), ref.size());
  for (std::size_t k = 0; k < table.rows.size(); ++k) {
    SCOPED_TRACE(k);
    const PoseErrorRow& r = table.rows[k];
    EXPECT_EQ(r.t_ns, ref.t_ns[k]);
    EXPECT_NEAR(r.ape_translation_m, 1e-3 * static_cast<double>(k), 1e-15);
    EXPECT_NEAR(r.ape_rotation_deg, 0.01 * static_cast<double>(k) * kDeg, 1e-9);
    EXPECT_EQ(r.ape_translation_m, result.ape_translation_m[k]);
    if (k + 10 < ref.size()) {
      // The pair (k, k + 10); E = (Q_i^-1 Q_j)^-1 (P_i^-1 P_j) computed here with Isometry3d.
      ASSERT_TRUE(r.rpe_end_ns.has_value());
      EXPECT_EQ(*r.rpe_end_ns, ref.t_ns[k + 10]);
      auto pose = [](const PoseLog& log, std::size_t i) {
        Eigen::Isometry3d x = Eigen::Isometry3d::Identity();
        x.linear() = log.rotation[i].toRotationMatrix();
        x.translation() = log.position[i];
        return x;
      };
      const Eigen::Isometry3d e = (pose(ref, k).inverse() * pose(ref, k + 10)).inverse() *
                                  (pose(est, k).inverse() * pose(est, k + 10));
      EXPECT_NEAR(r.rpe_translation_m, e.translation().norm(), 1e-12);
      EXPECT_NEAR(r.rpe_rotation_deg, Eigen::AngleAxisd(e.linear()).angle() * kDeg, 1e-9);
      EXPECT_GT(r.rpe_rotation_deg, 1.0);
    } else {
      EXPECT_FALSE(r.rpe_end_ns.has_value());  // no pose 1 s later
      EXPECT_TRUE(std::isnan(r.rpe_translation_m));
      EXPECT_TRUE(std::isnan(r.rpe_rotation_deg));
    }
  }
}

TEST(PoseErrors, IdenticalLogsHaveZeroErrorsAndOnlyMatchedPosesGetRows) {
  const PoseLog ref = makeRef(30);
  PoseLog est;
  est.path = "est.tum";
  for (std::size_t k = 0; k < ref.size(); k += 3) {  // every third pose
    est.t_ns.push_back(ref.t_ns[k]);
    est.rotation.push_back(ref.rotation[k]);
    est.position.push_back(ref.position[k]);
  }
  const fusion::EvalResult result = fusion::evaluate(ref, est);
  const PoseErrorTable table = fusion::poseErrors(result, ref);
  ASSERT_EQ(table.rows.size(), est.size());
  for (std::size_t k = 0; k < table.rows.size(); ++k) {
    EXPECT_EQ(table.rows[k].t_ns, ref.t_ns[3 * k]);
    EXPECT_EQ(table.rows[k].ape_translation_m, 0.0);
    EXPECT_EQ(table.rows[k].ape_rotation_deg, 0.0);
  }
}

TEST(PoseErrors, RefusesAnotherReference) {
  const PoseLog ref = makeRef(20);
  const fusion::EvalResult result = fusion::evaluate(ref, ref);
  EXPECT_THROW(fusion::poseErrors(result, makeRef(19)), std::invalid_argument);
}

TEST(PoseErrorsCsv, RoundTripIsExact) {
  PoseErrorTable table;
  table.path = "t.csv";
  PoseErrorRow a;
  a.t_ns = kEpoch + 1;              // 1403636580.000000001 s: needs all 19 digits
  a.ape_translation_m = 0.1 + 0.2;  // 0.30000000000000004
  a.ape_rotation_deg = 1e-300;
  a.rpe_end_ns = kEpoch + 1'000'000'001;
  a.rpe_translation_m = 3.0e-7;
  a.rpe_rotation_deg = 179.99999999999997;
  PoseErrorRow b;
  b.t_ns = kEpoch + 2'000'000'000;
  b.ape_translation_m = 0.0;
  b.ape_rotation_deg = std::nextafter(1.0, 2.0);
  table.rows = {a, b};
  const std::string csv = fusion::formatPoseErrorsCsv(table);
  EXPECT_EQ(csv,
            "t_s,ape_translation_m,ape_rotation_deg,rpe_end_s,rpe_translation_m,rpe_rotation_deg\n"
            "1403636580.000000001,0.30000000000000004,1e-300,1403636581.000000001,3e-07,179."
            "99999999999997\n"
            "1403636582.000000000,0,1.0000000000000002,,,\n");
  test::ScratchDir dir;
  const std::string path = dir.file("errors.csv");
  fusion::writePoseErrorsCsv(path, table);
  EXPECT_EQ(test::slurp(path), csv);
  const PoseErrorTable back = fusion::readPoseErrorsCsv(path);
  EXPECT_EQ(back.path, path);
  ASSERT_EQ(back.rows.size(), 2u);
  for (std::size_t k = 0; k < 2; ++k) {
    const PoseErrorRow& x = table.rows[k];
    const PoseErrorRow& y = back.rows[k];
    EXPECT_EQ(x.t_ns, y.t_ns);
    EXPECT_TRUE(sameBits(x.ape_translation_m, y.ape_translation_m));
    EXPECT_TRUE(sameBits(x.ape_rotation_deg, y.ape_rotation_deg));
    EXPECT_EQ(x.rpe_end_ns, y.rpe_end_ns);
    if (x.rpe_end_ns) {
      EXPECT_TRUE(sameBits(x.rpe_translation_m, y.rpe_translation_m));
      EXPECT_TRUE(sameBits(x.rpe_rotation_deg, y.rpe_rotation_deg));
    } else {
      EXPECT_TRUE(std::isnan(y.rpe_translation_m));
      EXPECT_TRUE(std::isnan(y.rpe_rotation_deg));
    }
  }
  EXPECT_EQ(dir.list(), std::vector<std::string>{"errors.csv"});  // no temporary left
}

TEST(PoseErrorsCsv, WriteRefusesNaNAndLeavesNothing) {
  PoseErrorTable table;
  PoseErrorRow r;
  r.ape_translation_m = std::numeric_limits<double>::quiet_NaN();
  table.rows = {r};
  test::ScratchDir dir;
  EXPECT_THROW(fusion::writePoseErrorsCsv(dir.file("e.csv"), table), std::runtime_error);
  EXPECT_TRUE(dir.list().empty());
}

TEST(PoseErrorsCsv, BadTablesNameFileAndLine) {
  const std::string header =
      "t_s,ape_translation_m,ape_rotation_deg,rpe_end_s,rpe_translation_m,rpe_rotation_deg\n";
  struct Case {
    std::string content, expected;
  };
  const std::vector<Case> cases = {
      {"", "bad.csv: no data rows"},
      {header, "bad.csv: no data rows after the header"},
      {"# t tx ty tz qx qy qz qw\n1 0 0 0 0 0 0 1\n", "bad.csv:2: not a per-pose error table"},
      {header + "1,0.1,0.2,,,\n2,0.1\n", "bad.csv:3: expected 6 comma-separated columns, got 2"},
      {header + "1,abc,0.2,,,\n", "bad.csv:2: ape_translation_m 'abc' is not a number"},
      {header + "1,0.1,nan,,,\n", "bad.csv:2: ape_rotation_deg 'nan' is not finite"},
      {header + "1,-0.1,0.2,,,\n", "bad.csv:2: ape_translation_m '-0.1' is negative"},
      {header + "x,0.1,0.2,,,\n", "bad.csv:2: t_s 'x' is not a number"},
      {header + "1,0.1,0.2,2,,\n",
       "bad.csv:2: rpe_end_s, rpe_translation_m and rpe_rotation_deg must be all given"},
      {header + "1,0.1,0.2,1,0.1,0.1\n", "bad.csv:2: rpe_end_s is not after t_s"},
      {header + "1,0.1,0.2,,,\n# comment\n\n1,0.1,0.2,,,\n",
       "bad.csv:5: t_s 1.000000000 is not after the previous row's"},
  };
  test::ScratchDir dir;
  for (const Case& c : cases) {
    SCOPED_TRACE(c.content);
    const std::string path = dir.write("bad.csv", c.content);
    const std::string message = inputErrorMessage([&] { fusion::readPoseErrorsCsv(path); });
    EXPECT_THAT(message, HasSubstr(c.expected));
    EXPECT_EQ(message.rfind(path, 0), 0u) << message;  // starts with the file's path
  }
  EXPECT_THAT(inputErrorMessage([&] { fusion::readPoseErrorsCsv(dir.file("missing.csv")); }),
              HasSubstr("missing.csv"));
}

}  // namespace
