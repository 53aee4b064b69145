// Command-line contract shared by every subcommand (DESIGN.md): --help exits 0, usage errors
// exit 2 with "dqpose: error: ", unknown subcommands are usage errors.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "support/run_binary.h"

using namespace dqpose;

namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;

const std::vector<std::string> kSubcommands = {"interp", "eval", "fuse", "render"};

/// True while a subcommand is still the lead's placeholder (it accepts any argument).
bool isPlaceholder(const std::string& sub) {
  return test::runDqpose({sub, "--help"}).out.find("not implemented yet") != std::string::npos;
}

TEST(CliCommon, TopLevelHelpListsEverySubcommand) {
  const test::RunResult r = test::runDqpose({"--help"});
  EXPECT_EQ(r.exit_code, 0) << r;
  for (const std::string& sub : kSubcommands) EXPECT_THAT(r.out, HasSubstr(sub)) << r;
}

TEST(CliCommon, EverySubcommandHasHelp) {
  for (const std::string& sub : kSubcommands) {
    SCOPED_TRACE(sub);
    const test::RunResult r = test::runDqpose({sub, "--help"});
    EXPECT_EQ(r.exit_code, 0) << r;
    EXPECT_THAT(r.out, HasSubstr("Usage:")) << r;
    EXPECT_THAT(r.out, HasSubstr(sub)) << r;
    EXPECT_EQ(r.err, "");
  }
}

TEST(CliCommon, MissingOrUnknownSubcommandIsAUsageError) {
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{}, {"frobnicate"}, {"--no-such-flag"}}) {
    const test::RunResult r = test::runDqpose(args);
    EXPECT_EQ(r.exit_code, 2) << r;
    EXPECT_THAT(r.err, StartsWith("dqpose: error: ")) << r;
    EXPECT_EQ(r.out, "") << r;
  }
}

TEST(CliCommon, UnknownOptionOrMissingArgumentsAreUsageErrors) {
  int checked = 0;
  for (const std::string& sub : kSubcommands) {
    SCOPED_TRACE(sub);
    if (isPlaceholder(sub)) continue;  // checked automatically once the subcommand lands
    ++checked;
    for (const std::vector<std::string>& args :
         {std::vector<std::string>{sub}, {sub, "--definitely-not-an-option"}}) {
      const test::RunResult r = test::runDqpose(args);
      EXPECT_EQ(r.exit_code, 2) << r;
      EXPECT_THAT(r.err, StartsWith("dqpose: error: ")) << r;
    }
  }
  EXPECT_GE(checked, 1);  // eval at least
}

}  // namespace
