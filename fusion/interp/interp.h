// Resampling a pose log at query times (`dqpose interp`): the glue between PoseLog (int64 ns,
// file paths for messages) and dq::PoseInterpolator (double seconds, math only).
//
// Time: keyframe and query times go to the interpolator as secondsSince(t_ns, origin) with
// origin = the log's first timestamp, so epoch-nanosecond logs lose nothing (exact below ~100
// days of span). A query equal to a keyframe's timestamp returns that keyframe bit for bit.
// Output rows carry the query timestamps exactly as given (int64 ns), in the order given
// (not required to increase; duplicates allowed).
//
// Span: a query time before the first or after the last keyframe is refused with InputError
// "QUERY_FILE:LINE: time T s is outside the span [t0, t1] s of POSES ..." naming the first
// offending time, unless clamp is set; then the pose at the nearest end is used and the row
// keeps its own (unclamped) timestamp.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "dq/pose_interpolator.h"
#include "fusion/io/pose_log.h"

namespace dqpose::fusion {

struct InterpOptions {
  dq::PoseInterpolatorOptions curve;  ///< method, B-spline order and coupling, solve options
  bool clamp = false;  ///< clamp query times to the log's span instead of refusing them
};

/// The interpolator of `log` (times relative to log.t_ns.front(), see the file comment).
/// Throws InputError for an empty log; std::runtime_error "PATH: ..." when the B-spline's
/// control-point solve does not reach the keyframes (largest residual > 1e-9 rad, or > 1e-9 m
/// times max(1, largest |position| [m])); std::invalid_argument for a malformed in-memory log
/// (sizes differ, time not strictly increasing) or a bad option (order outside [2, 8]).
dq::PoseInterpolator<double> makeInterpolator(const PoseLog& log,
                                              const dq::PoseInterpolatorOptions& options);

/// log resampled at query_t_ns (see the file comment). query_path names where the times came
/// from for messages (the --at file; empty for made times such as --rate): with a path the
/// error gives the file and line of the offending time, otherwise its index.
/// Throws InputError (a time outside the span without clamp, or what makeInterpolator throws).
PoseLog interpolateLog(const PoseLog& log, std::span<const std::int64_t> query_t_ns,
                       const InterpOptions& options, const std::string& query_path = {});

/// Evenly spaced query times over the log's span at rate_hz (fusion::timeGrid from the first
/// to the last timestamp). Throws InputError for a bad rate or too many samples.
std::vector<std::int64_t> spanGrid(const PoseLog& log, double rate_hz);

}  // namespace dqpose::fusion
