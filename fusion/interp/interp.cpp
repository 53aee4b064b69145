#include "fusion/interp/interp.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>

#include "fusion/interp/time_grid.h"
#include "fusion/io/text_scan.h"

namespace dqpose::fusion {
namespace {

/// Largest keyframe residual of the B-spline solve accepted as "through the keyframes":
/// [rad], and [m] relative to max(1 m, the largest |position|).
constexpr double kMaxSplineResidual = 1e-9;

/// The 1-based line of the row-th data row (0-based; blank and `#` lines skipped, as
/// readTimestamps counts them) of the file at path, or 0 if it cannot be found again.
int dataRowLine(const std::string& path, std::size_t row) {
  try {
    const text::FileBuffer buffer = text::readFile(path);
    text::LineReader lines(buffer.view());
    std::string_view line;
    std::size_t k = 0;
    while (lines.next(line)) {
      if (text::dataPart(line).empty()) continue;
      if (k++ == row) return lines.number();
    }
  } catch (const std::exception&) {
    // A pipe cannot be read twice: the message falls back to the row index.
  }
  return 0;
}

std::string spanText(const PoseLog& log) {
  std::string s = "[";
  s += formatTimestamp(log.t_ns.front());
  s += ", ";
  s += formatTimestamp(log.t_ns.back());
  s += "] s of ";
  s += log.path.empty() ? std::string("the pose log") : log.path;
  s += " (";
  s += std::to_string(log.size());
  s += log.size() == 1 ? " pose)" : " poses)";
  return s;
}

}  // namespace

dq::PoseInterpolator<double> makeInterpolator(const PoseLog& log,
                                              const dq::PoseInterpolatorOptions& options) {
  if (log.empty())
    throw InputError((log.path.empty() ? std::string("pose log") : log.path) + ": no poses");
  if (log.rotation.size() != log.size() || log.position.size() != log.size())
    throw std::invalid_argument("makeInterpolator: " + log.path +
                                ": t_ns, rotation and position differ in size");
  for (std::size_t i = 1; i < log.size(); ++i) {
    if (!(log.t_ns[i] > log.t_ns[i - 1]))
      throw std::invalid_argument("makeInterpolator: " + log.path +
                                  ": time not strictly increasing at row " + std::to_string(i));
  }
  std::vector<double> times(log.size());
  for (std::size_t i = 0; i < log.size(); ++i)
    times[i] = secondsSince(log.t_ns[i], log.t_ns.front());
  // What is left for the curve to refuse (sizes and time order were checked above) depends on
  // the poses themselves, e.g. SQUAD's keys exactly 180 degrees apart: the file's error.
  std::optional<dq::PoseInterpolator<double>> built;
  try {
    built.emplace(times, log.rotation, log.position, options);
  } catch (const std::invalid_argument& e) {
    throw InputError((log.path.empty() ? std::string("pose log") : log.path) + ": " + e.what());
  }
  dq::PoseInterpolator<double>& curve = *built;
  if (options.method == dq::InterpolationMethod::kBSpline && log.size() >= 2) {
    // The curve must reach every keyframe; a stalled solve is an error, not a silent offset.
    const dq::InterpolationReport& report = curve.solveReport();
    double scale = 1.0;
    for (const Eigen::Vector3d& p : log.position) scale = std::max(scale, p.norm());
    if (!(report.max_rotation_error <= kMaxSplineResidual) ||
        !(report.max_position_error <= kMaxSplineResidual * scale)) {
      throw std::runtime_error(
          log.path +
          ": the bspline control-point solve did not reach the keyframes (largest "
          "residual " +
          text::messageNumber(report.max_rotation_error) + " rad, " +
          text::messageNumber(report.max_position_error) + " m after " +
          std::to_string(report.iterations) + " iterations)");
    }
  }
  return std::move(curve);
}

PoseLog interpolateLog(const PoseLog& log, std::span<const std::int64_t> query_t_ns,
                       const InterpOptions& options, const std::string& query_path) {
  if (log.empty())
    throw InputError((log.path.empty() ? std::string("pose log") : log.path) + ": no poses");
  const std::int64_t first = log.t_ns.front(), last = log.t_ns.back();
  if (!options.clamp) {
    const auto bad = std::find_if(query_t_ns.begin(), query_t_ns.end(),
                                  [&](std::int64_t t) { return t < first || t > last; });
    if (bad != query_t_ns.end()) {
      const std::size_t row = static_cast<std::size_t>(bad - query_t_ns.begin());
      const std::string what = "time " + formatTimestamp(*bad) + " s is outside the span " +
                               spanText(log) + "; use --clamp to clamp query times to the span";
      if (query_path.empty())
        throw InputError("query time " + std::to_string(row + 1) + ": " + what);
      const int line = dataRowLine(query_path, row);
      if (line > 0) throw InputError(query_path + ":" + std::to_string(line) + ": " + what);
      throw InputError(query_path + ": row " + std::to_string(row + 1) + ": " + what);
    }
  }
  const dq::PoseInterpolator<double> curve = makeInterpolator(log, options.curve);
  PoseLog out;
  out.t_ns.assign(query_t_ns.begin(), query_t_ns.end());
  out.rotation.resize(query_t_ns.size());
  out.position.resize(query_t_ns.size());
  out.line.assign(query_t_ns.size(), 0);
  dq::PoseInterpolator<double>::Cursor cursor;
  for (std::size_t k = 0; k < query_t_ns.size(); ++k) {
    const std::int64_t t = std::clamp(query_t_ns[k], first, last);
    const dq::InterpolatedPose<double> pose = curve.evaluate(secondsSince(t, first), 0, cursor);
    out.rotation[k] = pose.rotation;
    out.position[k] = pose.position;
  }
  return out;
}

std::vector<std::int64_t> spanGrid(const PoseLog& log, double rate_hz) {
  if (log.empty())
    throw InputError((log.path.empty() ? std::string("pose log") : log.path) + ": no poses");
  return timeGrid(log.t_ns.front(), log.t_ns.back(), rate_hz);
}

}  // namespace dqpose::fusion
