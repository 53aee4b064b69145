// Gross outliers of a pose stream, removed before the initializer smooths it: a 5 cm / 5 deg
// outlier in a 30 Hz stream would otherwise spoil every kernel window around it (+-8 sigma).
// The test is the fitter's own first-round gate (fit_internal.h, detail::firstRoundGates, gate
// norm 10): a pose is out when every prediction from its neighbours misses it by more than 10x
// the stream's noise (estimated from its differences) AND 10x its neighbours' own misses.
#pragma once

#include <vector>

#include "fusion/io/pose_log.h"

namespace dqpose::fusion::calib {

/// The rows of a pose log that are gross outliers (rotation or position): 1 out, 0 kept.
std::vector<char> grossPoseOutliers(const PoseLog& poses);

/// The log without the rows marked 1 (same path).
PoseLog withoutRows(const PoseLog& poses, const std::vector<char>& out);

}  // namespace dqpose::fusion::calib
