// `dqpose interp` end to end, one process per case: every method (and both B-spline couplings)
// on a slice of the real mocap
// with flipped quaternion signs, resampled at the timestamps of a EuRoC CSV (integer ns,
// w-first), must print exactly what the library computes from the unflipped log; --rate to
// standard output; out-of-span refused with FILE:LINE and no output (or clamped); usage errors.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "dq/pose_interpolator.h"
#include "fusion/interp/interp.h"
#include "fusion/io/pose_log.h"
#include "support/interpolation_names.h"
#include "support/run_binary.h"
#include "support/test_paths.h"

using namespace dqpose;

namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;

const std::string kMocap = test::testDataDir() + "/mocap2gt/real/mocap_data.txt";

/// 3 s of the real mocap thinned to 30 Hz (keys), the same with every other sign flipped
/// (written as TUM), and the 300 Hz rows in between as a EuRoC CSV (the query file).
struct Fixture {
  test::ScratchDir dir;
  fusion::PoseLog keys;
  std::string flipped_path, euroc_path;
  std::vector<std::int64_t> queries;

  Fixture() {
    const fusion::PoseLog all = fusion::readPoseLog(kMocap);
    keys.path = "keys";
    fusion::PoseLog flipped;
    std::string euroc = "#timestamp [ns],p_x,p_y,p_z,q_w,q_x,q_y,q_z\n";
    char buf[256];
    for (std::size_t i = 6000; i <= 6900; ++i) {
      if (i % 10 == 0) {
        keys.t_ns.push_back(all.t_ns[i]);
        keys.rotation.push_back(all.rotation[i]);
        keys.position.push_back(all.position[i]);
        flipped.t_ns.push_back(all.t_ns[i]);
        flipped.rotation.push_back(i % 20 == 0 ? dq::negated(all.rotation[i]) : all.rotation[i]);
        flipped.position.push_back(all.position[i]);
      } else {
        const Eigen::Quaterniond& q = all.rotation[i];
        std::snprintf(buf, sizeof(buf), "%lld,%.9f,%.9f,%.9f,%.9f,%.9f,%.9f,%.9f\n",
                      static_cast<long long>(all.t_ns[i]), all.position[i].x(), all.position[i].y(),
                      all.position[i].z(), q.w(), q.x(), q.y(), q.z());
        euroc += buf;
        queries.push_back(all.t_ns[i]);
      }
    }
    flipped_path = dir.file("flipped.tum");
    fusion::writeTum(flipped_path, flipped);
    euroc_path = dir.write("query.csv", euroc);
  }
};

using test::slurp;

fusion::InterpOptions options(dq::InterpolationMethod m, int order = 4) {
  fusion::InterpOptions o;
  o.curve.method = m;
  o.curve.order = order;
  return o;
}

TEST(CliInterp, EveryMethodEqualsTheLibraryAtAnotherLogsTimestamps) {
  const Fixture fx;
  // Every method once; the B-spline split at order 5 and coupled at order 4.
  std::vector<fusion::InterpOptions> runs;
  for (dq::InterpolationMethod m : dq::kInterpolationMethods) {
    runs.push_back(options(m, m == dq::InterpolationMethod::kBSpline ? 5 : 4));
  }
  runs.push_back(options(dq::InterpolationMethod::kBSpline, 4));
  runs.back().curve.coupling = dq::PoseCoupling::kDualQuaternion;
  for (const fusion::InterpOptions& o : runs) {
    const std::string name = test::methodName(o.curve.method);
    const bool spline = o.curve.method == dq::InterpolationMethod::kBSpline;
    const std::string coupling = test::couplingName(o.curve.coupling);
    SCOPED_TRACE(name + " " + coupling);
    const std::string out = fx.dir.file(name + coupling + ".tum");
    std::vector<std::string> args = {
        "interp", fx.flipped_path, "--at", fx.euroc_path, "--method", name, "-o", out};
    if (spline)
      args.insert(args.end(), {"--order", std::to_string(o.curve.order), "--coupling", coupling});
    const test::RunResult r = test::runDqpose(args);
    ASSERT_EQ(r.exit_code, 0) << r;
    EXPECT_EQ(r.out, "") << r;
    EXPECT_EQ(r.err, "") << r;  // the summary goes to terminals only
    ASSERT_EQ(slurp(out), fusion::formatTum(fusion::interpolateLog(fx.keys, fx.queries, o)));
  }
}

TEST(CliInterp, RateToStandardOutput) {
  const Fixture fx;
  const test::RunResult r =
      test::runDqpose({"interp", fx.flipped_path, "--rate", "47", "--method", "sclerp", "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << r;
  EXPECT_EQ(r.err, "");
  const std::vector<std::int64_t> grid = fusion::spanGrid(fx.keys, 47.0);
  EXPECT_EQ(r.out, fusion::formatTum(fusion::interpolateLog(
                       fx.keys, grid, options(dq::InterpolationMethod::kSclerp))));
  EXPECT_THAT(r.out, StartsWith("# timestamp tx ty tz qx qy qz qw\n"));
}

TEST(CliInterp, OutsideTheSpanRefusedWithoutOutputOrClamped) {
  const Fixture fx;
  const std::string late = fusion::formatTimestamp(fx.keys.t_ns.back() + 1000000);
  const std::string inside = fusion::formatTimestamp(fx.keys.t_ns[3]);
  const std::string at = fx.dir.write("at.txt", "# t\n" + inside + "\n" + late + "\n");
  const std::string out = fx.dir.file("out.tum");
  const test::RunResult r =
      test::runDqpose({"interp", fx.flipped_path, "--at", at, "--method", "squad", "-o", out});
  EXPECT_EQ(r.exit_code, 1) << r;
  EXPECT_THAT(r.err,
              StartsWith("dqpose: error: " + at + ":3: time " + late + " s is outside the span ["))
      << r;
  EXPECT_THAT(r.err, HasSubstr("use --clamp")) << r;
  EXPECT_FALSE(std::filesystem::exists(out));
  EXPECT_EQ(fx.dir.list(), (std::vector<std::string>{"at.txt", "flipped.tum", "query.csv"}));

  const test::RunResult c = test::runDqpose(
      {"interp", fx.flipped_path, "--at", at, "--method", "squad", "--clamp", "-o", out});
  ASSERT_EQ(c.exit_code, 0) << c;
  fusion::InterpOptions clamp = options(dq::InterpolationMethod::kSquad);
  clamp.clamp = true;
  const std::vector<std::int64_t> times = {fx.keys.t_ns[3], fx.keys.t_ns.back() + 1000000};
  EXPECT_EQ(slurp(out), fusion::formatTum(fusion::interpolateLog(fx.keys, times, clamp)));
}

// Issue 12, defect 5: keys exactly 180 degrees apart, and a key 1 ns after the previous one.
TEST(CliInterp, SquadRefusesKeysHalfATurnApartAndBezierInterpolatesThem) {
  test::ScratchDir dir;
  std::string keys = "# t tx ty tz qx qy qz qw\n";
  for (int i = 0; i <= 20; ++i)
    keys += fusion::formatTimestamp(100000000LL * i) +
            (i % 2 ? " 0 0 0 1 0 0 0\n" : " 0 0 0 0 0 0 1\n");
  const std::string log = dir.write("flip.tum", keys);
  const std::string out = dir.file("out.tum");
  const test::RunResult squad =
      test::runDqpose({"interp", log, "--rate", "1000", "--method", "squad", "-o", out});
  EXPECT_EQ(squad.exit_code, 1) << squad;
  EXPECT_THAT(squad.err, StartsWith("dqpose: error: " + log +
                                    ": SQUAD is undefined between keyframes 1 and 2"))
      << squad;
  EXPECT_FALSE(std::filesystem::exists(out));
  const test::RunResult bezier =
      test::runDqpose({"interp", log, "--rate", "1000", "--method", "bezier", "-o", out});
  ASSERT_EQ(bezier.exit_code, 0) << bezier;
  const fusion::PoseLog result = fusion::readPoseLog(out);
  ASSERT_EQ(result.size(), 2001u);
  for (const Eigen::Quaterniond& q : result.rotation) EXPECT_NEAR(q.norm(), 1.0, 1e-12);
}

TEST(CliInterp, CubicMethodsStayNearTheDataNextToAKeyOneNanosecondAfterAnother) {
  // Keys within 1.1 m; the Bessel tangent of the 1 ns interval used to throw squad and bezier
  // out to 1e7 m. The tangent limit keeps every handle within the adjacent chords.
  test::ScratchDir dir;
  std::string keys = "# t tx ty tz qx qy qz qw\n";
  std::int64_t t = 0;
  for (int i = 0; i < 12; ++i) {
    t += i == 6 ? 1 : 100000000;
    const Eigen::Quaterniond q(Eigen::AngleAxisd(0.2 * i, Eigen::Vector3d::UnitZ()));
    keys += fusion::formatTimestamp(t) + " " + std::to_string(std::sin(i)) + " " +
            std::to_string(std::cos(i)) + " " + std::to_string(0.1 * i) + " 0 0 " +
            std::to_string(q.z()) + " " + std::to_string(q.w()) + "\n";
  }
  const std::string log = dir.write("ns.tum", keys);
  for (const char* method : {"squad", "bezier"}) {
    SCOPED_TRACE(method);
    const std::string out = dir.file(std::string(method) + ".tum");
    const test::RunResult r =
        test::runDqpose({"interp", log, "--rate", "1000", "--method", method, "-o", out});
    ASSERT_EQ(r.exit_code, 0) << r;
    double reach = 0.0;
    for (const Eigen::Vector3d& p : fusion::readPoseLog(out).position)
      reach = std::max(reach, p.cwiseAbs().maxCoeff());
    EXPECT_LT(reach, 2.0);  // the data's largest coordinate is 1.1 m; the base reached 1.0e7 m
  }
}

TEST(CliInterp, UsageErrorsExit2) {
  const Fixture fx;
  const test::RunResult order = test::runDqpose(
      {"interp", fx.flipped_path, "--rate", "10", "--method", "slerp", "--order", "5"});
  EXPECT_EQ(order.exit_code, 2) << order;
  EXPECT_EQ(order.err, "dqpose: error: --order and --coupling apply to --method bspline only\n");
  const test::RunResult neither =
      test::runDqpose({"interp", fx.flipped_path, "--method", "bspline"});
  EXPECT_EQ(neither.exit_code, 2) << neither;
  EXPECT_EQ(neither.err, "dqpose: error: give exactly one of --at FILE or --rate HZ\n");
  EXPECT_EQ(neither.out, "");
  // Method and coupling names are exact (tools/cli_options.cpp): no case folding, no aliases.
  for (const std::vector<std::string>& bad : {std::vector<std::string>{"--method", "Slerp"},
                                              {"--method", ""},
                                              {"--method", "bspline", "--coupling", "coupled"}}) {
    std::vector<std::string> args = {"interp", fx.flipped_path, "--rate", "10"};
    args.insert(args.end(), bad.begin(), bad.end());
    const test::RunResult r = test::runDqpose(args);
    EXPECT_EQ(r.exit_code, 2) << r;
    EXPECT_EQ(r.out, "") << r;
  }
}

}  // namespace
