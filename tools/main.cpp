// dqpose: the command line. Parses (CLI11) and delegates; errors become
// "dqpose: error: ..." on stderr with exit 1 (runtime / input) or 2 (usage).
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <exception>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "tools/commands.h"

namespace {

/// `dqpose help [SUBCOMMAND]` is `dqpose --help` or `dqpose SUBCOMMAND --help`: the subcommand
/// is registered for the listing, and its arguments are rewritten before parsing (CLI11's own
/// help of a subcommand is that of the subcommand being parsed, here `help` itself).
void addHelpCommand(CLI::App& app) {
  app.add_subcommand("help", "print this help, or a subcommand's: dqpose help SUBCOMMAND")
      ->allow_extras();
}

/// argv with `help [SUBCOMMAND]` in first place rewritten as above; an unknown SUBCOMMAND is
/// left for the parser to report.
std::vector<std::string> rewriteHelp(const CLI::App& app, int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty() || args[0] != "help") return args;
  if (args.size() == 1) return {"--help"};
  for (const CLI::App* sub : app.get_subcommands({})) {
    if (sub->get_name() == args[1] && args[1] != "help") return {args[1], "--help"};
  }
  return {args[1]};
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"dqpose: 6D pose logs to smooth, accurate trajectories and pictures of them",
               "dqpose"};
  app.require_subcommand(1);
  app.set_version_flag(
      "--version",
      [] {
        std::string text = dqpose::tools::versionText();
        if (!text.empty() && text.back() == '\n') text.pop_back();  // CLI11 adds one
        return text;
      },
      "print the version, the git commit and the libraries' versions, and exit");
  dqpose::tools::addInterpCommand(app);
  dqpose::tools::addEvalCommand(app);
  dqpose::tools::addFuseCommand(app);
  dqpose::tools::addRenderCommand(app);
  dqpose::tools::addPlotCommand(app);
  addHelpCommand(app);
  try {
    std::vector<std::string> args = rewriteHelp(app, argc, argv);
    std::reverse(args.begin(), args.end());  // CLI11 takes them last first
    app.parse(args);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // CLI11 checks required options before it reports unknown arguments: name a mistyped or
    // unknown argument first, it is usually why a required option seems missing.
    const std::vector<std::string> unknown = app.remaining(true);
    if (!unknown.empty() && dynamic_cast<const CLI::ExtrasError*>(&e) == nullptr) {
      std::fprintf(stderr, "dqpose: error: %s\n", CLI::ExtrasError(unknown).what());
    } else if (app.get_subcommands().empty()) {
      std::fprintf(stderr, "dqpose: error: %s (dqpose --help lists the subcommands)\n", e.what());
    } else {
      std::fprintf(stderr, "dqpose: error: %s\n", e.what());
    }
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "dqpose: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
