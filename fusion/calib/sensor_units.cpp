#include "fusion/calib/sensor_units.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "dq/exp_log.h"
#include "fusion/io/input_error.h"

namespace dqpose::fusion::calib {

GyroUnit classifyGyroRatio(double rate_ratio) {
  if (std::abs(rate_ratio - 1.0) <= 0.25) return GyroUnit::kRadPerSecond;
  if (std::abs(rate_ratio / kDegPerRad - 1.0) <= 0.25) return GyroUnit::kDegPerSecond;
  return GyroUnit::kUnknown;
}

namespace {

double medianNorm(const std::vector<Eigen::Vector3d>& v) {
  if (v.empty()) return 0.0;
  std::vector<double> n(v.size());
  for (std::size_t k = 0; k < v.size(); ++k) n[k] = v[k].norm();
  const auto mid = n.begin() + static_cast<std::ptrdiff_t>(n.size() / 2);
  std::nth_element(n.begin(), mid, n.end());
  return *mid;
}

/// RMS over consecutive windows [a, b) of rows within [begin_ns, end_ns]: rate(a, b) for each
/// window at least window_s long and at most 2 window_s (longer: a dropout, skipped).
template <typename Rate>
double windowRms(const std::vector<std::int64_t>& t_ns, std::int64_t begin_ns, std::int64_t end_ns,
                 double window_s, Rate&& rate) {
  const auto first = std::lower_bound(t_ns.begin(), t_ns.end(), begin_ns);
  const auto last = std::upper_bound(t_ns.begin(), t_ns.end(), end_ns);
  std::size_t a = static_cast<std::size_t>(first - t_ns.begin());
  const std::size_t end = static_cast<std::size_t>(last - t_ns.begin());
  double sum = 0.0;
  std::size_t n = 0;
  std::size_t b = a;
  while (a < end) {
    while (b < end && secondsSince(t_ns[b], t_ns[a]) < window_s) ++b;
    if (b >= end) break;
    const double dt = secondsSince(t_ns[b], t_ns[a]);
    if (dt <= 2.0 * window_s) {
      const double r = rate(a, b, dt);
      sum += r * r;
      ++n;
    }
    a = b;
  }
  return n > 0 ? std::sqrt(sum / static_cast<double>(n)) : 0.0;
}

std::string fmt(const char* format, double a, double b = 0.0, double c = 0.0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, format, a, b, c);
  return buf;
}

constexpr double kRateWindowS = 0.1;
constexpr double kMinRateRms = 0.05;  ///< [rad/s]: slower motion cannot tell rad/s from deg/s
constexpr double kMinAlignedOverlapS = 5.0;

}  // namespace

double medianAccelNorm(const ImuLog& imu) { return medianNorm(imu.accel); }
double medianGyroNorm(const ImuLog& imu) { return medianNorm(imu.gyro); }

double windowRateRms(const PoseLog& poses, std::int64_t begin_ns, std::int64_t end_ns,
                     double window_s) {
  return windowRms(
      poses.t_ns, begin_ns, end_ns, window_s, [&](std::size_t a, std::size_t b, double dt) {
        return dq::quatLog(Eigen::Quaterniond(poses.rotation[a].conjugate() * poses.rotation[b]))
                   .norm() /
               dt;
      });
}

double windowRateRms(const ImuLog& imu, std::int64_t begin_ns, std::int64_t end_ns,
                     double window_s) {
  return windowRms(imu.t_ns, begin_ns, end_ns, window_s, [&](std::size_t a, std::size_t b, double) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (std::size_t k = a; k < b; ++k) sum += imu.gyro[k];
    return sum.norm() / static_cast<double>(b - a);
  });
}

ImuUnitCheck checkImuUnits(const PoseLog& poses, const ImuLog& imu,
                           std::optional<std::int64_t> time_offset_ns, double g) {
  ImuUnitCheck c;
  if (poses.empty() || imu.empty()) return c;
  c.gyro_median = medianGyroNorm(imu);
  c.accel_median = medianAccelNorm(imu);
  const std::string& who = imu.path;
  const AccelUnit accel_unit = classifyAccelNorm(c.accel_median, g);
  if (classifyAccelNorm(c.gyro_median, g) == AccelUnit::kMetresPerSecond2 &&
      accel_unit != AccelUnit::kMetresPerSecond2)
    throw InputError(who + fmt(": the gyro and accelerometer columns look swapped: the gyro's "
                               "median |w| is %.3g (like "
                               "gravity, %.2f m/s^2) and the accelerometer's median |a| is %.3g; "
                               "the columns are t[ns], "
                               "wx, wy, wz [rad/s], ax, ay, az [m/s^2]",
                               c.gyro_median, g, c.accel_median));
  if (accel_unit == AccelUnit::kG)
    throw InputError(
        who +
        fmt(": the accelerometer looks like it is in g, not m/s^2: its median |a| is %.3f (an "
            "accelerometer in m/s^2 reads about %.2f); multiply it by 9.80665",
            c.accel_median, g));
  if (accel_unit == AccelUnit::kUnknown && c.accel_median > 0.0)
    throw InputError(
        who +
        fmt(": the accelerometer's median |a| is %.4g, neither about %.2f (m/s^2) nor about 1 (g): "
            "is this column the accelerometer, in m/s^2?",
            c.accel_median, g));
  // The gyro against the poses: over their overlap at the given offset, else over the whole logs.
  std::int64_t pose_begin = poses.t_ns.front(), pose_end = poses.t_ns.back();
  std::int64_t imu_begin = imu.t_ns.front(), imu_end = imu.t_ns.back();
  if (time_offset_ns) {
    const std::int64_t begin = std::max(pose_begin, imu_begin - *time_offset_ns);
    const std::int64_t end = std::min(pose_end, imu_end - *time_offset_ns);
    if (end > begin && secondsSince(end, begin) >= kMinAlignedOverlapS) {
      c.aligned = true;
      pose_begin = begin;
      pose_end = end;
      imu_begin = begin + *time_offset_ns;
      imu_end = end + *time_offset_ns;
    }
  }
  c.pose_rate_rms = windowRateRms(poses, pose_begin, pose_end, kRateWindowS);
  c.gyro_rate_rms = windowRateRms(imu, imu_begin, imu_end, kRateWindowS);
  if (!(c.pose_rate_rms >= kMinRateRms) || !(c.gyro_rate_rms > 0.0)) return c;
  c.rate_ratio = c.gyro_rate_rms / c.pose_rate_rms;
  const std::string rates =
      fmt("its rotation rate RMS is %.3g, %.3g times the pose stream's %.3g rad/s", c.gyro_rate_rms,
          c.rate_ratio, c.pose_rate_rms) +
      std::string(c.aligned ? " over their overlap" : " (whole logs)");
  switch (classifyGyroRatio(c.rate_ratio)) {
    case GyroUnit::kRadPerSecond:
      break;
    case GyroUnit::kDegPerSecond:
      throw InputError(who + ": the gyro looks like it is in deg/s, not rad/s: " + rates +
                       " (180/pi = 57.30); multiply it by pi/180");
    case GyroUnit::kUnknown:
      if (c.rate_ratio < 0.5 || c.rate_ratio > 2.0)
        c.warnings.push_back(who + ": the gyro does not match the poses' rotation: " + rates +
                             " (expected about 1): wrong unit, wrong column, another rigid body or "
                             "another recording?");
      break;
  }
  return c;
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

}  // namespace dqpose::fusion::calib
