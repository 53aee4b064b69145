// One function per subcommand, each in its own tools/cmd_<name>.cpp. Each registers its
// options on `app` and a callback that parses nothing further and delegates to a library.
#pragma once

#include <CLI/CLI.hpp>

#include "dq/pose_interpolator.h"

#include <cstdint>
#include <string>
#include <vector>

namespace dqpose::tools {

void addInterpCommand(CLI::App& app);
void addEvalCommand(CLI::App& app);
void addFuseCommand(CLI::App& app);
void addRenderCommand(CLI::App& app);
void addPlotCommand(CLI::App& app);

/// The text of `dqpose --version` (tools/version.cpp): several lines, ends with '\n'.
std::string versionText();

// Options shared by subcommands (tools/cli_options.cpp).
/// The --method names, dq::kInterpolationMethods in order.
std::vector<std::string> interpolationMethodNames();
/// --order K (2..8) and --coupling split|dq of the bspline method (interp, render).
void addBsplineOptions(CLI::App& cmd, int* order, std::string* coupling);
/// The curve of --method / --order / --coupling (values checked by the options' validators);
/// throws CLI::ValidationError if --order or --coupling is given without --method bspline.
dq::PoseInterpolatorOptions curveOptions(const CLI::App& cmd, const std::string& method, int order,
                                         const std::string& coupling);

/// Which values a seconds option takes.
enum class SecondsRange { kAny, kNonNegative, kPositive };
/// Checks that an option's text is a time or duration in seconds (parsed exactly into ns by
/// fusion::text::parseSecondsToNs) inside `range`.
CLI::Validator secondsValidator(SecondsRange range);
/// The nanoseconds of a text secondsValidator accepted.
std::int64_t secondsToNs(const std::string& seconds);

enum class NumberRule { kPositive, kNonNegative };
/// Adds the number option `names` (e.g. "--rate") stored in *target, parsed by
/// fusion::text::parseDouble (the readers' one number parser: correctly rounded, no locale)
/// instead of CLI11's own conversion. NaN, Inf, overflow and values breaking `rule` are usage
/// errors with short messages ("--rate: 'nan' is not a finite number", "--rate: must be > 0,
/// got '-1'"; never a 300-digit DBL_MAX).
CLI::Option* addNumberOption(CLI::App& cmd, const std::string& names, double* target, const std::string& description,
                             NumberRule rule);

/// Prints each reader warning as "dqpose: warning: ..." on stderr, unless quiet.
void printWarnings(const std::vector<std::string>& warnings, bool quiet);

}  // namespace dqpose::tools
