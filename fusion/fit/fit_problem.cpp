// fitTrajectory (dispatch on the spline order and coupling) and sampleTrajectory (fit.h).
#include <algorithm>
#include <new>
#include <string>
#include <vector>

#include "dq/quaternion.h"
#include "fusion/fit/fit.h"
#include "fusion/fit/fit_internal.h"
#include "fusion/fit/solver/banded_solver.h"
#include "fusion/fit/solver/solver_failure.h"
#include "fusion/io/pose_log.h"

namespace dqpose::fusion {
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

namespace {
FitResult fitDispatch(detail::FitSetup setup, const FitOptions& options) {
  if (options.coupling == Coupling::kDualQuaternion) {
    switch (setup.order) {
      case 3:
        return detail::fitDq<3>(std::move(setup), options);
      case 4:
        return detail::fitDq<4>(std::move(setup), options);
      case 5:
        return detail::fitDq<5>(std::move(setup), options);
      case 6:
        return detail::fitDq<6>(std::move(setup), options);
      default:
        throw InputError("spline order must be 3 .. 6");
    }
  }
  switch (setup.order) {
    case 3:
      return detail::fitSplit<3>(std::move(setup), options);
    case 4:
      return detail::fitSplit<4>(std::move(setup), options);
    case 5:
      return detail::fitSplit<5>(std::move(setup), options);
    case 6:
      return detail::fitSplit<6>(std::move(setup), options);
    default:
      break;
  }
  throw InputError("spline order must be 3 .. 6");
}
}  // namespace

namespace detail {
std::string outOfMemoryMessage(const FitInputs& inputs, const FitStage& stage) {
  std::size_t poses = 0;
  std::int64_t b = 0, e = 0;
  for (const PoseStream& s : inputs.streams) {
    poses += s.log.size();
    if (!s.log.empty()) {
      b = poses == s.log.size() ? s.log.t_ns.front() : std::min(b, s.log.t_ns.front());
      e = std::max(e, s.log.t_ns.back());
    }
  }
  std::string m = "out of memory while " + stage.what;
  if (stage.bytes > 0) m += " (" + std::to_string((stage.bytes + (1u << 20) - 1) >> 20) + " MB)";
  m += ", fitting " + std::to_string(poses) + " poses in " + std::to_string(inputs.streams.size()) +
       " stream(s)";
  if (inputs.imu) m += " and " + std::to_string(inputs.imu->size()) + " IMU samples";
  m += " over " + formatTimestamp(e - b) + " s";
  m += "; try a coarser --knot-dt (fewer control points), fewer or thinner streams, or fusing the "
       "recording in "
       "pieces (the fit needs about 1.3 GB per hour of 100 Hz poses and a 200 Hz IMU at the "
       "default knots)";
  return m;
}
}  // namespace detail

FitResult fitTrajectory(const FitInputs& inputs, const FitOptions& options) {
  detail::FitStage stage;
  try {
    detail::FitSetup setup = detail::prepareFit(inputs, options);
    setup.stage = &stage;
    return fitDispatch(std::move(setup), options);
  } catch (const detail::SolverFailure& e) {
    FitResult failed;
    failed.status = FitStatus::kSolverFailed;
    failed.status_message = e.what();
    return failed;
  } catch (const std::bad_alloc& e) {
    // The fitter's memory is released by now; the message is small.
    if (const auto* n = dynamic_cast<const NormalMatrixTooLarge*>(&e)) {
      stage.what = "allocating the normal matrix and its factor";
      stage.bytes = n->bytes();
    }
    throw InputError(detail::outOfMemoryMessage(inputs, stage));
  }
}

PoseLog sampleTrajectory(const FitResult& result, const std::vector<std::int64_t>& t_ns,
                         bool clamp) {
  const TimeSpan span{result.span_begin_ns, result.span_end_ns};
  if (!clamp) checkQueryTimes(t_ns, span, "");
  PoseLog out;
  out.t_ns = t_ns;
  out.rotation.reserve(t_ns.size());
  out.position.reserve(t_ns.size());
  for (std::int64_t t : t_ns) {
    const std::int64_t tc = std::clamp(t, span.begin_ns, span.end_ns);
    const dq::PoseSample<double> s =
        result.trajectory->evaluate(secondsSince(tc, result.origin_ns), 0);
    Eigen::Quaterniond q = s.rotation.normalized();
    if (!out.rotation.empty() && q.coeffs().dot(out.rotation.back().coeffs()) < 0.0)
      q = dq::negated(q);
    out.rotation.push_back(q);
    out.position.push_back(s.position);
  }
  out.line.assign(t_ns.size(), 0);
  return out;
}

}  // namespace dqpose::fusion
