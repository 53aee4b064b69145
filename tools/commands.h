// One function per subcommand, each in its own tools/cmd_<name>.cpp. Each registers its
// options on `app` and a callback that parses nothing further and delegates to a library.
#pragma once

#include <CLI/CLI.hpp>

#include "dq/pose_interpolator.h"

#include <string>
#include <vector>

namespace dqpose::tools {

void addInterpCommand(CLI::App& app);
void addEvalCommand(CLI::App& app);
void addFuseCommand(CLI::App& app);
void addRenderCommand(CLI::App& app);

// Options shared by subcommands, and the names of the curve options (tools/cli_options.cpp).
/// The --method names ("nlerp", "slerp", "sclerp", "dlb", "squad", "bezier", "bspline"),
/// dq::kInterpolationMethods in order.
std::vector<std::string> interpolationMethodNames();
/// --order K (2..8) and --coupling split|dq of the bspline method (interp, render).
void addBsplineOptions(CLI::App& cmd, int* order, std::string* coupling);
/// The curve of --method / --order / --coupling (values checked by the options' validators);
/// throws CLI::ValidationError if --order or --coupling is given without --method bspline.
dq::PoseInterpolatorOptions curveOptions(const CLI::App& cmd, const std::string& method, int order,
                                         const std::string& coupling);

}  // namespace dqpose::tools
