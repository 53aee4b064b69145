#include "fusion/calib/rate_samples.h"

#include "dq/exp_log.h"

namespace dqpose::fusion::calib {

std::vector<double> secondsSinceFirst(const std::vector<std::int64_t>& t_ns) {
  std::vector<double> t(t_ns.size());
  for (std::size_t k = 0; k < t_ns.size(); ++k) t[k] = secondsSince(t_ns[k], t_ns.front());
  return t;
}

RateSamples poseBodyRates(const PoseLog& poses) {
  RateSamples r;
  const std::vector<double> t = secondsSinceFirst(poses.t_ns);
  if (t.size() < 2) return r;
  r.t_s.resize(t.size() - 1);
  r.omega.resize(t.size() - 1);
  for (std::size_t k = 0; k + 1 < t.size(); ++k) {
    const Eigen::Quaterniond step = poses.rotation[k].conjugate() * poses.rotation[k + 1];
    r.t_s[k] = 0.5 * (t[k] + t[k + 1]);
    r.omega[k] = dq::quatLog(step) / (t[k + 1] - t[k]);
  }
  return r;
}

RateSamples gyroRates(const ImuLog& imu) { return {secondsSinceFirst(imu.t_ns), imu.gyro}; }

}  // namespace dqpose::fusion::calib
