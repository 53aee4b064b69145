// `dqpose eval --errors` and `dqpose plot` end to end: the per-pose CSV agrees with eval's own
// statistics, a figure is drawn from logs and from the CSV (skipped with a message without
// gnuplot), and bad output names, no input and a missing gnuplot are clear errors with no file.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "fusion/eval/pose_errors.h"
#include "fusion/io/pose_log.h"
#include "render/plot/gnuplot.h"
#include "support/run_binary.h"
#include "support/test_paths.h"

using namespace dqpose;

namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;

const std::string kMocap = test::testDataDir() + "/mocap2gt/real/mocap_data.txt";

/// 4 s of the real mocap as the reference and its 30 Hz keyframes (every 10th row).
struct Slice {
  test::ScratchDir dir;
  std::string ref, keys;
  Slice() {
    const fusion::PoseLog all = fusion::readPoseLog(kMocap);
    fusion::PoseLog r, k;
    for (std::size_t i = 6000; i < 7200; ++i) {
      fusion::PoseLog& to = i % 10 == 0 ? k : r;
      to.t_ns.push_back(all.t_ns[i]);
      to.rotation.push_back(all.rotation[i]);
      to.position.push_back(all.position[i]);
    }
    ref = dir.file("ref.tum");
    keys = dir.file("keys.tum");
    fusion::writeTum(ref, r);
    fusion::writeTum(keys, k);
  }
};

TEST(CliEvalErrors, CsvRowsAgreeWithTheStatistics) {
  Slice s;
  const std::string est = s.dir.file("slerp.tum"), csv = s.dir.file("errors.csv");
  ASSERT_EQ(
      test::runDqpose({"interp", s.keys, "--at", s.ref, "--method", "slerp", "--clamp", "-o", est})
          .exit_code,
      0);
  const test::RunResult r =
      test::runDqpose({"eval", "--ref", s.ref, "--est", est, "--json", "--errors", csv});
  ASSERT_EQ(r.exit_code, 0) << r;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  const fusion::PoseErrorTable table = fusion::readPoseErrorsCsv(csv);
  ASSERT_EQ(table.rows.size(), j["matched"].get<std::size_t>());
  double sse_t = 0, sse_r = 0, rpe_sse = 0;
  std::size_t pairs = 0;
  for (const fusion::PoseErrorRow& row : table.rows) {
    sse_t += row.ape_translation_m * row.ape_translation_m;
    sse_r += row.ape_rotation_deg * row.ape_rotation_deg;
    if (row.rpe_end_ns) {
      ++pairs;
      rpe_sse += row.rpe_translation_m * row.rpe_translation_m;
      EXPECT_NEAR(static_cast<double>(*row.rpe_end_ns - row.t_ns) * 1e-9, 1.0,
                  0.001);  // --delta 1 s, max-dt 1 ms
    }
  }
  const double n = static_cast<double>(table.rows.size());
  EXPECT_NEAR(std::sqrt(sse_t / n), j["ape"]["translation_m"]["rmse"].get<double>(), 1e-15);
  EXPECT_NEAR(std::sqrt(sse_r / n), j["ape"]["rotation_deg"]["rmse"].get<double>(), 1e-12);
  EXPECT_EQ(pairs, j["rpe"]["pairs"].get<std::size_t>());
  EXPECT_NEAR(rpe_sse, j["rpe"]["translation_m"]["sse"].get<double>(), 1e-15);
  EXPECT_GT(sse_t, 0.0);
}

TEST(CliEvalErrors, UnwritableCsvIsAnErrorWithNoStatistics) {
  Slice s;
  const test::RunResult r = test::runDqpose(
      {"eval", "--ref", s.ref, "--est", s.ref, "--errors", s.dir.file("no/such/dir/e.csv")});
  EXPECT_EQ(r.exit_code, 1) << r;
  EXPECT_THAT(r.err, HasSubstr("e.csv: cannot write")) << r;
  EXPECT_EQ(r.out, "");
}

TEST(CliPlot, DrawsLogsAndErrorTables) {
  if (!render::plot::findGnuplot())
    GTEST_SKIP() << "gnuplot is not installed (Debian: gnuplot-nox): no figure made";
  Slice s;
  const std::string est = s.dir.file("bspline.tum"), csv = s.dir.file("errors.csv");
  ASSERT_EQ(test::runDqpose(
                {"interp", s.keys, "--at", s.ref, "--method", "bspline", "--clamp", "-o", est})
                .exit_code,
            0);
  ASSERT_EQ(test::runDqpose({"eval", "--ref", s.ref, "--est", est, "--errors", csv}).exit_code, 0);
  const test::RunResult r = test::runDqpose({"plot", est, "--raw", s.keys, "--ref", s.ref, "-o",
                                             s.dir.file("fig.png"), "--width", "900"});
  EXPECT_EQ(r.exit_code, 0) << r;
  // The keyframes sit between the reference's times: named in a warning, not an error.
  EXPECT_THAT(r.err, HasSubstr("dqpose: warning: keys: no errors against the reference")) << r;
  EXPECT_EQ(test::slurp(s.dir.file("fig.png")).substr(0, 8), "\x89PNG\r\n\x1a\n");
  const test::RunResult e =
      test::runDqpose({"plot", "--errors", csv, "-o", s.dir.file("errors.svg"), "-q"});
  EXPECT_EQ(e.exit_code, 0) << e;
  EXPECT_EQ(e.err, "");
  EXPECT_THAT(test::slurp(s.dir.file("errors.svg")), HasSubstr("APE translation"));
}

TEST(CliPlot, UsageAndRuntimeErrors) {
  Slice s;
  const std::vector<std::string> before = s.dir.list();
  struct Case {
    std::vector<std::string> args;
    int exit_code;
    std::string message;
  };
  const std::vector<Case> cases = {
      {{"plot", "-o", s.dir.file("a.png")}, 2, "nothing to plot"},
      {{"plot", s.ref, "-o", s.dir.file("a.jpg")}, 2, ".png, .svg or .pdf"},
      {{"plot", s.ref}, 2, "--output is required"},
      {{"plot", s.ref, "--start", "x", "-o", s.dir.file("a.png")},
       2,
       "'x' is not a number of seconds"},
      {{"plot", s.dir.file("missing.tum"), "-o", s.dir.file("a.png")}, 1, "missing.tum"},
      {{"plot", "--errors", s.ref, "-o", s.dir.file("a.png")}, 1, "not a per-pose error table"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.message);
    const test::RunResult r = test::runDqpose(c.args);
    EXPECT_EQ(r.exit_code, c.exit_code) << r;
    EXPECT_THAT(r.err, StartsWith("dqpose: error: ")) << r;
    EXPECT_THAT(r.err, HasSubstr(c.message)) << r;
  }
  ::setenv("DQPOSE_GNUPLOT", "/nonexistent/gnuplot", 1);
  const test::RunResult r = test::runDqpose({"plot", s.ref, "-o", s.dir.file("a.png")});
  ::unsetenv("DQPOSE_GNUPLOT");
  EXPECT_EQ(r.exit_code, 1) << r;
  EXPECT_THAT(r.err, HasSubstr("gnuplot not found")) << r;
  EXPECT_EQ(s.dir.list(), before);  // no figure, no temporary
}

}  // namespace
