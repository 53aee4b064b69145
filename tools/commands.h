// One function per subcommand, each in its own tools/cmd_<name>.cpp. Each registers its
// options on `app` and a callback that parses nothing further and delegates to a library.
#pragma once

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "dq/pose_interpolator.h"

namespace dqpose::tools {

void addInterpCommand(CLI::App& app);
void addEvalCommand(CLI::App& app);
void addFuseCommand(CLI::App& app);
void addRenderCommand(CLI::App& app);
void addPlotCommand(CLI::App& app);

/// The text of `dqpose --version` (tools/version.cpp): several lines, ends with '\n'.
std::string versionText();

// Options shared by subcommands, and the names of the curve options (tools/cli_options.cpp).
/// The --method names ("nlerp", "slerp", "sclerp", "dlb", "squad", "bezier", "bspline"),
/// dq::kInterpolationMethods in order.
std::vector<std::string> interpolationMethodNames();
/// The method of a --method name the validators checked, and the --method / --coupling names.
dq::InterpolationMethod interpolationMethodNamed(const std::string& name);
const char* interpolationMethodName(dq::InterpolationMethod method);
const char* poseCouplingName(dq::PoseCoupling coupling);
/// --order K (2..8) and --coupling split|dq of the bspline method (interp, render).
void addBsplineOptions(CLI::App& cmd, int* order, std::string* coupling);
/// The curve of --method / --order / --coupling (values checked by the options' validators);
/// throws CLI::ValidationError if --order or --coupling is given without --method bspline.
dq::PoseInterpolatorOptions curveOptions(const CLI::App& cmd, const std::string& method, int order,
                                         const std::string& coupling);

/// Prints each reader warning as "dqpose: warning: ..." on stderr, unless quiet.
void printWarnings(const std::vector<std::string>& warnings, bool quiet);

}  // namespace dqpose::tools
