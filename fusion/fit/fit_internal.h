// Internal pieces of the fitter shared by fit_init.cpp, fit_problem.cpp and fit_report.cpp
// (not part of the public API, fit.h).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "dq/spline/pose_spline.h"
#include "fusion/fit/fit.h"

namespace dqpose::fusion::detail {

/// A pose stream in spline time, quaternions sign-aligned row to row.
struct PreparedStream {
  std::string path;
  bool rotation_only = false;
  std::optional<double> rotation_noise, translation_noise;  // given (discrete std)
  std::vector<double> t;                                    // spline seconds
  std::vector<Eigen::Quaterniond> q;
  std::vector<Eigen::Vector3d> p;
  double median_period = 0;
};

/// IMU samples inside the fitted span, in spline time (pose clock).
struct PreparedImu {
  std::string path;
  std::vector<double> t;
  std::vector<Eigen::Vector3d> gyro, accel;
  double median_period = 0;
  std::size_t repeats_dropped = 0, outside_dropped = 0;
};

/// What the fit is doing, for the out-of-memory message (fitTrajectory owns it; the fitter
/// updates it as it goes).
struct FitStage {
  std::string what = "preparing the inputs";
  std::size_t bytes = 0;  // the size of the allocation being made, when known
};

struct FitSetup {
  FitStage* stage = nullptr;  // may be null
  std::int64_t origin_ns = 0, span_begin_ns = 0, span_end_ns = 0;
  double t_begin = 0, t_end = 0;  // spline seconds
  int order = 4;
  double knot_dt = 0;  // requested (or default) spacing
  bool knot_dt_default = true;
  dq::KnotVector knots;  // uniform, covering [t_begin, t_end] exactly
  std::vector<PreparedStream> streams;
  std::optional<PreparedImu> imu;
  std::vector<std::string> warnings;  // about the inputs (FitResult::warnings)
};

/// Validates inputs and options and converts times (throws InputError).
FitSetup prepareFit(const FitInputs& inputs, const FitOptions& options);

/// The out-of-memory message of a fit: what was being allocated, the data size, what to try.
std::string outOfMemoryMessage(const FitInputs& inputs, const FitStage& stage);

/// Initial control points: per control point (at its Greville abscissa), the Markley mean /
/// mean of stream 0's poses within half a knot spacing if there are >= 3, otherwise linear +
/// SLERP interpolation of stream 0 (clamped at its ends). Rotations sign-aligned in sequence.
void initialControlPoints(const FitSetup& setup, std::vector<Eigen::Quaterniond>* rotations,
                          std::vector<Eigen::Vector3d>* positions);

/// -normalize(sum_k R_WM(t_k) R_MI a_k) with the given rotation spline (gravity.h).
/// Throws InputError if the sum vanishes.
Eigen::Vector3d initialGravityDirection(const PreparedImu& imu,
                                        const dq::RotationSpline<double>& rotation,
                                        const Eigen::Matrix3d& R_MI);

/// Data-driven starting noise (discrete std), upper-bound-like: pose translation
/// 1.4826 MAD(third differences) / sqrt(20), rotation the same on the second differences of
/// the body increments; IMU 1.4826 MAD(second differences) / sqrt(6).
/// Gates of the first solver round against gross outliers (1 keep, 0 out; later rounds gate by
/// the fit's own residuals). Sample j is out when it disagrees with each of the predictions from
/// its neighbours -- the time-weighted interpolations of (j-1, j+1) and (j-2, j+2), the
/// extrapolations of (j-2, j-1) and (j+1, j+2), neighbours within 3 median periods -- by more
/// than gate_norm * sqrt(1.5) * sigma (the midpoint prediction's noise) AND by more than
/// gate_norm * (the median of its +-5 neighbours' disagreements / 1.54: fast motion at a low
/// rate makes every prediction miss by more than the noise, an outlier stands out alone); the
/// best prediction keeps an outlier's neighbours in. A second pass re-judges the kept samples
/// with predictions from kept neighbours only (catches adjacent outliers). No prediction
/// (isolated sample): kept. Rotation (q, disagreement |log(pred^-1 q_j)|) or position (p).
std::vector<double> firstRoundGates(const PreparedStream& s, bool rotation, double sigma,
                                    double gate_norm);
double initialTranslationNoise(const PreparedStream& s);
double initialRotationNoise(const PreparedStream& s);
double initialImuNoise(const std::vector<Eigen::Vector3d>& v);

/// Starting white-noise-acceleration PSD (method of moments on second differences, noise
/// part removed): q = max(var - 6 sigma^2, 0.1 var) / (2/3 dt^3) per axis, var the robust
/// (1.4826 MAD)^2 of the second differences.
double initialTranslationPsd(const PreparedStream& s, double sigma);
double initialRotationPsd(const PreparedStream& s, double sigma);

/// The split R3 x SO3 trajectory of a fit.
class SplitTrajectory final : public Trajectory {
 public:
  explicit SplitTrajectory(dq::PoseSpline<double> spline) : spline_(std::move(spline)) {}
  dq::PoseSample<double> evaluate(double t_s, int derivatives) const override {
    return spline_.evaluate(t_s, derivatives);
  }
  double tMin() const override { return spline_.tMin(); }
  double tMax() const override { return spline_.tMax(); }
  const dq::PoseSpline<double>& spline() const { return spline_; }

 private:
  dq::PoseSpline<double> spline_;
};

}  // namespace dqpose::fusion::detail
