#include "fusion/calib/initializer.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <limits>
#include <optional>

#include "fusion/calib/kernel_smoother.h"
#include "fusion/calib/pose_outliers.h"
#include "fusion/calib/rate_samples.h"
#include "fusion/calib/sensor_units.h"

namespace dqpose::fusion::calib {
namespace {

constexpr std::size_t kMinSamples = 10;
/// The poses-vs-accelerometer consistency check (step 3) needs this much smoothed motion [m/s^2]
/// and refuses a residual RMS beyond this fraction of it (MoCap2GT real: 0.054 of 1.40, simulated:
/// 0.054 of 1.52; positions in mm are refused: test PositionsInMillimetres).
constexpr double kMinMotionRms = 0.5;
constexpr double kMaxResidualToMotion = 0.5;
constexpr double kRadToDeg = 57.29577951308232;

std::string fmt(const char* format, double a = 0.0, double b = 0.0, double c = 0.0,
                double d = 0.0) {
  char buf[512];
  std::snprintf(buf, sizeof buf, format, a, b, c, d);
  return buf;
}

/// 1-sigma along the weakest direction of a covariance block (+inf if undetermined).
template <int N>
double weakestStd(const Eigen::Matrix<double, N, N>& c) {
  if (!c.allFinite()) return std::numeric_limits<double>::infinity();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, N, N>> eig(c);
  return std::sqrt(std::max(eig.eigenvalues()[N - 1], 0.0));
}

/// The unit eigenvector of the weakest direction (for messages).
template <int N>
Eigen::Matrix<double, N, 1> weakestAxis(const Eigen::Matrix<double, N, N>& c) {
  Eigen::Matrix<double, N, N> m = c;
  for (int i = 0; i < N; ++i)
    if (!std::isfinite(m(i, i))) m(i, i) = 1e300;
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j)
      if (!std::isfinite(m(i, j))) m(i, j) = 0.0;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, N, N>> eig(m);
  return eig.eigenvectors().col(N - 1);
}

Eigen::Vector3d diagStd(const Eigen::Matrix3d& c) { return c.diagonal().cwiseMax(0.0).cwiseSqrt(); }

std::string vec(const Eigen::Vector3d& v, const char* f = "%.3f") {
  std::string s = "(";
  for (int i = 0; i < 3; ++i) s += fmt(f, v[i]) + (i < 2 ? ", " : ")");
  return s;
}

double cpuSeconds() { return static_cast<double>(std::clock()) / CLOCKS_PER_SEC; }

}  // namespace

InitializerResult initializeCalibration(const PoseLog& poses_in, const ImuLog& imu_in,
                                        const InitializerOptions& o) {
  const auto wall0 = std::chrono::steady_clock::now();
  const double cpu0 = cpuSeconds();
  const std::string who = poses_in.path + " and " + imu_in.path + ": ";
  if (poses_in.size() < kMinSamples || imu_in.size() < kMinSamples)
    throw InputError(who + "calibration needs at least " + std::to_string(kMinSamples) +
                     " poses and IMU samples (got " + std::to_string(poses_in.size()) + " and " +
                     std::to_string(imu_in.size()) + ")");
  InitializerResult res;
  Calibration& cal = res.calibration;
  cal = o.prior;
  cal.observable = {};
  cal.estimated = {};
  cal.std_dev = {};
  cal.notes.clear();
  const ParameterSet& want = o.estimate;

  // 0. Accelerometer unit.
  res.accel_median_norm = medianAccelNorm(imu_in);
  switch (classifyAccelNorm(res.accel_median_norm, o.gravity_magnitude)) {
    case AccelUnit::kMetresPerSecond2:
      break;
    case AccelUnit::kG: {
      const std::string what =
          fmt("the accelerometer looks like it is in g, not m/s^2: its median |a| is %.3f "
              "(an accelerometer in m/s^2 reads about %.2f)",
              res.accel_median_norm, o.gravity_magnitude);
      if (!o.convert_units)
        throw InputError(imu_in.path + ": " + what + "; multiply it by 9.80665");
      res.accel_scale = kStandardGravity;
      cal.notes.push_back(what + "; converted (x 9.80665)");
      break;
    }
    case AccelUnit::kUnknown:
      throw InputError(
          imu_in.path +
          fmt(": the accelerometer's median |a| is %.4g, neither about %.2f (m/s^2) nor "
              "about 1 (g): is this column the accelerometer, in m/s^2?",
              res.accel_median_norm, o.gravity_magnitude));
  }
  // The logs as used: the inputs themselves unless a unit is converted or outliers are left out.
  std::optional<ImuLog> imu_converted;
  if (res.accel_scale != 1.0) imu_converted = scaledImu(imu_in, 1.0, res.accel_scale);
  const ImuLog* imu = imu_converted ? &*imu_converted : &imu_in;
  const std::vector<char> outliers = grossPoseOutliers(poses_in);
  res.pose_outliers_removed =
      static_cast<std::size_t>(std::count(outliers.begin(), outliers.end(), 1));
  std::optional<PoseLog> poses_kept;
  if (res.pose_outliers_removed > 0) {
    poses_kept = withoutRows(poses_in, outliers);
    cal.notes.push_back(
        std::to_string(res.pose_outliers_removed) + " gross pose outliers of " +
        std::to_string(poses_in.size()) +
        " left out (each more than 10x the noise from every prediction by its neighbours)");
  }
  const PoseLog& poses = poses_kept ? *poses_kept : poses_in;

  // 1. Coarse time offset. Local offsets are IMU-local minus pose-local seconds.
  const std::int64_t base_ns = imu->t_ns.front() - poses.t_ns.front();
  const RateSamples pose_rates = poseBodyRates(poses);
  RateSamples gyro_rates = gyroRates(*imu);
  double offset_s = static_cast<double>(o.prior.time_offset_ns - base_ns) * 1e-9;
  const double min_sigma =
      kMinSigmaSteps * std::max(medianStep(pose_rates.t_s), medianStep(gyro_rates.t_s));
  OffsetSearchOptions so = o.search;
  so.sigma_s = res.search_sigma_s = std::max(o.search.sigma_s, min_sigma);
  res.rate_sigma_s = std::max(o.rate_sigma_s, min_sigma);
  res.accel_sigma_s = std::max(o.accel_sigma_s, min_sigma);
  if (want.time_offset) {
    res.search = searchTimeOffset(pose_rates, gyro_rates, so);
    res.searched = true;
    if (res.search.status != OffsetSearchStatus::kOk) {
      std::string hint;
      switch (res.search.status) {
        case OffsetSearchStatus::kNoRotation:
          hint =
              "; the time offset, the extrinsic rotation and the lever arm cannot be estimated "
              "from this "
              "recording: rotate the rig about at least two axes, or give them";
          break;
        case OffsetSearchStatus::kTooShort:
        case OffsetSearchStatus::kNoMatch:
          hint = "; give the time offset if it is known";
          break;
        default:
          break;
      }
      throw InputError(who + res.search.message + hint);
    }
    offset_s = res.search.offset_s;
  }

  // 2. Rotation, gyro bias, fine offset; then the gyro unit.
  RotationAlignmentOptions ro;
  ro.sigma_s = res.rate_sigma_s;
  ro.gap_factor = o.search.gap_factor;
  ro.estimate_rotation = want.extrinsic_rotation;
  ro.estimate_bias = want.gyro_bias;
  ro.estimate_offset = want.time_offset;
  res.rotation = alignRotationRates(pose_rates, gyro_rates, offset_s, o.prior.marker_R_imu,
                                    o.prior.gyro_bias, ro);
  const double marker_rate_rms = std::sqrt(res.rotation.rate_eigenvalues.sum());
  const bool unit_checkable = marker_rate_rms >= o.search.min_rate_std;
  if (!unit_checkable)
    cal.notes.push_back(
        fmt("the gyro's unit is not checked: the marker hardly turns (rate RMS %.3g rad/s)",
            marker_rate_rms));
  switch (unit_checkable ? classifyGyroRatio(res.rotation.rate_ratio) : GyroUnit::kRadPerSecond) {
    case GyroUnit::kRadPerSecond:
      break;
    case GyroUnit::kDegPerSecond: {
      const std::string what =
          fmt("the gyro looks like it is in deg/s, not rad/s: its rates are %.2f times the "
              "pose stream's (180/pi = 57.30)",
              res.rotation.rate_ratio);
      if (!o.convert_units) throw InputError(imu_in.path + ": " + what + "; multiply it by pi/180");
      res.gyro_scale = 1.0 / kDegPerRad;
      cal.notes.push_back(what + "; converted (x pi/180)");
      imu_converted = scaledImu(*imu, res.gyro_scale, 1.0);
      imu = &*imu_converted;
      gyro_rates = gyroRates(*imu);
      res.rotation = alignRotationRates(pose_rates, gyro_rates, offset_s, o.prior.marker_R_imu,
                                        o.prior.gyro_bias * res.gyro_scale, ro);
      break;
    }
    case GyroUnit::kUnknown:
      throw InputError(
          who + fmt("the gyro's rates are %.3g times the pose stream's at the time offset found "
                    "(expected 1 for rad/s): wrong unit, wrong column, or a different rigid body?",
                    res.rotation.rate_ratio));
  }
  const RotationAlignment& ra = res.rotation;
  const Eigen::Matrix3d cov_theta = ra.covariance.topLeftCorner<3, 3>();
  const Eigen::Matrix3d cov_bg = ra.covariance.block<3, 3>(3, 3);
  const double offset_std = std::sqrt(ra.covariance(6, 6));
  if (want.time_offset) {
    cal.estimated.time_offset = true;
    if (offset_std <= o.max_time_offset_std_s) {
      cal.observable.time_offset = true;
      cal.time_offset_ns = base_ns + std::llround(ra.offset_s * 1e9);
      cal.std_dev.time_offset_s = offset_std;
    } else {
      cal.notes.push_back(
          fmt("time offset not observable: its std would be %.3g ms (bound %.3g ms); kept at the "
              "prior",
              offset_std * 1e3, o.max_time_offset_std_s * 1e3));
    }
  }
  if (want.extrinsic_rotation) {
    cal.estimated.extrinsic_rotation = true;
    const double s = weakestStd(cov_theta);
    if (s <= o.max_rotation_std_rad) {
      cal.observable.extrinsic_rotation = true;
      cal.marker_R_imu = ra.marker_R_imu;
      cal.std_dev.rotation_rad = diagStd(cov_theta);
    } else {
      const Eigen::Vector3d ev = ra.rate_eigenvalues.cwiseMax(0.0).cwiseSqrt();
      cal.notes.push_back(
          fmt("extrinsic rotation not observable: its std about the weakest axis would be %.3g deg "
              "(bound %.3g deg); the marker's rotation rate has RMS %.3g, %.3g, ",
              s * kRadToDeg, o.max_rotation_std_rad * kRadToDeg, ev[0], ev[1]) +
          fmt("%.3g rad/s along its principal axes (turn about at least two axes); kept at the "
              "prior",
              ev[2]));
    }
  }
  if (want.gyro_bias) {
    cal.estimated.gyro_bias = true;
    cal.gyro_bias = ra.gyro_bias;
    if (const Eigen::Vector3d sd = diagStd(cov_bg); sd.allFinite()) {
      cal.observable.gyro_bias = true;
      cal.std_dev.gyro_bias_rad_s = sd;
    }
  }
  // The rotation and offset that step 3 uses: estimated ones if observable, else the priors.
  const bool offset_known = !want.time_offset || cal.observable.time_offset;
  const bool rotation_known = !want.extrinsic_rotation || cal.observable.extrinsic_rotation;
  const double offset_used_s = static_cast<double>(cal.time_offset_ns - base_ns) * 1e-9;

  // 3. Lever arm, accelerometer bias, gravity.
  const bool step3 = want.lever_arm || want.gravity || want.accel_bias;
  if (step3 && !(offset_known && rotation_known)) {
    // Wanted but not determined: estimated (to be), not observable, kept at the prior.
    cal.estimated.lever_arm = want.lever_arm;
    cal.estimated.accel_bias = want.accel_bias;
    cal.estimated.gravity = want.gravity;
    cal.notes.push_back(
        std::string("lever arm, gravity and accelerometer bias not estimated: they need the ") +
        (offset_known ? "extrinsic rotation" : "time offset") + ", which is not observable here");
  } else if (step3) {
    LeverArmOptions lo;
    lo.sigma_s = res.accel_sigma_s;
    lo.gap_factor = o.search.gap_factor;
    lo.gravity_magnitude = o.gravity_magnitude;
    const LeverArmProblem problem(poses, *imu, offset_used_s, cal.marker_R_imu, cal.gyro_bias, lo);
    LeverArmState state;
    state.lever_arm = o.prior.marker_p_imu;
    state.accel_bias = o.prior.accel_bias;
    // A gravity to estimate starts along the prior with the assumed magnitude; a given one is used
    // as given.
    state.gravity = want.gravity
                        ? Eigen::Vector3d(o.prior.gravity_world.normalized() * o.gravity_magnitude)
                        : o.prior.gravity_world;
    state.lever_arm_free = want.lever_arm;
    state.accel_bias_free = want.accel_bias;
    state.gravity_free = want.gravity;
    bool lever_ok = want.lever_arm, bias_ok = want.accel_bias, gravity_ok = want.gravity;
    for (int round = 0; round < 4; ++round) {
      res.lever_arm = problem.solve(state);
      const LeverArmSolution& s = res.lever_arm;
      // The accelerometer must explain the poses' acceleration: a residual as large as the
      // motion itself means the two do not measure the same thing in the same units.
      if (problem.motionRms() > kMinMotionRms &&
          s.residual_rms > kMaxResidualToMotion * problem.motionRms())
        throw InputError(
            who +
            fmt("the accelerometer does not match the poses' acceleration: %.3g m/s^2 RMS left "
                "unexplained of %.3g m/s^2 of motion: are the positions in metres (not mm or "
                "cm), and the accelerometer the specific force in the IMU frame?",
                s.residual_rms, problem.motionRms()));
      const double s_bias = weakestStd(Eigen::Matrix3d(s.covariance.block<3, 3>(3, 3)));
      const double s_lever = weakestStd(Eigen::Matrix3d(s.covariance.topLeftCorner<3, 3>()));
      if (state.accel_bias_free && s_bias > o.max_accel_bias_std_m_s2) {
        state.accel_bias_free = false;
        bias_ok = false;
        cal.notes.push_back(
            fmt("accelerometer bias not observable: its std would be %.3g m/s^2 (bound %.3g; it is "
                "confounded with gravity unless the rig turns); kept at the prior",
                s_bias, o.max_accel_bias_std_m_s2));
        continue;
      }
      if (state.lever_arm_free && s_lever > o.max_lever_arm_std_m) {
        state.lever_arm_free = false;
        lever_ok = false;
        const Eigen::Vector3d axis =
            weakestAxis(Eigen::Matrix3d(s.covariance.topLeftCorner<3, 3>()));
        cal.notes.push_back(
            fmt("lever arm not observable: its std would be %.3g mm (bound %.3g mm)", s_lever * 1e3,
                o.max_lever_arm_std_m * 1e3) +
            " along the marker axis " + vec(axis, "%.2f") +
            " (it needs rotation about the other axes); kept at the prior");
        continue;
      }
      if (state.gravity_free && s.gravity_direction_std > o.max_gravity_std_rad) {
        state.gravity_free = false;
        gravity_ok = false;
        cal.notes.push_back(fmt(
            "gravity not observable: its direction std would be %.3g deg (bound %.3g deg); kept "
            "at the prior",
            s.gravity_direction_std * kRadToDeg, o.max_gravity_std_rad * kRadToDeg));
        continue;
      }
      break;
    }
    res.lever_arm_solved = true;
    const LeverArmSolution& s = res.lever_arm;
    cal.estimated.lever_arm = want.lever_arm;
    cal.estimated.accel_bias = want.accel_bias;
    cal.estimated.gravity = want.gravity;
    if (lever_ok) {
      cal.observable.lever_arm = true;
      cal.marker_p_imu = s.state.lever_arm;
      cal.std_dev.translation_m = diagStd(s.covariance.topLeftCorner<3, 3>());
    }
    if (bias_ok) {
      cal.observable.accel_bias = true;
      cal.accel_bias = s.state.accel_bias;
      cal.std_dev.accel_bias_m_s2 = diagStd(s.covariance.block<3, 3>(3, 3));
    }
    if (gravity_ok) {
      cal.observable.gravity = true;
      cal.gravity_world = s.state.gravity;
      cal.std_dev.gravity_m_s2 = s.gravity_std;
      cal.std_dev.gravity_direction_rad = s.gravity_direction_std;
      if (std::abs(s.free_gravity_magnitude / o.gravity_magnitude - 1.0) > 0.05)
        cal.notes.push_back(fmt(
            "the accelerometer's gravity magnitude is %.3f m/s^2, %.1f %% from the %.3f assumed: "
            "accelerometer scale or unit?",
            s.free_gravity_magnitude,
            100.0 * (s.free_gravity_magnitude / o.gravity_magnitude - 1.0), o.gravity_magnitude));
    }
  }
  res.wall_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  res.cpu_seconds = cpuSeconds() - cpu0;
  return res;
}

std::string formatInitializerSummary(const InitializerResult& r) {
  const Calibration& c = r.calibration;
  std::string s = "calibration initializer (" + fmt("%.3f s", r.wall_seconds) + "):\n";
  auto flag = [](bool estimated, bool observable) {
    return !estimated   ? std::string(" (given)")
           : observable ? std::string()
                        : std::string(" (NOT observable: prior)");
  };
  s += fmt("  time offset   %.9f s", static_cast<double>(c.time_offset_ns) * 1e-9);
  if (c.std_dev.time_offset_s) s += fmt(" +- %.3f ms", *c.std_dev.time_offset_s * 1e3);
  if (r.searched)
    s += fmt("  (correlation %.3f, peak ratio %.2f)", r.search.correlation, r.search.peak_ratio);
  s += flag(c.estimated.time_offset, c.observable.time_offset) + "\n";
  const Eigen::Quaterniond& q = c.marker_R_imu;
  s += fmt("  rotation_xyzw (%.6f, %.6f, %.6f, ", q.x(), q.y(), q.z()) + fmt("%.6f)", q.w());
  if (c.std_dev.rotation_rad)
    s += " +- " + vec(*c.std_dev.rotation_rad * kRadToDeg, "%.3f") + " deg";
  s += flag(c.estimated.extrinsic_rotation, c.observable.extrinsic_rotation) + "\n";
  s += "  lever arm     " + vec(c.marker_p_imu * 1e3, "%.2f") + " mm";
  if (c.std_dev.translation_m) s += " +- " + vec(*c.std_dev.translation_m * 1e3, "%.2f") + " mm";
  s += flag(c.estimated.lever_arm, c.observable.lever_arm) + "\n";
  s += "  gravity       " + vec(c.gravity_world, "%.4f") + " m/s^2";
  if (c.std_dev.gravity_direction_rad)
    s += fmt(" +- %.3f deg", *c.std_dev.gravity_direction_rad * kRadToDeg);
  s += flag(c.estimated.gravity, c.observable.gravity) + "\n";
  s += "  gyro bias     " + vec(c.gyro_bias, "%.5f") + " rad/s\n";
  s += "  accel bias    " + vec(c.accel_bias, "%.4f") + " m/s^2\n";
  for (const std::string& n : c.notes) s += "  note: " + n + "\n";
  return s;
}

}  // namespace dqpose::fusion::calib
