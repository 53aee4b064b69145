// The coupled (dual-quaternion) fitter of order 3 (fit_dq_fitter.h), in its own translation
// unit so the four orders compile in parallel.
#include "fusion/fit/model/fit_dq_fitter.h"

namespace fusion::detail {
template FitResult fitDq<3>(FitSetup, const FitOptions&);
}  // namespace fusion::detail
