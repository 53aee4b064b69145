// The data tables of `dqpose plot` (render/plot/plot_data.h).
#include "render/plot/plot_data.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "dq/exp_log.h"
#include "dq/hemisphere.h"
#include "dq/pose_interpolator.h"
#include "dq/quaternion.h"
#include "fusion/interp/interp.h"

namespace dqpose::render::plot {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

bool inWindow(double t, const std::optional<double>& start, const std::optional<double>& end) {
  return (!start || t >= *start) && (!end || t <= *end);
}

/// Keeps the rows k of every vector in `columns...` whose t_s[k] is inside the window.
template <typename... Columns>
void keepWindow(std::vector<double>& t_s, const std::optional<double>& start,
                const std::optional<double>& end, Columns&... columns) {
  std::size_t out = 0;
  for (std::size_t k = 0; k < t_s.size(); ++k) {
    if (!inWindow(t_s[k], start, end)) continue;
    t_s[out] = t_s[k];
    ((columns[out] = columns[k]), ...);
    ++out;
  }
  t_s.resize(out);
  (columns.resize(out), ...);
}

PoseSeries poseSeries(const LabelledLog& in, SeriesRole role, std::int64_t origin_ns) {
  PoseSeries s;
  s.label = in.label;
  s.role = role;
  s.t_s = secondsSinceOrigin(in.log.t_ns, origin_ns);
  s.position_m = in.log.position;
  s.rotation = rotationAngleAxis(in.log.rotation);
  s.angular_velocity = role == SeriesRole::kCurve
                           ? splineAngularVelocity(in.log, origin_ns)
                           : finiteDifferenceAngularVelocity(in.log, origin_ns);
  return s;
}

ErrorSeries errorSeries(const std::string& label, const fusion::PoseErrorTable& table,
                        std::int64_t origin_ns) {
  ErrorSeries e;
  e.label = label;
  for (const fusion::PoseErrorRow& r : table.rows) {
    const double t = fusion::secondsSince(r.t_ns, origin_ns);
    e.t_s.push_back(t);
    e.ape_translation_m.push_back(r.ape_translation_m);
    e.ape_rotation_deg.push_back(r.ape_rotation_deg);
    if (r.rpe_end_ns) {
      e.rpe_t_s.push_back(t);
      e.rpe_translation_m.push_back(r.rpe_translation_m);
      e.rpe_rotation_deg.push_back(r.rpe_rotation_deg);
    }
  }
  return e;
}

std::vector<std::int64_t> errorTimes(const fusion::PoseErrorTable& table) {
  std::vector<std::int64_t> t;
  t.reserve(table.rows.size());
  for (const fusion::PoseErrorRow& r : table.rows) t.push_back(r.t_ns);
  return t;
}

/// Sorted, overlapping intervals merged.
std::vector<Interval> mergeIntervals(std::vector<Interval> in) {
  std::sort(in.begin(), in.end(),
            [](const Interval& a, const Interval& b) { return a.begin_s < b.begin_s; });
  std::vector<Interval> out;
  for (const Interval& i : in) {
    if (!out.empty() && i.begin_s <= out.back().end_s) {
      out.back().end_s = std::max(out.back().end_s, i.end_s);
    } else {
      out.push_back(i);
    }
  }
  return out;
}

}  // namespace

const char* angularVelocitySourceName(AngularVelocitySource source) {
  return source == AngularVelocitySource::kSpline ? "B-spline, analytic" : "finite differences";
}

std::vector<double> secondsSinceOrigin(const std::vector<std::int64_t>& t_ns,
                                       std::int64_t origin_ns) {
  std::vector<double> out;
  out.reserve(t_ns.size());
  for (std::int64_t t : t_ns) out.push_back(fusion::secondsSince(t, origin_ns));
  return out;
}

RotationTable rotationAngleAxis(const std::vector<Eigen::Quaterniond>& world_R_body) {
  std::vector<Eigen::Quaterniond> q = world_R_body;
  if (!q.empty()) q.front() = dq::positiveW(q.front());
  dq::alignSequence(q);
  RotationTable out;
  out.angle_deg.reserve(q.size());
  out.axis.reserve(q.size());
  for (const Eigen::Quaterniond& r : q) {
    const double s = r.vec().norm();
    const double angle = 2.0 * std::atan2(s, r.w());  // in [0, 2 pi]: continuous with the signs
    out.angle_deg.push_back(angle * kRadToDeg);
    out.axis.push_back(angle < kAxisMinAngleRad || 2.0 * M_PI - angle < kAxisMinAngleRad
                           ? Eigen::Vector3d::Constant(kNaN)
                           : Eigen::Vector3d(r.vec() / s));
  }
  return out;
}

AngularVelocityTable finiteDifferenceAngularVelocity(const fusion::PoseLog& log,
                                                     std::int64_t origin_ns) {
  AngularVelocityTable out;
  out.source = AngularVelocitySource::kFiniteDifference;
  for (std::size_t i = 0; i + 1 < log.size(); ++i) {
    const double dt = fusion::secondsSince(log.t_ns[i + 1], log.t_ns[i]);
    const Eigen::Quaterniond relative = log.rotation[i].conjugate() * log.rotation[i + 1];
    out.t_s.push_back(fusion::secondsSince(log.t_ns[i], origin_ns) + 0.5 * dt);
    out.omega_body_rad_s.push_back(dq::quatLog(relative) / dt);
  }
  return out;
}

AngularVelocityTable splineAngularVelocity(const fusion::PoseLog& log, std::int64_t origin_ns) {
  AngularVelocityTable out;
  out.source = AngularVelocitySource::kSpline;
  if (log.empty()) return out;
  dq::PoseInterpolatorOptions options;
  options.method = dq::InterpolationMethod::kBSpline;
  options.order = 4;
  options.coupling = dq::PoseCoupling::kSplit;
  const dq::PoseInterpolator<double> curve = fusion::makeInterpolator(log, options);
  const double offset_s = fusion::secondsSince(log.t_ns.front(), origin_ns);
  dq::PoseInterpolator<double>::Cursor cursor;
  auto sample = [&](double t_local) {
    out.t_s.push_back(offset_s + t_local);
    out.omega_body_rad_s.push_back(curve.evaluate(t_local, 1, cursor).angular_velocity);
  };
  for (std::size_t i = 0; i + 1 < curve.size(); ++i) {
    const double t0 = curve.keyTime(i), t1 = curve.keyTime(i + 1);
    const int steps =
        std::max(1, static_cast<int>(std::ceil((t1 - t0) * kSplineSampleRateHz - 1e-9)));
    for (int j = 0; j < steps; ++j) sample(t0 + (t1 - t0) * j / steps);
  }
  sample(curve.keyTime(curve.size() - 1));
  return out;
}

std::vector<std::size_t> gapSteps(const std::vector<double>& t_s) {
  std::vector<std::size_t> out;
  if (t_s.size() < 3) return out;
  std::vector<double> steps(t_s.size() - 1);
  for (std::size_t i = 0; i + 1 < t_s.size(); ++i) steps[i] = t_s[i + 1] - t_s[i];
  std::vector<double> sorted = steps;
  const auto mid = sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2);
  std::nth_element(sorted.begin(), mid, sorted.end());
  const double limit = kGapFactor * *mid;
  for (std::size_t i = 0; i < steps.size(); ++i) {
    if (steps[i] > limit) out.push_back(i);
  }
  return out;
}

std::vector<Interval> findGaps(const std::vector<std::int64_t>& t_ns, std::int64_t origin_ns) {
  const std::vector<double> t_s = secondsSinceOrigin(t_ns, origin_ns);
  std::vector<Interval> out;
  for (std::size_t i : gapSteps(t_s)) out.push_back({t_s[i], t_s[i + 1]});
  return out;
}

std::vector<double> runningRms(const std::vector<double>& t_s, const std::vector<double>& values,
                               double window_s) {
  std::vector<double> out(values.size());
  const double half = 0.5 * window_s;
  std::size_t lo = 0, hi = 0;  // the window is [lo, hi)
  double sum = 0.0;            // of squares in the window, recomputed when it empties (no drift)
  for (std::size_t k = 0; k < values.size(); ++k) {
    for (; hi < values.size() && t_s[hi] <= t_s[k] + half; ++hi) sum += values[hi] * values[hi];
    for (; t_s[lo] < t_s[k] - half; ++lo) sum -= values[lo] * values[lo];
    if (lo + 1 == hi) sum = values[lo] * values[lo];
    out[k] = std::sqrt(std::max(sum, 0.0) / static_cast<double>(hi - lo));
  }
  return out;
}

std::int64_t chooseTimeOrigin(const FigureInputs& inputs) {
  std::int64_t lo = std::numeric_limits<std::int64_t>::max();
  std::int64_t hi = std::numeric_limits<std::int64_t>::min();
  auto span = [&](std::int64_t first, std::int64_t last) {
    lo = std::min(lo, first);
    hi = std::max(hi, last);
  };
  auto log = [&](const LabelledLog& l) {
    if (!l.log.empty()) span(l.log.t_ns.front(), l.log.t_ns.back());
  };
  for (const LabelledLog& l : inputs.curves) log(l);
  for (const LabelledLog& l : inputs.raw) log(l);
  if (inputs.reference) log(*inputs.reference);
  for (const LabelledErrors& e : inputs.errors) {
    if (!e.table.rows.empty()) span(e.table.rows.front().t_ns, e.table.rows.back().t_ns);
  }
  if (lo > hi) return 0;
  constexpr auto kLimitNs = static_cast<std::int64_t>(kAbsoluteTimeLimitS * 1e9);
  return lo >= 0 && hi <= kLimitNs ? 0 : lo;
}

FigureData prepareFigure(const FigureInputs& inputs) {
  if (inputs.curves.empty() && inputs.raw.empty() && !inputs.reference && inputs.errors.empty()) {
    throw fusion::InputError(
        "nothing to plot: give a pose log, or a table of per-pose errors (eval --errors)");
  }
  if (inputs.start_ns && inputs.end_ns && *inputs.end_ns < *inputs.start_ns) {
    throw fusion::InputError("the time window ends (" + fusion::formatTimestamp(*inputs.end_ns) +
                             " s) before it starts (" + fusion::formatTimestamp(*inputs.start_ns) +
                             " s)");
  }
  FigureData fig;
  fig.origin_ns = chooseTimeOrigin(inputs);
  if (inputs.start_ns) fig.start_s = fusion::secondsSince(*inputs.start_ns, fig.origin_ns);
  if (inputs.end_ns) fig.end_s = fusion::secondsSince(*inputs.end_ns, fig.origin_ns);

  std::vector<Interval> gaps;
  auto addGaps = [&](const std::vector<std::int64_t>& t_ns) {
    for (const Interval& g : findGaps(t_ns, fig.origin_ns)) gaps.push_back(g);
  };
  auto addLog = [&](const LabelledLog& l, SeriesRole role) {
    fig.poses.push_back(poseSeries(l, role, fig.origin_ns));
    addGaps(l.log.t_ns);
  };
  for (const LabelledLog& l : inputs.curves) addLog(l, SeriesRole::kCurve);
  for (const LabelledLog& l : inputs.raw) addLog(l, SeriesRole::kRaw);
  if (inputs.reference) addLog(*inputs.reference, SeriesRole::kReference);

  if (inputs.reference) {
    for (const std::vector<LabelledLog>* group : {&inputs.curves, &inputs.raw}) {
      for (const LabelledLog& l : *group) {
        try {
          const fusion::EvalResult result =
              fusion::evaluate(inputs.reference->log, l.log, inputs.eval);
          fig.errors.push_back(errorSeries(
              l.label, fusion::poseErrors(result, inputs.reference->log), fig.origin_ns));
        } catch (const fusion::InputError& e) {
          fig.warnings.push_back(l.label + ": no errors against the reference: " + e.what());
        }
      }
    }
  }
  for (const LabelledErrors& e : inputs.errors) {
    fig.errors.push_back(errorSeries(e.label, e.table, fig.origin_ns));
    addGaps(errorTimes(e.table));
  }

  std::size_t rows = 0;
  for (PoseSeries& s : fig.poses) {
    keepWindow(s.t_s, fig.start_s, fig.end_s, s.position_m, s.rotation.angle_deg, s.rotation.axis);
    keepWindow(s.angular_velocity.t_s, fig.start_s, fig.end_s, s.angular_velocity.omega_body_rad_s);
    rows += s.t_s.size();
  }
  for (ErrorSeries& e : fig.errors) {
    keepWindow(e.t_s, fig.start_s, fig.end_s, e.ape_translation_m, e.ape_rotation_deg);
    keepWindow(e.rpe_t_s, fig.start_s, fig.end_s, e.rpe_translation_m, e.rpe_rotation_deg);
    rows += e.t_s.size();
  }
  // The errors' running RMS, over a window from the densest series and the span shown.
  double densest = INFINITY, lo = INFINITY, hi = -INFINITY;
  for (const ErrorSeries& e : fig.errors) {
    if (e.t_s.size() < 2) continue;
    std::vector<double> steps(e.t_s.size() - 1);
    for (std::size_t k = 0; k + 1 < e.t_s.size(); ++k) steps[k] = e.t_s[k + 1] - e.t_s[k];
    std::nth_element(steps.begin(), steps.begin() + static_cast<std::ptrdiff_t>(steps.size() / 2),
                     steps.end());
    densest = std::min(densest, steps[steps.size() / 2]);
    lo = std::min(lo, e.t_s.front());
    hi = std::max(hi, e.t_s.back());
  }
  if (std::isfinite(densest))
    fig.error_window_s = std::max(kErrorWindowPoints * densest, (hi - lo) / kErrorWindowsPerSpan);
  for (ErrorSeries& e : fig.errors) {
    e.ape_translation_rms_m = runningRms(e.t_s, e.ape_translation_m, fig.error_window_s);
    e.ape_rotation_rms_deg = runningRms(e.t_s, e.ape_rotation_deg, fig.error_window_s);
    e.rpe_translation_rms_m = runningRms(e.rpe_t_s, e.rpe_translation_m, fig.error_window_s);
    e.rpe_rotation_rms_deg = runningRms(e.rpe_t_s, e.rpe_rotation_deg, fig.error_window_s);
  }
  if (rows == 0) {
    throw fusion::InputError(
        "no pose or error lies inside the time window [" +
        (inputs.start_ns ? fusion::formatTimestamp(*inputs.start_ns) : std::string("first")) +
        ", " + (inputs.end_ns ? fusion::formatTimestamp(*inputs.end_ns) : std::string("last")) +
        "] s");
  }
  for (const Interval& g : mergeIntervals(gaps)) {
    const double begin = fig.start_s ? std::max(g.begin_s, *fig.start_s) : g.begin_s;
    const double end = fig.end_s ? std::min(g.end_s, *fig.end_s) : g.end_s;
    if (begin < end) fig.gaps.push_back({begin, end});
  }
  return fig;
}

}  // namespace dqpose::render::plot
