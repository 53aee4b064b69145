// FitResult::status, FitOptions::log and the one coupling enum (issue 14 item 3):
//  - a solver failure (residuals that overflow at the start point: positions of 1e160 m) is a
//    result, status kSolverFailed with the solver's message, not an exception; a good fit is kOk;
//  - the library prints nothing itself: with FitOptions::log set the stage timings, the banded
//    solver's per-round line, or Ceres' per-iteration lines and full report go to the callback;
//    without it (and without progress) nothing reaches stderr;
//  - fusion::Coupling is dq::PoseCoupling.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <type_traits>
#include <vector>

#include "dq/pose_coupling.h"
#include "fusion/fit/fit.h"
#include "fusion/fit_synthetic.h"

using namespace dqpose;

namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;

static_assert(std::is_same_v<fusion::Coupling, dq::PoseCoupling>, "one coupling enum");

using Small = test::fit::SmallFit;

bool anyStartsWith(const std::vector<std::string>& lines, const std::string& prefix) {
  return std::any_of(lines.begin(), lines.end(),
                     [&](const std::string& l) { return l.rfind(prefix, 0) == 0; });
}

TEST(FitStatus, OverflowingResidualsAreASolverFailureResultNotAnException) {
  for (fusion::FitSolver solver : {fusion::FitSolver::kBanded, fusion::FitSolver::kCeres}) {
    SCOPED_TRACE(solver == fusion::FitSolver::kBanded ? "banded" : "ceres");
    Small s;
    // 1e160 m: every squared residual overflows to inf at the start point (inputs are finite,
    // so they pass the input checks).
    for (std::size_t i = 0; i < s.in.streams[0].log.size(); ++i)
      s.in.streams[0].log.position[i].x() = 1e160 * (i % 2 == 0 ? 1.0 : -1.0);
    s.o.solver = solver;
    fusion::FitResult r;
    ASSERT_NO_THROW(r = fusion::fitTrajectory(s.in, s.o));
    EXPECT_EQ(r.status, fusion::FitStatus::kSolverFailed);
    EXPECT_FALSE(r.status_message.empty());
    EXPECT_EQ(r.trajectory, nullptr);
    if (solver == fusion::FitSolver::kBanded) {
      EXPECT_THAT(r.status_message, HasSubstr("could not be evaluated at the initial point"))
          << r.status_message;
    }
  }
}

TEST(FitStatus, AGoodFitIsOkAndSilentWithoutCallbacks) {
  Small s;
  testing::internal::CaptureStderr();
  testing::internal::CaptureStdout();
  const fusion::FitResult r = fusion::fitTrajectory(s.in, s.o);
  const std::string err = testing::internal::GetCapturedStderr();
  const std::string out = testing::internal::GetCapturedStdout();
  EXPECT_EQ(r.status, fusion::FitStatus::kOk);
  EXPECT_TRUE(r.status_message.empty());
  ASSERT_NE(r.trajectory, nullptr);
  EXPECT_EQ(err, "");
  EXPECT_EQ(out, "");
}

TEST(FitLog, BandedSolverLinesGoToTheCallback) {
  Small s;
  std::vector<std::string> lines;
  s.o.log = [&](const std::string& l) { lines.push_back(l); };
  testing::internal::CaptureStderr();
  const fusion::FitResult r = fusion::fitTrajectory(s.in, s.o);
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
  EXPECT_EQ(r.status, fusion::FitStatus::kOk);
  EXPECT_TRUE(anyStartsWith(lines, "fit: ")) << ::testing::PrintToString(lines);  // stage timings
  EXPECT_TRUE(anyStartsWith(lines, "banded: ")) << ::testing::PrintToString(lines);  // per round
  EXPECT_TRUE(anyStartsWith(lines, "fit: round 1: ")) << ::testing::PrintToString(lines);
  for (const std::string& l : lines) EXPECT_EQ(l.find('\n'), std::string::npos) << l;
  // With a progress callback too, the round lines go there instead (not twice).
  std::vector<std::string> progress;
  lines.clear();
  s.o.progress = [&](const std::string& l) { progress.push_back(l); };
  fusion::fitTrajectory(s.in, s.o);
  EXPECT_TRUE(anyStartsWith(progress, "round 1: "));
  EXPECT_FALSE(anyStartsWith(lines, "fit: round 1: "));
  EXPECT_TRUE(anyStartsWith(lines, "banded: "));
}

TEST(FitLog, CeresIterationsAndReportGoToTheCallback) {
  Small s;
  s.o.solver = fusion::FitSolver::kCeres;
  std::vector<std::string> lines;
  s.o.log = [&](const std::string& l) { lines.push_back(l); };
  testing::internal::CaptureStderr();
  testing::internal::CaptureStdout();
  const fusion::FitResult r = fusion::fitTrajectory(s.in, s.o);
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
  EXPECT_EQ(testing::internal::GetCapturedStdout(), "");
  EXPECT_EQ(r.status, fusion::FitStatus::kOk);
  EXPECT_TRUE(anyStartsWith(lines, "ceres: iter   0 ")) << ::testing::PrintToString(lines);
  EXPECT_TRUE(std::any_of(lines.begin(), lines.end(), [](const std::string& l) {
    return l.find("Solver Summary") != std::string::npos;
  }));
}

}  // namespace
