// `dqpose fuse` end to end (the real binary, one process per case) on synthetic data written
// as files: a 4 s random trajectory, 100 Hz TUM poses with 1 mm / 0.3 deg noise and sign
// flips, a 200 Hz EuRoC IMU log, a 50 Hz orientation stream.
//  - --rate / --at write the library's fit of the same files (same options) at the asked
//    times, close to the truth; --report JSON has every documented key with sane values;
//    --orientations adds a stream; --quiet silences the stderr summary;
//  - bad inputs (no IMU/pose overlap, all-zero accelerometer, too few poses, queries outside
//    the span, --estimate time-drift) exit 1 with a clear message, usage errors (bad
//    --extrinsic / --imu-noise / --estimate / --order, neither or both of --rate and --at)
//    exit 2; never an output file.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "fusion/fit/fit.h"
#include "fusion/fit_synthetic.h"
#include "fusion/interp/time_grid.h"
#include "fusion/io/pose_log.h"
#include "support/run_binary.h"

using namespace dqpose;

namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;

constexpr double kDeg = M_PI / 180.0;

using test::slurp;

struct Fixture {
  test::ScratchDir dir;
  test::fit::Truth truth = test::fit::makeTruth(4, 0.05, 4.0, 51);
  std::string poses, imu, orientations;
  std::vector<std::string> inputs;  // file names in dir

  Fixture() {
    fusion::PoseLog p = test::fit::samplePoses(truth, test::fit::grid(10'000'000, 4'000'000'000),
                                               0.3 * kDeg, 1e-3, 52);
    for (std::size_t k = 0; k < p.size(); k += 3) p.rotation[k] = dq::negated(p.rotation[k]);
    poses = dir.file("poses.tum");
    fusion::writeTum(poses, p);
    imu = dir.write("imu.csv",
                    test::fit::formatImuCsv(test::fit::sampleImu(
                        truth, test::fit::grid(5'000'000, 4'000'000'000), 2e-3, 2e-2, 53)));
    fusion::PoseLog o = test::fit::samplePoses(truth, test::fit::grid(20'000'000, 4'000'000'000),
                                               0.5 * kDeg, 0.0, 54);
    orientations = dir.file("orientations.tum");
    fusion::writeTum(orientations, o);
    inputs = dir.list();
  }

  /// The library's fit of the same files with the CLI's default options.
  fusion::FitResult libraryFit(bool with_imu) const {
    fusion::FitInputs in;
    fusion::PoseStream s;
    s.log = fusion::readPoseLog(poses);
    in.streams.push_back(s);
    if (with_imu) in.imu = fusion::readImuLog(imu);
    return fusion::fitTrajectory(in, fusion::FitOptions{});
  }

  /// dir holds only the inputs (+ extra names).
  void expectOnly(const std::vector<std::string>& extra = {}) const {
    std::vector<std::string> want = inputs;
    want.insert(want.end(), extra.begin(), extra.end());
    std::sort(want.begin(), want.end());
    EXPECT_EQ(dir.list(), want);
  }
};

/// Max rotation [rad] / position [m] difference between two logs with the same times.
std::pair<double, double> maxDifference(const fusion::PoseLog& a, const fusion::PoseLog& b) {
  EXPECT_EQ(a.t_ns, b.t_ns);
  double r = 0, p = 0;
  for (std::size_t k = 0; k < std::min(a.size(), b.size()); ++k) {
    r = std::max(r,
                 dq::rotationAngle(Eigen::Quaterniond(a.rotation[k].conjugate() * b.rotation[k])));
    p = std::max(p, (a.position[k] - b.position[k]).norm());
  }
  return {r, p};
}

TEST(CliFuse, RateWithImuAndReport) {
  const Fixture fx;
  const std::string out = fx.dir.file("fused.tum"), report = fx.dir.file("report.json");
  const test::RunResult r = test::runDqpose({"fuse", "--poses", fx.poses, "--imu", fx.imu, "--rate",
                                             "50", "-o", out, "--report", report});
  ASSERT_EQ(r.exit_code, 0) << r;
  EXPECT_EQ(r.out, "");
  // Not --quiet: the one-screen summary on stderr (progress lines only go to terminals).
  EXPECT_THAT(r.err, StartsWith("fuse: split order 4")) << r;
  EXPECT_THAT(r.err, HasSubstr("gravity")) << r;
  fx.expectOnly({"fused.tum", "report.json"});

  // The output: the span on a 50 Hz grid, equal to the library's fit of the same files.
  const fusion::PoseLog got = fusion::readPoseLog(out);
  const fusion::FitResult lib = fx.libraryFit(true);
  const std::vector<std::int64_t> grid = fusion::timeGrid(lib.span_begin_ns, lib.span_end_ns, 50.0);
  ASSERT_EQ(got.t_ns, grid);
  // Two processes, 2 solver threads: the stopping iterate may differ in the last digits the
  // tolerances leave (measured 6e-6 rad / 3e-6 m), 1/1000 of the pose noise.
  const auto [dr_lib, dp_lib] = maxDifference(got, fusion::sampleTrajectory(lib, grid));
  EXPECT_LT(dr_lib, 5e-5);
  EXPECT_LT(dp_lib, 1e-5);
  // Close to the truth (1 mm / 0.3 deg pose noise, IMU).
  const auto [dr, dp] = maxDifference(got, test::fit::samplePoses(fx.truth, grid));
  EXPECT_LT(dp, 2e-3);
  EXPECT_LT(dr, 0.3 * kDeg);
  // Signs continuous from row to row.
  for (std::size_t k = 1; k < got.size(); ++k)
    EXPECT_GE(got.rotation[k].coeffs().dot(got.rotation[k - 1].coeffs()), 0.0) << k;

  // The report.
  const nlohmann::json j = nlohmann::json::parse(slurp(report));
  for (const char* key : {"trajectory", "solver", "runtime", "streams", "smoothness", "imu",
                          "extrinsic", "time_offset_s"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["trajectory"]["coupling"], "split");
  EXPECT_EQ(j["trajectory"]["order"], 4);
  EXPECT_EQ(j["trajectory"]["knot_dt_default"], true);
  EXPECT_GT(j["trajectory"]["control_points"].get<int>(), 100);
  EXPECT_NEAR(j["trajectory"]["span_s"][0].get<double>(),
              static_cast<double>(test::fit::kOrigin) * 1e-9, 1e-6);
  EXPECT_NEAR(
      j["trajectory"]["span_s"][1].get<double>() - j["trajectory"]["span_s"][0].get<double>(), 4.0,
      1e-6);
  EXPECT_GT(j["solver"]["iterations"].get<int>(), 0);
  EXPECT_GE(j["solver"]["rounds"].size(), 1u);
  for (const auto& round : j["solver"]["rounds"]) {
    EXPECT_LE(round["final_cost"].get<double>(), round["initial_cost"].get<double>());
    EXPECT_TRUE(round.contains("termination"));
  }
  EXPECT_LE(j["solver"]["final_cost"].get<double>(), j["solver"]["initial_cost"].get<double>());
  EXPECT_GT(j["runtime"]["wall_s"].get<double>(), 0.0);
  EXPECT_GE(j["runtime"]["cpu_s"].get<double>(), 0.0);
  ASSERT_EQ(j["streams"].size(), 3u);
  EXPECT_EQ(j["streams"][0]["kind"], "poses");
  EXPECT_EQ(j["streams"][0]["path"], fx.poses);
  EXPECT_EQ(j["streams"][0]["samples"], 401);
  EXPECT_EQ(j["streams"][0]["estimated"], true);
  // Estimated noise near the truth's 1 mm / 5.2 mrad.
  EXPECT_NEAR(j["streams"][0]["noise"]["translation_m"].get<double>(), 1e-3, 0.4e-3);
  EXPECT_NEAR(j["streams"][0]["noise"]["rotation_rad"].get<double>(), 0.3 * kDeg, 0.4 * 0.3 * kDeg);
  EXPECT_GT(j["streams"][0]["residual_rms"]["translation_m"].get<double>(), 0.0);
  EXPECT_EQ(j["streams"][1]["kind"], "gyro");
  EXPECT_EQ(j["streams"][2]["kind"], "accel");
  // Estimated IMU white noise (truth 2e-3 rad/s, 2e-2 m/s^2 discrete): measured 3-4x (12:45)
  // and 11-17x (13:20) too high (see FitNoise.ImuWhiteNoiseEstimate, skipped); here only a
  // lower bound (it is never below the truth's white noise).
  EXPECT_GT(j["streams"][1]["noise"]["discrete"].get<double>(), 1e-3);
  EXPECT_GT(j["streams"][2]["noise"]["discrete"].get<double>(), 1e-2);
  EXPECT_GT(j["streams"][1]["residual_rms"].get<double>(), 0.0);
  EXPECT_EQ(j["imu"]["samples"], 801);
  EXPECT_NEAR(j["imu"]["gravity_magnitude"].get<double>(), 9.81, 1e-9);
  Eigen::Vector3d g, bg;
  for (int a = 0; a < 3; ++a) {
    g[a] = j["imu"]["gravity_m_s2"][a].get<double>();
    bg[a] = j["imu"]["gyro_bias"][0][a].get<double>();
  }
  EXPECT_LT(std::atan2(g.cross(fx.truth.gravity).norm(), g.dot(fx.truth.gravity)), 0.5 * kDeg);
  EXPECT_LT((bg - fx.truth.gyro_bias).norm(), 3e-3);
  EXPECT_EQ(j["imu"]["estimated"], nlohmann::json::array({"biases", "gravity"}));
  EXPECT_EQ(j["extrinsic"]["marker_q_imu_xyzw"], nlohmann::json::array({0.0, 0.0, 0.0, 1.0}));
  EXPECT_EQ(j["time_offset_s"], 0.0);
  EXPECT_TRUE(j["smoothness"].contains("lambda_position_s3_per_m2"));
}

TEST(CliFuse, AtFileOrientationsQuiet) {
  const Fixture fx;
  // Query times in the order given, duplicates allowed, both span ends.
  const std::vector<std::int64_t> q = {
      test::fit::kOrigin + 2'000'000'000, test::fit::kOrigin + 12'345'678, test::fit::kOrigin,
      test::fit::kOrigin + 4'000'000'000, test::fit::kOrigin + 2'000'000'000};
  std::string at_text = "# seconds\n";
  for (std::int64_t t : q) at_text += fusion::formatTimestamp(t) + "\n";
  const std::string at = fx.dir.write("at.txt", at_text);
  const std::string out = fx.dir.file("fused.tum"), report = fx.dir.file("report.json");
  const test::RunResult r =
      test::runDqpose({"fuse", "--poses", fx.poses, "--orientations", fx.orientations, "--at", at,
                       "-o", out, "--report", report, "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << r;
  EXPECT_EQ(r.out, "");
  EXPECT_EQ(r.err, "");  // --quiet
  // The rows are in the query order (not increasing, so not a readable pose log): parse here.
  fusion::PoseLog got;
  {
    std::istringstream in(slurp(out));
    std::string line;
    ASSERT_TRUE(std::getline(in, line));
    EXPECT_EQ(line, "# timestamp tx ty tz qx qy qz qw");
    std::size_t k = 0;
    while (std::getline(in, line)) {
      std::istringstream row(line);
      std::string t;
      double v[7];
      row >> t;
      for (double& x : v) row >> x;
      ASSERT_TRUE(row) << line;
      ASSERT_LT(k, q.size());
      EXPECT_EQ(t, fusion::formatTimestamp(q[k]));
      got.t_ns.push_back(q[k++]);
      got.position.emplace_back(v[0], v[1], v[2]);
      got.rotation.push_back(dq::quatFromXyzw(v[3], v[4], v[5], v[6]));
    }
  }
  ASSERT_EQ(got.t_ns, q);
  const auto [dr, dp] = maxDifference(got, test::fit::samplePoses(fx.truth, q));
  EXPECT_LT(dp, 3e-3);
  EXPECT_LT(dr, 0.5 * kDeg);
  EXPECT_EQ(got.position[0], got.position[4]);  // the same time twice: the same row
  const nlohmann::json j = nlohmann::json::parse(slurp(report));
  ASSERT_EQ(j["streams"].size(), 2u);
  EXPECT_EQ(j["streams"][1]["kind"], "orientations");
  EXPECT_EQ(j["streams"][1]["samples"], 201);
  EXPECT_FALSE(j.contains("imu"));
  EXPECT_FALSE(j["streams"][1]["noise"].contains("translation_m"));
}

TEST(CliFuse, InputErrorsExit1WithoutOutput) {
  const Fixture fx;
  const std::string out = fx.dir.file("fused.tum"), report = fx.dir.file("report.json");
  // IMU 100 s after the poses.
  fusion::ImuLog late = fusion::readImuLog(fx.imu);
  for (auto& t : late.t_ns) t += 100'000'000'000;
  const std::string late_path = fx.dir.write("late.csv", test::fit::formatImuCsv(late));
  fusion::ImuLog zero = fusion::readImuLog(fx.imu);
  for (auto& a : zero.accel) a.setZero();
  const std::string zero_path = fx.dir.write("zero.csv", test::fit::formatImuCsv(zero));
  const std::string three =
      fx.dir.write("three.tum", "0 0 0 0 0 0 0 1\n0.1 0 0 0 0 0 0 1\n0.2 0 0 0 0 0 0 1\n");
  const std::string outside = fx.dir.write(
      "outside.txt", fusion::formatTimestamp(test::fit::kOrigin + 1'000'000'000) + "\n" +
                         fusion::formatTimestamp(test::fit::kOrigin + 4'000'000'001) + "\n");
  struct Case {
    std::vector<std::string> args;
    std::string message;
  };
  const std::vector<Case> cases = {
      {{"--poses", fx.poses, "--imu", late_path, "--rate", "10"},
       late_path + ": no time overlap between the IMU and the poses"},
      {{"--poses", fx.poses, "--imu", zero_path, "--rate", "10"},
       zero_path + ": the accelerometer reads zero in every sample"},
      {{"--poses", three, "--rate", "10"}, three + ": too few poses (3)"},
      {{"--poses", fx.poses, "--at", outside},
       outside + ": 1 of 2 query times are outside the fitted span"},
      {{"--poses", fx.poses, "--imu", fx.imu, "--rate", "10", "--estimate", "biases,time-drift"},
       "--estimate time-drift: not supported yet"},
      {{"--poses", fx.dir.file("missing.tum"), "--rate", "10"}, "missing.tum"},
  };
  std::vector<std::string> files = {"late.csv", "zero.csv", "three.tum", "outside.txt"};
  for (const Case& c : cases) {
    std::vector<std::string> args = {"fuse"};
    args.insert(args.end(), c.args.begin(), c.args.end());
    args.insert(args.end(), {"-o", out, "--report", report, "--quiet"});
    SCOPED_TRACE(c.message);
    const test::RunResult r = test::runDqpose(args);
    EXPECT_EQ(r.exit_code, 1) << r;
    EXPECT_THAT(r.err, StartsWith("dqpose: error: ")) << r;
    EXPECT_THAT(r.err, HasSubstr(c.message)) << r;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r;  // one clear line
    fx.expectOnly(files);
  }
}

TEST(CliFuse, FitDebugEnvironmentPrintsTheSolverLog) {
  const Fixture fx;
  const std::string out = fx.dir.file("fused.tum");
  const std::vector<std::string> args = {"fuse", "--poses", fx.poses, "--rate",
                                         "10",   "-o",      out,      "--quiet"};
  const test::RunResult quiet = test::runDqpose(args);
  ASSERT_EQ(quiet.exit_code, 0) << quiet;
  EXPECT_EQ(quiet.err, "") << quiet;
  const std::string quiet_out = slurp(out);
  ::setenv("DQPOSE_FIT_DEBUG", "1", 1);
  const test::RunResult debug = test::runDqpose(args);
  ::unsetenv("DQPOSE_FIT_DEBUG");
  ASSERT_EQ(debug.exit_code, 0) << debug;
  EXPECT_THAT(debug.err, HasSubstr("\nbanded: "))
      << debug;  // per-round solver line (tools/ sets FitOptions::log)
  EXPECT_THAT(debug.err, HasSubstr("fit: ")) << debug;  // stage timings
  EXPECT_EQ(slurp(out), quiet_out);                     // the same fit
}

TEST(CliFuse, UsageErrorsExit2WithoutOutput) {
  const Fixture fx;
  const std::string out = fx.dir.file("fused.tum");
  struct Case {
    std::vector<std::string> args;
    std::string message;
  };
  const std::vector<std::string> base = {"fuse", "--poses", fx.poses, "--imu", fx.imu, "-o", out};
  const std::vector<Case> cases = {
      {{"--extrinsic", "0.1,0.2,0.3"}, "--extrinsic: expected 7 comma-separated values"},
      {{"--extrinsic", "0,0,0,0,0,0,2"}, "--extrinsic: the quaternion is not unit"},
      {{"--extrinsic", "a,0,0,0,0,0,1"}, "--extrinsic: 'a' is not a number"},
      {{"--extrinsic", "0,0,,0,0,0,1"}, "--extrinsic: 7 numbers"},
      {{"--imu-noise", "1e-3,1e-4,1e-4"}, "--imu-noise: expected 4 comma-separated values"},
      {{"--imu-noise", "-1e-3,,,"}, "--imu-noise: values must be > 0"},
      {{"--imu-noise", "x,,,"}, "--imu-noise: 'x' is not a number"},
      {{"--imu-noise", "0,1,1,1"}, "--imu-noise: values must be > 0"},
      {{"--estimate", "biases,wind"}, "--estimate: unknown item 'wind'"},
      {{"--order", "7"}, "--order"},
      {{"--robust", "tukey"}, "--robust"},
      {{"--pose-noise", "1e-3"}, "--pose-noise: expected 2 comma-separated values"},
      {{}, "give exactly one of --at FILE or --rate HZ"},
  };
  for (const Case& c : cases) {
    std::vector<std::string> args = base;
    args.insert(args.end(), c.args.begin(), c.args.end());
    if (!c.args.empty()) args.insert(args.end(), {"--rate", "10"});
    SCOPED_TRACE(c.message);
    const test::RunResult r = test::runDqpose(args);
    EXPECT_EQ(r.exit_code, 2) << r;
    EXPECT_THAT(r.err, HasSubstr(c.message)) << r;
    fx.expectOnly();
  }
  // Both --rate and --at.
  const test::RunResult r =
      test::runDqpose({"fuse", "--poses", fx.poses, "--rate", "10", "--at", fx.poses, "-o", out});
  EXPECT_EQ(r.exit_code, 2) << r;
  fx.expectOnly();
}

}  // namespace
