// The split fitter of order 3 (fit_split_fitter.h), in its own translation unit so the four
// orders compile in parallel.
#include "fusion/fit/model/fit_split_fitter.h"

namespace fusion::detail {
template FitResult fitSplit<3>(FitSetup, const FitOptions&);
}  // namespace fusion::detail
