#include "fusion/calib/sensor_units.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace fusion::calib {

GyroUnit classifyGyroRatio(double rate_ratio) {
  if (std::abs(rate_ratio - 1.0) <= 0.25) return GyroUnit::kRadPerSecond;
  if (std::abs(rate_ratio / kDegPerRad - 1.0) <= 0.25) return GyroUnit::kDegPerSecond;
  return GyroUnit::kUnknown;
}

double medianAccelNorm(const ImuLog& imu) {
  if (imu.empty()) return 0.0;
  std::vector<double> n(imu.size());
  for (std::size_t k = 0; k < imu.size(); ++k) n[k] = imu.accel[k].norm();
  const auto mid = n.begin() + static_cast<std::ptrdiff_t>(n.size() / 2);
  std::nth_element(n.begin(), mid, n.end());
  return *mid;
}

AccelUnit classifyAccelNorm(double median_norm, double gravity_magnitude) {
  if (median_norm >= 0.5 * gravity_magnitude && median_norm <= 2.0 * gravity_magnitude)
    return AccelUnit::kMetresPerSecond2;
  if (median_norm >= 0.5 && median_norm <= 2.0) return AccelUnit::kG;
  return AccelUnit::kUnknown;
}

ImuLog scaledImu(const ImuLog& imu, double gyro_scale, double accel_scale) {
  ImuLog out = imu;
  for (Eigen::Vector3d& w : out.gyro) w *= gyro_scale;
  for (Eigen::Vector3d& a : out.accel) a *= accel_scale;
  return out;
}

}  // namespace fusion::calib
