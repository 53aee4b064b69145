// The time span a fit covers, and the checks of query times against it, known BEFORE fitting
// (`dqpose fuse` refuses bad --at times or a too dense --rate grid without spending the fit).
//
// Span rule: the union of what constrains the motion, in the pose clock (the first pose
// stream's): every pose stream's [first, last] and the IMU's coverage [first, last] - time
// offset (t_pose = t_imu - time_offset). An IMU that runs past the poses (EuRoC's IMU starts
// before and ends after its ground truth) extends the fit; the motion there is what the IMU's
// integration says, tied to the poses at the overlap.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace dqpose::fusion {

struct FitInputs;
struct FitOptions;

/// A closed time interval [begin_ns, end_ns] in the pose clock.
struct TimeSpan {
  std::int64_t begin_ns = 0, end_ns = 0;
  bool contains(std::int64_t t) const { return t >= begin_ns && t <= end_ns; }
};

/// The span a fit of inputs covers (see the header comment). Throws InputError when there is no
/// pose stream or a stream (or the IMU log) is empty.
TimeSpan fitSpan(const FitInputs& inputs, const FitOptions& options);

/// Throws InputError unless every time of t_ns is inside span. The message names source (the
/// query file; empty: "query times"), the span, how many times fall outside (before / after),
/// the first of them with its row, and suggests --clamp.
void checkQueryTimes(const std::vector<std::int64_t>& t_ns, const TimeSpan& span,
                     const std::string& source);

}  // namespace dqpose::fusion
