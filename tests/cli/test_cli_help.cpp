// The top level of the command line: --version, `help`, unknown arguments named before missing
// ones, and help texts without doubled type names ("--size WxH:WxH") or project jargon.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <regex>
#include <string>
#include <vector>

#include "support/run_binary.h"

using namespace dqpose;

namespace {

using ::testing::HasSubstr;
using ::testing::Not;
using ::testing::StartsWith;

const std::vector<std::string> kSubcommands = {"interp", "eval", "fuse", "render", "plot"};

TEST(CliHelp, VersionNamesTheBuildAndEveryLibrary) {
  const test::RunResult r = test::runDqpose({"--version"});
  ASSERT_EQ(r.exit_code, 0) << r;
  EXPECT_EQ(r.err, "");
  EXPECT_TRUE(std::regex_search(r.out, std::regex(R"(^dqpose \d+\.\d+\.\d+\n)"))) << r.out;
  // A hash from git (12 hex digits, maybe "-dirty") or the tarball fallback.
  EXPECT_TRUE(std::regex_search(
      r.out, std::regex(R"(\n  git +([0-9a-f]{12}(-dirty)?|unknown \(no git checkout\)) )")))
      << r.out;
  for (const char* library : {"Eigen", "Ceres", "Embree", "assimp", "OpenImageIO"}) {
    EXPECT_TRUE(
        std::regex_search(r.out, std::regex(std::string("\n  ") + library + R"( +\d+\.\d+\.\d+)")))
        << library << " in\n"
        << r.out;
  }
  // OpenImageIO's version comes from the plugin the program would write images with.
  EXPECT_THAT(r.out, HasSubstr("libdqpose_oiio.so)")) << r.out;
}

TEST(CliHelp, HelpSubcommandPrintsTheSameAsDashDashHelp) {
  const test::RunResult top = test::runDqpose({"help"});
  EXPECT_EQ(top.exit_code, 0) << top;
  EXPECT_EQ(top.out, test::runDqpose({"--help"}).out);
  EXPECT_THAT(top.out, HasSubstr("Usage: dqpose ")) << top;
  for (const std::string& sub : kSubcommands) {
    SCOPED_TRACE(sub);
    const test::RunResult r = test::runDqpose({"help", sub});
    EXPECT_EQ(r.exit_code, 0) << r;
    EXPECT_EQ(r.out, test::runDqpose({sub, "--help"}).out);
    EXPECT_THAT(r.out, HasSubstr("Usage: dqpose " + sub)) << r;
  }
  const test::RunResult bad = test::runDqpose({"help", "frobnicate"});
  EXPECT_EQ(bad.exit_code, 2) << bad;
  EXPECT_THAT(bad.err, StartsWith("dqpose: error: ")) << bad;
  EXPECT_THAT(bad.err, HasSubstr("frobnicate")) << bad;
}

TEST(CliHelp, NoSubcommandPointsToTheList) {
  const test::RunResult r = test::runDqpose({});
  EXPECT_EQ(r.exit_code, 2) << r;
  EXPECT_THAT(r.err, HasSubstr("dqpose --help")) << r;
}

TEST(CliHelp, UnknownArgumentIsNamedBeforeMissingRequiredOptions) {
  // interp FILE --bogus: --method and --at/--rate are missing too, but --bogus is the mistake.
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"interp", "poses.tum", "--bogus"},
        {"eval", "--bogus"},
        {"fuse", "--bogus", "1"},
        {"render", "--trajectory", "t.tum", "--bogus"},
        {"plot", "--bogus"},
        {"--bogus"}}) {
    SCOPED_TRACE(args[0]);
    const test::RunResult r = test::runDqpose(args);
    EXPECT_EQ(r.exit_code, 2) << r;
    EXPECT_THAT(r.err, StartsWith("dqpose: error: ")) << r;
    EXPECT_THAT(r.err, HasSubstr("--bogus")) << r;
    EXPECT_THAT(r.err, Not(HasSubstr("is required"))) << r;
  }
}

TEST(CliHelp, HelpTextsHaveNoDoubledTypeNamesOrJargon) {
  // CLI11 appends a validator's name to the option's type name: "--size WxH:WxH".
  const std::regex doubled(R"((^|[\s,])-{1,2}[a-z-]+ ([^\s:]+):\2(\s|$))");
  for (const std::string& sub : kSubcommands) {
    SCOPED_TRACE(sub);
    const test::RunResult r = test::runDqpose({sub, "--help"});
    ASSERT_EQ(r.exit_code, 0) << r;
    std::smatch m;
    EXPECT_FALSE(std::regex_search(r.out, m, doubled)) << m.str(0);
    EXPECT_THAT(r.out, Not(HasSubstr("issue")));
    EXPECT_THAT(r.out, Not(HasSubstr("TEXT:")));  // every option names what it takes
  }
}

TEST(CliHelp, RenderTimesAreInSeconds) {
  const test::RunResult r = test::runDqpose({"render", "--help"});
  ASSERT_EQ(r.exit_code, 0) << r;
  EXPECT_TRUE(std::regex_search(r.out, std::regex(R"(--start SECONDS +time of frame 0 \[s\])")))
      << r.out;
  EXPECT_TRUE(std::regex_search(r.out, std::regex(R"(--end SECONDS +last time shown \[s\])")))
      << r.out;
  EXPECT_THAT(r.out, Not(HasSubstr("time unit")));
}

}  // namespace
