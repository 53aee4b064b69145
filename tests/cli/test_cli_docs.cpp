// docs/cli.md stays true to the program: every option that `dqpose SUBCOMMAND --help` lists is
// documented in that subcommand's section.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <regex>
#include <string>
#include <vector>

#include "support/run_binary.h"
#include "support/test_paths.h"

using namespace dqpose;

namespace {

TEST(CliDocs, EveryOptionIsDocumented) {
  const std::string doc = test::slurp(test::sourceDir() + "/docs/cli.md");
  ASSERT_NE(doc, "<missing>");
  for (const std::string sub : {"interp", "eval", "fuse", "render", "plot"}) {
    SCOPED_TRACE(sub);
    const std::size_t begin = doc.find("\n## " + sub + "\n");
    ASSERT_NE(begin, std::string::npos) << "docs/cli.md has no section ## " << sub;
    const std::size_t end = doc.find("\n## ", begin + 4);
    const std::string section =
        doc.substr(begin, end == std::string::npos ? std::string::npos : end - begin);
    const test::RunResult r = test::runDqpose({sub, "--help"});
    ASSERT_EQ(r.exit_code, 0) << r;
    const std::regex option(R"(\n\s+(?:-[a-z],)?(--[a-z][a-z-]*))");
    int options = 0;
    for (std::sregex_iterator it(r.out.begin(), r.out.end(), option), stop; it != stop; ++it) {
      const std::string name = (*it)[1];
      if (name == "--help") continue;
      ++options;
      EXPECT_NE(section.find("`" + name), std::string::npos)
          << name << " is not documented in docs/cli.md ## " << sub;
    }
    EXPECT_GE(options, 3);
  }
}

}  // namespace
