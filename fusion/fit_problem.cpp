// fitTrajectory (dispatch on the spline order and coupling) and sampleTrajectory (fit.h).
#include <string>
#include <vector>

#include "dq/quaternion.h"
#include "fusion/fit.h"
#include "fusion/fit_internal.h"
#include "fusion/io/pose_log.h"

namespace fusion {
namespace detail {
template <int K>
FitResult fitSplit(FitSetup setup, const FitOptions& options);
extern template FitResult fitSplit<3>(FitSetup, const FitOptions&);
extern template FitResult fitSplit<4>(FitSetup, const FitOptions&);
extern template FitResult fitSplit<5>(FitSetup, const FitOptions&);
extern template FitResult fitSplit<6>(FitSetup, const FitOptions&);
template <int K>
FitResult fitDq(FitSetup setup, const FitOptions& options);  // fit_dq_fitter.h
extern template FitResult fitDq<3>(FitSetup, const FitOptions&);
extern template FitResult fitDq<4>(FitSetup, const FitOptions&);
extern template FitResult fitDq<5>(FitSetup, const FitOptions&);
extern template FitResult fitDq<6>(FitSetup, const FitOptions&);
}  // namespace detail

FitResult fitTrajectory(const FitInputs& inputs, const FitOptions& options) {
  detail::FitSetup setup = detail::prepareFit(inputs, options);
  if (options.coupling == Coupling::kDualQuaternion) {
    switch (setup.order) {
      case 3: return detail::fitDq<3>(std::move(setup), options);
      case 4: return detail::fitDq<4>(std::move(setup), options);
      case 5: return detail::fitDq<5>(std::move(setup), options);
      case 6: return detail::fitDq<6>(std::move(setup), options);
      default: throw InputError("spline order must be 3 .. 6");
    }
  }
  switch (setup.order) {
    case 3: return detail::fitSplit<3>(std::move(setup), options);
    case 4: return detail::fitSplit<4>(std::move(setup), options);
    case 5: return detail::fitSplit<5>(std::move(setup), options);
    case 6: return detail::fitSplit<6>(std::move(setup), options);
    default: break;
  }
  throw InputError("spline order must be 3 .. 6");
}

PoseLog sampleTrajectory(const FitResult& result, const std::vector<std::int64_t>& t_ns) {
  PoseLog out;
  out.t_ns = t_ns;
  out.rotation.reserve(t_ns.size());
  out.position.reserve(t_ns.size());
  for (std::int64_t t : t_ns) {
    if (t < result.span_begin_ns || t > result.span_end_ns) {
      throw InputError("query time " + formatTimestamp(t) + " s is outside the fitted span [" +
                       formatTimestamp(result.span_begin_ns) + ", " + formatTimestamp(result.span_end_ns) + "] s");
    }
    const dq::PoseSample<double> s = result.trajectory->evaluate(secondsSince(t, result.origin_ns), 0);
    Eigen::Quaterniond q = s.rotation.normalized();
    if (!out.rotation.empty() && q.coeffs().dot(out.rotation.back().coeffs()) < 0.0) q = dq::negated(q);
    out.rotation.push_back(q);
    out.position.push_back(s.position);
  }
  out.line.assign(t_ns.size(), 0);
  return out;
}

}  // namespace fusion
