#include "fusion/calib/pose_outliers.h"

#include "fusion/calib/kernel_smoother.h"
#include "fusion/calib/rate_samples.h"
#include "fusion/fit/fit_internal.h"

namespace dqpose::fusion::calib {
namespace {

constexpr double kGateNorm = 10.0;  ///< as the fitter's first round (fusion/fit/core/fit_rows.h)

}  // namespace

std::vector<char> grossPoseOutliers(const PoseLog& poses) {
  detail::PreparedStream s;
  s.path = poses.path;
  s.t = secondsSinceFirst(poses.t_ns);
  s.p = poses.position;
  s.q = poses.rotation;
  for (std::size_t k = 1; k < s.q.size(); ++k)
    if (s.q[k].coeffs().dot(s.q[k - 1].coeffs()) < 0.0) s.q[k].coeffs() *= -1.0;
  s.median_period = medianStep(s.t);
  const std::vector<double> gr =
      detail::firstRoundGates(s, true, detail::initialRotationNoise(s), kGateNorm);
  const std::vector<double> gp =
      detail::firstRoundGates(s, false, detail::initialTranslationNoise(s), kGateNorm);
  std::vector<char> out(poses.size(), 0);
  for (std::size_t k = 0; k < poses.size(); ++k) out[k] = gr[k] == 0.0 || gp[k] == 0.0 ? 1 : 0;
  return out;
}

PoseLog withoutRows(const PoseLog& poses, const std::vector<char>& out) {
  PoseLog kept;
  kept.path = poses.path;
  for (std::size_t k = 0; k < poses.size(); ++k) {
    if (out[k]) continue;
    kept.t_ns.push_back(poses.t_ns[k]);
    kept.rotation.push_back(poses.rotation[k]);
    kept.position.push_back(poses.position[k]);
    kept.line.push_back(k < poses.line.size() ? poses.line[k] : 0);
  }
  return kept;
}

}  // namespace dqpose::fusion::calib
