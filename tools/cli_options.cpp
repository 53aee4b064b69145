// Options that more than one subcommand declares (tools/commands.h).
#include <cstdio>
#include <string>
#include <vector>

#include "dq/pose_interpolator.h"
#include "fusion/io/text_scan.h"
#include "tools/commands.h"

namespace dqpose::tools {

std::vector<std::string> interpolationMethodNames() {
  std::vector<std::string> names;
  for (dq::InterpolationMethod m : dq::kInterpolationMethods) names.emplace_back(dq::interpolationMethodName(m));
  return names;
}

void addBsplineOptions(CLI::App& cmd, int* order, std::string* coupling) {
  cmd.add_option("--order", *order, "bspline: spline order K in [2, 8] (C^(K-2))")
      ->check(CLI::Range(2, 8))
      ->type_name("K")
      ->capture_default_str();
  cmd.add_option("--coupling", *coupling, "bspline: split (R3 x SO3) or dq (dual-quaternion spline)")
      ->check(CLI::IsMember({"split", "dq"}))
      ->type_name("MODE")
      ->capture_default_str();
}

dq::PoseInterpolatorOptions curveOptions(const CLI::App& cmd, const std::string& method, int order,
                                         const std::string& coupling) {
  dq::PoseInterpolatorOptions curve;
  curve.method = dq::parseInterpolationMethod(method).value();  // checked by IsMember
  if (curve.method != dq::InterpolationMethod::kBSpline && (cmd.count("--order") > 0 || cmd.count("--coupling") > 0))
    throw CLI::ValidationError("--order and --coupling apply to --method bspline only");
  curve.order = order;
  curve.coupling = dq::parsePoseCoupling(coupling).value();  // checked by IsMember
  return curve;
}

CLI::Validator secondsValidator(SecondsRange range) {
  return CLI::Validator(
      [range](std::string& value) -> std::string {
        std::int64_t t_ns = 0;
        if (fusion::text::parseSecondsToNs(value, t_ns) != fusion::text::NumberStatus::kOk) {
          return "'" + value + "' is not a number of seconds";
        }
        if (range == SecondsRange::kNonNegative && t_ns < 0) return "must be >= 0 seconds, got " + value;
        if (range == SecondsRange::kPositive && t_ns <= 0) return "must be > 0 seconds, got " + value;
        return {};
      },
      "");
}

std::int64_t secondsToNs(const std::string& seconds) {
  std::int64_t t_ns = 0;
  fusion::text::parseSecondsToNs(seconds, t_ns);  // checked by secondsValidator
  return t_ns;
}

CLI::Option* addNumberOption(CLI::App& cmd, const std::string& names, double* target, const std::string& description,
                             NumberRule rule) {
  CLI::Option* option = cmd.add_option_function<std::string>(
      names,
      [names, target, rule](const std::string& text) {
        double v = 0.0;
        const auto status = fusion::text::parseDouble(fusion::text::trim(text), v);
        if (status != fusion::text::NumberStatus::kOk) {
          throw CLI::ValidationError(names + ": " + fusion::text::quoted(text) + " is not a finite number (" +
                                     fusion::text::describe(status) + ")");
        }
        if (rule == NumberRule::kPositive ? !(v > 0.0) : !(v >= 0.0)) {
          throw CLI::ValidationError(names + ": must be " + (rule == NumberRule::kPositive ? "> 0" : ">= 0") +
                                     ", got " + fusion::text::quoted(text));
        }
        *target = v;
      },
      description);
  return option->type_name(rule == NumberRule::kPositive ? "X>0" : "X>=0");
}

void printWarnings(const std::vector<std::string>& warnings, bool quiet) {
  if (quiet) return;
  for (const std::string& w : warnings) std::fprintf(stderr, "dqpose: warning: %s\n", w.c_str());
}

}  // namespace dqpose::tools
