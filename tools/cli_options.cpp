// Options that more than one subcommand declares, and the command-line names of the
// interpolation methods and couplings (tools/commands.h).
#include <array>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "dq/pose_interpolator.h"
#include "tools/commands.h"

namespace dqpose::tools {

namespace {

/// --method names, in the order of dq::kInterpolationMethods (DESIGN.md, "The dqpose command
/// line").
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

dq::InterpolationMethod interpolationMethodNamed(const std::string& name) {
  return valueNamed(kMethodNames, name);
}
const char* interpolationMethodName(dq::InterpolationMethod method) {
  return nameOf(kMethodNames, method);
}
const char* poseCouplingName(dq::PoseCoupling coupling) { return nameOf(kCouplingNames, coupling); }

void addBsplineOptions(CLI::App& cmd, int* order, std::string* coupling) {
  cmd.add_option("--order", *order, "bspline: spline order K in [2, 8] (C^(K-2))")
      ->check(CLI::Range(2, 8))
      ->type_name("K")
      ->capture_default_str();
  cmd.add_option("--coupling", *coupling,
                 "bspline: split (R3 x SO3) or dq (dual-quaternion spline)")
      ->check(CLI::IsMember(names(kCouplingNames)))
      ->type_name("MODE")
      ->capture_default_str();
}

dq::PoseInterpolatorOptions curveOptions(const CLI::App& cmd, const std::string& method, int order,
                                         const std::string& coupling) {
  dq::PoseInterpolatorOptions curve;
  curve.method = valueNamed(kMethodNames, method);  // checked by IsMember
  if (curve.method != dq::InterpolationMethod::kBSpline &&
      (cmd.count("--order") > 0 || cmd.count("--coupling") > 0))
    throw CLI::ValidationError("--order and --coupling apply to --method bspline only");
  curve.order = order;
  curve.coupling = valueNamed(kCouplingNames, coupling);  // checked by IsMember
  return curve;
}

void printWarnings(const std::vector<std::string>& warnings, bool quiet) {
  if (quiet) return;
  for (const std::string& w : warnings) std::fprintf(stderr, "dqpose: warning: %s\n", w.c_str());
}

}  // namespace dqpose::tools
