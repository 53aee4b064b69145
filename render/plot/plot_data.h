// The data tables `dqpose plot` draws (render/plot/figure.h turns them into a gnuplot figure).
//
// Everything is prepared here, from pose logs (fusion::PoseLog) and per-pose error tables
// (fusion::PoseErrorTable), in double seconds since a figure-wide time origin:
//   position     world_p_body [m] per axis;
//   rotation     angle [deg] and unit axis of world_R_body. The quaternions are made sign-
//                continuous first (q_0 with w >= 0, then each q_i on the side of q_{i-1}), so the
//                angle 2 atan2(|v|, w) runs continuously through 180 deg (up to 360) instead of
//                folding back, and the axis v / |v| never flips sign; the axis is NaN (a break
//                in the line) where the angle is below kAxisMinAngleRad, where it is noise;
//   angular velocity, body frame [rad/s] (q' = 1/2 q (0, omega)):
//     kFiniteDifference  omega_{i+1/2} = log(q_i^-1 q_{i+1}) / (t_{i+1} - t_i), at the middle
//                        of each step: what a raw stream itself says;
//     kSpline            analytic, from the interpolating cubic B-spline through the log's poses
//                        (dq::PoseInterpolator, kBSpline, order 4, split; derivatives = 1), at
//                        every pose and at evenly spaced times between poses further apart than 1 /
//                        kSplineSampleRateHz;
//   errors       APE translation [m] / rotation [deg] at each matched reference time, RPE at the
//                start time of its pair (fusion/eval/pose_errors.h);
//   gaps         steps between consecutive timestamps longer than kGapFactor times the median
//                step of that series (dropouts of a stream, missing matched poses).
// The time origin is 0 when every timestamp lies in [0, kAbsoluteTimeLimitS] s (the time axis
// shows the logs' own seconds), else the earliest first timestamp (epoch clocks).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "fusion/eval/eval.h"
#include "fusion/eval/pose_errors.h"
#include "fusion/io/pose_log.h"

namespace dqpose::render::plot {

/// Below this angle [rad] the rotation axis is not drawn.
inline constexpr double kAxisMinAngleRad = 1e-3;
/// The analytic angular velocity is sampled at least this often [Hz].
inline constexpr double kSplineSampleRateHz = 200.0;
/// A step longer than this times the median step is a gap.
inline constexpr double kGapFactor = 4.0;
/// Timestamps up to this many seconds are shown as they are (no origin subtracted).
inline constexpr double kAbsoluteTimeLimitS = 1e6;

enum class AngularVelocitySource { kFiniteDifference, kSpline };

/// "finite differences" / "B-spline, analytic" (for legends).
const char* angularVelocitySourceName(AngularVelocitySource source);

/// How a pose log takes part in the figure.
enum class SeriesRole {
  kCurve,      ///< a trajectory (interpolated, fused): lines, analytic angular velocity
  kRaw,        ///< a measured stream: points, finite-difference angular velocity
  kReference,  ///< the reference: a line, finite-difference angular velocity, errors against it
};

/// Seconds since origin_ns of each timestamp.
std::vector<double> secondsSinceOrigin(const std::vector<std::int64_t>& t_ns,
                                       std::int64_t origin_ns);

/// Angle [deg] and axis of each rotation, sign-continuous (see the file comment).
struct RotationTable {
  std::vector<double> angle_deg;
  std::vector<Eigen::Vector3d> axis;  ///< unit; NaN below kAxisMinAngleRad
};
RotationTable rotationAngleAxis(const std::vector<Eigen::Quaterniond>& world_R_body);

/// Body angular velocity over time.
struct AngularVelocityTable {
  AngularVelocitySource source = AngularVelocitySource::kFiniteDifference;
  std::vector<double> t_s;
  std::vector<Eigen::Vector3d> omega_body_rad_s;
};
/// Finite differences of consecutive poses (n - 1 rows; none for fewer than 2 poses).
AngularVelocityTable finiteDifferenceAngularVelocity(const fusion::PoseLog& log,
                                                     std::int64_t origin_ns);
/// From the interpolating cubic B-spline through the log (one row for a single pose: zero).
/// Throws what fusion::makeInterpolator throws.
AngularVelocityTable splineAngularVelocity(const fusion::PoseLog& log, std::int64_t origin_ns);

/// The steps i (from t_s[i] to t_s[i + 1]) longer than kGapFactor times the median step (none
/// for fewer than 3 times). t_s increasing.
std::vector<std::size_t> gapSteps(const std::vector<double>& t_s);

/// [begin_s, end_s] of each gap step of t_ns (gapSteps), in seconds since origin_ns.
struct Interval {
  double begin_s = 0.0;
  double end_s = 0.0;
};
std::vector<Interval> findGaps(const std::vector<std::int64_t>& t_ns, std::int64_t origin_ns);

/// One pose log, ready to draw.
struct PoseSeries {
  std::string label;
  SeriesRole role = SeriesRole::kCurve;
  std::vector<double> t_s;
  std::vector<Eigen::Vector3d> position_m;
  RotationTable rotation;
  AngularVelocityTable angular_velocity;
};

/// One table of per-pose errors, ready to draw; the *_rms columns are the running RMS of the
/// column beside them over FigureData::error_window_s (runningRms).
struct ErrorSeries {
  std::string label;
  std::vector<double> t_s;
  std::vector<double> ape_translation_m, ape_rotation_deg;
  std::vector<double> ape_translation_rms_m, ape_rotation_rms_deg;
  std::vector<double> rpe_t_s;  ///< start times of the RPE pairs
  std::vector<double> rpe_translation_m, rpe_rotation_deg;
  std::vector<double> rpe_translation_rms_m, rpe_rotation_rms_deg;
};

/// The RMS of the values whose time lies in [t_k - window_s / 2, t_k + window_s / 2], for each
/// k (t_s increasing; O(n)). window_s = 0 gives |values|.
std::vector<double> runningRms(const std::vector<double>& t_s, const std::vector<double>& values,
                               double window_s);

/// The running-RMS window of the error panels: kErrorWindowPoints times the median step of
/// the densest error series, and at least the span shown divided by kErrorWindowsPerSpan (so a
/// long span still shows a readable trend); 0 without errors.
inline constexpr double kErrorWindowPoints = 5.0;
inline constexpr double kErrorWindowsPerSpan = 150.0;

/// A log or error table and its legend label.
struct LabelledLog {
  std::string label;
  fusion::PoseLog log;
};
struct LabelledErrors {
  std::string label;
  fusion::PoseErrorTable table;
};

struct FigureInputs {
  std::vector<LabelledLog> curves;
  std::vector<LabelledLog> raw;
  std::optional<LabelledLog> reference;
  std::vector<LabelledErrors> errors;  ///< tables read from `eval --errors` files
  fusion::EvalOptions eval;  ///< how curves and raw streams are scored against the reference
  std::optional<std::int64_t> start_ns, end_ns;  ///< the time window shown (default: everything)
};

struct FigureData {
  std::int64_t origin_ns = 0;
  std::vector<PoseSeries> poses;  ///< curves, raw streams, then the reference
  std::vector<ErrorSeries>
      errors;                   ///< per curve / raw stream against the reference, then the tables
  std::vector<Interval> gaps;   ///< of every series, merged, inside the window
  double error_window_s = 0.0;  ///< of the errors' running RMS (see kErrorWindowPoints)
  std::optional<double> start_s, end_s;
  std::vector<std::string> warnings;  ///< e.g. a log that matches no reference time
};

/// The time origin of the file comment over every timestamp of the inputs.
std::int64_t chooseTimeOrigin(const FigureInputs& inputs);

/// Everything the figure shows. Curves and raw streams are scored against the reference with
/// fusion::evaluate (a log none of whose times match is left out of the error panels, with a
/// warning). Rows outside the window are dropped after the angular velocity is computed on the
/// whole log. Throws fusion::InputError when there is nothing to draw (no log, no table, or no
/// row inside the window) or the window is empty (end before start).
FigureData prepareFigure(const FigureInputs& inputs);

}  // namespace dqpose::render::plot
