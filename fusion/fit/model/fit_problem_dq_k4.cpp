// The coupled (dual-quaternion) trajectory model of order 4 (fit_dq_fitter.h: its costs and the
// FitCore hooks), in its own translation unit so the orders compile in parallel; the fit driver
// is compiled once (fusion/fit/core/).
#include "fusion/fit/model/fit_dq_fitter.h"

namespace dqpose::fusion::detail {
template FitResult fitDq<4>(FitSetup, const FitOptions&);
}  // namespace dqpose::fusion::detail
