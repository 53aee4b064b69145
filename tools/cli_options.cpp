// Options that more than one subcommand declares, and the command-line names of the
// interpolation methods and couplings (tools/commands.h).
#include <array>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "dq/pose_interpolator.h"
#include "fusion/io/text_scan.h"
#include "tools/commands.h"

namespace dqpose::tools {

namespace {

/// --method names, in the order of dq::kInterpolationMethods (DESIGN.md, "The dqpose command line").
constexpr std::array<std::pair<dq::InterpolationMethod, const char*>, 7> kMethodNames = {{
    {dq::InterpolationMethod::kNlerp, "nlerp"},
    {dq::InterpolationMethod::kSlerp, "slerp"},
    {dq::InterpolationMethod::kSclerp, "sclerp"},
    {dq::InterpolationMethod::kDlb, "dlb"},
    {dq::InterpolationMethod::kSquad, "squad"},
    {dq::InterpolationMethod::kBezier, "bezier"},
    {dq::InterpolationMethod::kBSpline, "bspline"},
}};
static_assert(kMethodNames.size() == dq::kInterpolationMethods.size());

/// --coupling names.
constexpr std::array<std::pair<dq::PoseCoupling, const char*>, 2> kCouplingNames = {{
    {dq::PoseCoupling::kSplit, "split"},
    {dq::PoseCoupling::kDualQuaternion, "dq"},
}};

/// The value named `name` in a (value, name) table; the validators have checked the name.
template <typename T, std::size_t N>
T valueNamed(const std::array<std::pair<T, const char*>, N>& table, const std::string& name) {
  for (const auto& [value, n] : table) {
    if (name == n) return value;
  }
  throw CLI::ValidationError("unknown name '" + name + "'");
}

template <typename T, std::size_t N>
std::vector<std::string> names(const std::array<std::pair<T, const char*>, N>& table) {
  std::vector<std::string> out;
  for (const auto& entry : table) out.emplace_back(entry.second);
  return out;
}

/// The name of `value` in a (value, name) table.
template <typename T, std::size_t N>
const char* nameOf(const std::array<std::pair<T, const char*>, N>& table, T value) {
  for (const auto& [v, n] : table) {
    if (v == value) return n;
  }
  return "?";
}

}  // namespace

std::vector<std::string> interpolationMethodNames() { return names(kMethodNames); }

dq::InterpolationMethod interpolationMethodNamed(const std::string& name) { return valueNamed(kMethodNames, name); }
const char* interpolationMethodName(dq::InterpolationMethod method) { return nameOf(kMethodNames, method); }
const char* poseCouplingName(dq::PoseCoupling coupling) { return nameOf(kCouplingNames, coupling); }

void addBsplineOptions(CLI::App& cmd, int* order, std::string* coupling) {
  cmd.add_option("--order", *order, "bspline: spline order K in [2, 8] (C^(K-2))")
      ->check(CLI::Range(2, 8))
      ->type_name("K")
      ->capture_default_str();
  cmd.add_option("--coupling", *coupling, "bspline: split (R3 x SO3) or dq (dual-quaternion spline)")
      ->check(CLI::IsMember(names(kCouplingNames)))
      ->type_name("MODE")
      ->capture_default_str();
}

dq::PoseInterpolatorOptions curveOptions(const CLI::App& cmd, const std::string& method, int order,
                                         const std::string& coupling) {
  dq::PoseInterpolatorOptions curve;
  curve.method = valueNamed(kMethodNames, method);  // checked by IsMember
  if (curve.method != dq::InterpolationMethod::kBSpline && (cmd.count("--order") > 0 || cmd.count("--coupling") > 0))
    throw CLI::ValidationError("--order and --coupling apply to --method bspline only");
  curve.order = order;
  curve.coupling = valueNamed(kCouplingNames, coupling);  // checked by IsMember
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
