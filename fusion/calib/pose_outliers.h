// Gross outliers of a pose stream, removed before the initializer smooths it: a 5 cm / 5 deg
// outlier in a 30 Hz stream would otherwise spoil every kernel window around it (+-8 sigma).
// The test is the fitter's own first-round gate (fit_internal.h, detail::firstRoundGates, gate
// norm 10): a pose is out when every prediction from its neighbours misses it by more than 10x
// the stream's noise (estimated from its differences) AND 10x its neighbours' own misses.
#pragma once

#include <cstddef>

#include "fusion/pose_log.h"

namespace fusion::calib {

struct PoseOutlierRemoval {
  PoseLog kept;             ///< the log without the gross outliers (same path)
  std::size_t removed = 0;
};

/// Removes the gross outliers (rotation or position) of a pose log.
PoseOutlierRemoval removeGrossPoseOutliers(const PoseLog& poses);

}  // namespace fusion::calib
