// The coupled (dual-quaternion) fitter of order 4 (fit_dq_fitter.h), in its own translation
// unit so the four orders compile in parallel.
#include "fusion/fit/model/fit_dq_fitter.h"

namespace fusion::detail {
template FitResult fitDq<4>(FitSetup, const FitOptions&);
}  // namespace fusion::detail
