// The split trajectory model of order 5 (fit_split_fitter.h: its costs and the FitCore hooks),
// in its own translation unit so the orders compile in parallel; the fit driver is compiled
// once (fusion/fit/core/).
#include "fusion/fit/model/fit_split_fitter.h"

namespace dqpose::fusion::detail {
template FitResult fitSplit<5>(FitSetup, const FitOptions&);
}  // namespace dqpose::fusion::detail
