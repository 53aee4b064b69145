// Continuous-time fusion of pose streams and a raw IMU: `dqpose fuse`.
//
// The trajectory is world_T_body(t) as a cumulative B-spline (order K = 3..6, uniform knots),
// split R3 x SO3 (dq/spline/pose_spline.h); body = the frame of the FIRST pose stream (e.g. the
// mocap marker M), time = seconds since its first timestamp. The fitter minimizes (Kalibr / basalt
// / MoCap2GT style, sparse nonlinear least squares on a Ceres problem: Ceres cost functions and
// manifolds, solved by the banded Levenberg-Marquardt of banded_solver.h or by ceres::Solve)
//   sum_streams sum_i rho( |log(q_i^-1 R(t_i))|^2 / sigma_R^2 ) + rho( |p(t_i) - p_i|^2 / sigma_p^2
//   )
// + sum_imu |R_MI^T w(t) + b_g(t) - w_meas|^2 / sigma_g^2 + |f_I(t) + b_a(t) - a_meas|^2 /
// sigma_a^2
// + bias random walk + lambda_p integral |p''|^2 dt + lambda_R integral |alpha|^2 dt
// (residuals: pose_residual.h, imu_residual.h, bias_model.h, gravity.h, smoothness_residual.h).
// Without an IMU it is the smoothing fit of the original study with a translation term.
//
// Noise: a pose stream's level not given is estimated between solver rounds as a robust scale
// (1.4826 MAD) of that stream's residuals, corrected for the fit's degrees of freedom
// (leverage from a banded surrogate of the normal equations, noise_estimation.h); the IMU's
// white level from its own second differences, times an inflation for model error chosen so the
// pose residuals are white (noise_estimation.h); the
// smoothness weights lambda, if not given, by Fellner-Schall (REML-type) updates of the
// white-noise-acceleration prior. The robust loss rho (Cauchy by default) is minimized by
// iteratively reweighted least squares with the solver rounds as the outer iterations: each
// round is a weighted least-squares problem (Gauss-Newton needs a step or two), its pose weights
// rho'(s) from the previous round's residuals; gross outliers (whitened residual > 10) get
// weight 0. The first round's weights come from the data alone: 0 for a pose that disagrees by
// more than 10 sigma with every prediction from its neighbours (detail::firstRoundGates), else 1.
//
// Time: a pose stream's t_ns is its own (all pose streams share the first one's clock); an
// IMU sample at t_imu is at pose time t_imu - time_offset_ns (t_imu = t_pose + offset, the
// MoCap2GT toff_MI convention). All bookkeeping is int64 ns; spline time is double seconds
// since the origin, exact for any offset (even ~1e6 s).
// Bad input (too few poses, no IMU/pose time overlap, all-zero accelerometer, queries
// outside the fitted span, unsupported options) throws InputError with a clear message.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "dq/pose_coupling.h"
#include "dq/spline/pose_spline.h"
#include "fusion/fit/fit_span.h"
#include "fusion/fit/fit_weight_selection.h"
#include "fusion/io/pose_log.h"

namespace dqpose::fusion {

/// Trajectory representation: split R3 x SO3 (default) or coupled SE3 (dual quaternion); the
/// same enum as the interpolating B-spline's.
using Coupling = dq::PoseCoupling;
/// Robust loss on the pose residual blocks (scale: whitened residual norm 4 for Cauchy, 3 for
/// Huber).
enum class RobustLoss { kNone, kHuber, kCauchy };
/// How residual Jacobians are computed: analytic (default, fast) or central numeric
/// differences of the templated functors (the original study's approach; for benchmarks).
/// (Automatic differentiation of the same functors is exercised by the residual tests.)
enum class FitSolver { kBanded, kCeres };

enum class Differentiation { kAnalytic, kNumeric };

/// One stream of world_T_body measurements (same world, body and clock as the first stream).
struct PoseStream {
  PoseLog log;
  bool rotation_only = false;                 ///< `--orientations`: constrains rotation only
  std::optional<double> rotation_noise_rad;   ///< discrete std per axis; nullopt: estimated
  std::optional<double> translation_noise_m;  ///< discrete std per axis; nullopt: estimated
};

/// IMU noise as continuous densities (Kalibr convention); nullopt: estimated (white noise) or
/// the documented default (random walks, see FitOptions).
struct ImuNoiseOptions {
  std::optional<double> accel;       ///< m/s^2/sqrt(Hz)
  std::optional<double> accel_walk;  ///< m/s^3/sqrt(Hz)
  std::optional<double> gyro;        ///< rad/s/sqrt(Hz)
  std::optional<double> gyro_walk;   ///< rad/s^2/sqrt(Hz)
};

struct FitInputs {
  std::vector<PoseStream> streams;  ///< streams[0] must be a full pose stream
  std::optional<ImuLog> imu;
};

struct FitOptions {
  int order = 4;                    ///< spline order K, 3 .. 6
  std::optional<double> knot_dt_s;  ///< nullopt: defaultKnotSpacing()
  Coupling coupling = Coupling::kSplit;
  RobustLoss robust = RobustLoss::kCauchy;
  double gravity_magnitude = 9.81;  ///< m/s^2
  /// lambda of the smoothness prior, used for both lambda_p [s^3/m^2] and lambda_R [s^3/rad^2];
  /// 0 disables it; nullopt: estimated (white-noise-acceleration PSD q, lambda = 1/q).
  std::optional<double> smoothness;
  ImuNoiseOptions imu_noise;
  Eigen::Quaterniond marker_R_imu = Eigen::Quaterniond::Identity();  ///< M_T_I rotation
  Eigen::Vector3d marker_p_imu = Eigen::Vector3d::Zero();            ///< M_T_I translation [m]
  std::int64_t time_offset_ns = 0;  ///< t_imu = t_pose + offset (+ drift term), start value
  /// Clock drift [s/s], start value: t_imu = t_pose + offset + time_drift (t_pose - t0), t0 the
  /// first pose of stream 0 (fusion/fit/model/imu_calibration.h).
  double time_drift = 0.0;
  /// Calibration refined inside the fit (border parameters, fusion/fit/model/imu_calibration.h);
  /// false: held at the values above (constant blocks).
  bool estimate_time_offset = false;
  bool estimate_time_drift = false;
  bool estimate_extrinsic_rotation = false;
  bool estimate_lever_arm = false;
  /// The start of g_W (estimated) or its fixed value (estimate_gravity false); nullopt: the
  /// mean-specific-force rule (estimated) or (0, 0, -G) (fixed). Its magnitude is replaced by G.
  std::optional<Eigen::Vector3d> gravity_world;
  /// Constant start (estimated) or fixed values (estimate_biases false) of the biases; nullopt: 0.
  std::optional<Eigen::Vector3d> gyro_bias, accel_bias;
  /// The IMU is weighted with its white-noise level (the given --imu-noise density, else the
  /// data-driven estimate) times an inflation for model error (vibration, scale errors, the
  /// tracker's own correlated errors), chosen after the first round for the best prediction of
  /// held-out poses (fit_weight_selection.h). false (`--imu-noise-fixed`): inflation 1.
  bool inflate_imu_noise = true;
  /// Fixed inflations instead of the chosen ones (benchmarks' weight grids); nullopt: chosen.
  std::optional<double> accel_inflation, gyro_inflation;
  /// Windows, chunks and folds of the weight selection (fit_weight_selection.h).
  CvSettings cross_validation;
  bool estimate_biases = true;   ///< false: biases fixed at zero
  bool estimate_gravity = true;  ///< false: g_W = (0, 0, -G) (z-up world)
  /// Estimate IMU scale-misalignment matrices M_g = I + E_g, M_a = I + E_a (9 + 9 parameters,
  /// Kalibr's scale-misalignment model) with a zero-mean prior of std intrinsics_prior.
  bool estimate_intrinsics = false;
  double intrinsics_prior = 0.02;
  double bias_knot_spacing_s = 10.0;   ///< bias spline knot spacing; constant if the IMU span < 2x
  double default_accel_walk = 6.0e-3;  ///< assumed when not given [m/s^3/sqrt(Hz)]
  double default_gyro_walk = 4.0e-5;   ///< assumed when not given [rad/s^2/sqrt(Hz)]
  /// Solver rounds at most (noise, smoothness and robust weights re-estimated between them;
  /// the middle ones take one step; they end early once the estimates move by < 1 %). 0: 4 with
  /// an IMU, 16 without (there the smoothness weights are the only estimate, Fellner-Schall
  /// converges linearly -- about 4x per round from the data-driven start -- and a round costs
  /// milliseconds).
  int rounds = 0;
  int max_iterations = 30;           ///< of the first round (twice this) and the last
  double function_tolerance = 1e-5;  ///< Ceres relative cost decrease tolerance (1e-5: tighter
                                     ///< moved the real-data fit by < 0.1 %, SPEED)
  double parameter_tolerance = 1e-9;
  double gradient_tolerance = 1e-12;
  int num_threads = 2;
  Differentiation differentiation = Differentiation::kAnalytic;
  /// kBanded: banded Levenberg-Marquardt on the Ceres problem (fusion/fit/solver/banded_solver.h,
  /// the structure analysed once for all rounds); kCeres: ceres::Solve, SPARSE_NORMAL_CHOLESKY.
  /// Same objective, same trust-region rule.
  FitSolver solver = FitSolver::kBanded;
  /// Progress lines (round, iterations, cost); nullptr: silent.
  std::function<void(const std::string&)> progress;
  /// Debug lines (stage timings, per-round solver statistics, Ceres' full report, and the
  /// progress lines when `progress` is not set), complete and without a newline; nullptr: none.
  /// The library never prints; `dqpose fuse` sets this when DQPOSE_FIT_DEBUG is set.
  std::function<void(const std::string&)> log;
};

/// world_T_body(t) of a fit, t in seconds since FitResult::origin_ns.
class Trajectory {
 public:
  virtual ~Trajectory() = default;
  /// Pose and derivatives (body angular velocity/acceleration, world velocity/acceleration).
  virtual dq::PoseSample<double> evaluate(double t_s, int derivatives = 0) const = 0;
  virtual double tMin() const = 0;
  virtual double tMax() const = 0;
};

/// Noise of one stream as used in the last round (discrete std per axis) and its residuals.
struct StreamReport {
  std::string path;
  std::string kind;                                  ///< "poses", "orientations", "gyro", "accel"
  std::size_t samples = 0;                           ///< measurements used by the fit
  std::size_t rejected = 0;                          ///< gated out as gross outliers (pose streams)
  double rotation_sigma = 0, translation_sigma = 0;  ///< poses [rad], [m]
  double sigma = 0;                                  ///< gyro [rad/s], accel [m/s^2] (discrete)
  double density = 0;                                ///< gyro / accel continuous density
  bool estimated = false;                            ///< the noise was estimated from the data
  bool rotation_given = false, translation_given = false;  ///< poses: which levels were given
  double rotation_rms = 0, translation_rms = 0;  ///< unwhitened residual RMS (inliers) [rad], [m]
  double rms = 0;                                ///< gyro [rad/s], accel [m/s^2]
  /// gyro / accel with estimated noise: sigma = white_sigma * inflation, the inflation chosen
  /// so the pose residuals are white (noise_estimation.h); whiteness_rho = their lag-one
  /// autocorrelation at the last update (translation for accel, rotation for gyro).
  double white_sigma = 0;
  double inflation = 1;
  double whiteness_rho = 0;
  double leverage = 0;  ///< mean leverage used in the estimate
};

struct RoundReport {
  int iterations = 0;
  double initial_cost = 0, final_cost = 0;
  double seconds = 0;
  std::string termination;
};

/// How fitTrajectory ended. kSolverFailed: the solver could not evaluate the residuals at the
/// start point or could not solve a step (FitResult::status_message says which); the result
/// then holds no trajectory and nothing else of it is meaningful.
enum class FitStatus { kOk, kSolverFailed };

struct FitResult {
  FitStatus status = FitStatus::kOk;
  std::string status_message;  ///< why, when status != kOk
  std::shared_ptr<const Trajectory> trajectory;
  std::int64_t origin_ns = 0;                       ///< spline t = 0 (first pose of stream 0)
  std::int64_t span_begin_ns = 0, span_end_ns = 0;  ///< fitted span (pose clock, fitSpan)
  Coupling coupling = Coupling::kSplit;
  int order = 4;
  double knot_dt_s = 0;
  bool knot_dt_default = true;
  int num_control_points = 0;
  std::vector<StreamReport> streams;  ///< pose streams, then gyro, accel
  // IMU
  bool has_imu = false;
  std::size_t imu_samples = 0, imu_repeats_dropped = 0, imu_outside_dropped = 0;
  double accel_walk = 0, gyro_walk = 0;  ///< densities used
  bool walk_given = false;
  std::vector<double> bias_knot_times_s;               ///< spline seconds
  std::vector<Eigen::Vector3d> gyro_bias, accel_bias;  ///< per bias knot
  Eigen::Vector3d gravity = Eigen::Vector3d::Zero();   ///< g_W [m/s^2]
  Eigen::Matrix3d gyro_intrinsics =
      Eigen::Matrix3d::Identity();  ///< M_g (identity unless estimated)
  Eigen::Matrix3d accel_intrinsics = Eigen::Matrix3d::Identity();  ///< M_a
  Eigen::Quaterniond marker_R_imu = Eigen::Quaterniond::Identity();
  Eigen::Vector3d marker_p_imu = Eigen::Vector3d::Zero();
  std::int64_t time_offset_ns = 0;
  double time_drift = 0.0;  ///< [s/s] (FitOptions::time_drift)
  /// The largest shift of an IMU sample's time from its segment association (|t(u) - u|, s).
  double max_time_shift_s = 0.0;
  /// 1-sigma of the border parameters from the fit's covariance: the inverse of the border's
  /// Schur complement at the solution, times the whitened residuals' variance factor
  /// (covariance_scale = 2 cost / (rows - columns)). Zero for a parameter held fixed.
  struct CalibrationSigma {
    bool available = false;
    double time_offset_s = 0, time_drift = 0;
    Eigen::Vector3d rotation_rad = Eigen::Vector3d::Zero();  ///< right perturbation of R_MI
    Eigen::Vector3d lever_arm_m = Eigen::Vector3d::Zero();
    Eigen::Vector3d gravity_m_s2 = Eigen::Vector3d::Zero();  ///< per component of g_W
    double gravity_direction_rad = 0;                        ///< largest std of the direction
    double covariance_scale = 1;
    /// Smallest eigenvalue / largest of the free border block's correlation matrix (near 0:
    /// a direction the data do not determine).
    double min_correlation_eigenvalue = 1;
  } calibration_sigma;
  // smoothness
  double lambda_position = 0, lambda_rotation = 0;
  bool smoothness_estimated = false;
  // solver
  std::vector<RoundReport> rounds;
  int iterations = 0;
  double initial_cost = 0, final_cost = 0;
  double wall_seconds = 0, cpu_seconds = 0;
  std::string linear_solver;
  std::vector<std::string> estimated;  ///< what was estimated ("biases", "gravity")
  /// The weights chosen by cross-validation (fit_weight_selection.h): the accel and gyro
  /// inflations; empty without an IMU or when they were given or fixed.
  std::vector<WeightSelection> weight_selection;
  /// Streams left out as repeats of an earlier one, and given noise levels the residuals
  /// contradict by more than 3x (fitWarnings); `dqpose fuse` prints them on stderr.
  std::vector<std::string> warnings;
};

/// One line per stream whose given noise (--pose-noise, --orientation-noise, --imu-noise) its
/// residuals contradict by more than a factor 3, either way: the stream, both numbers and what
/// to do. Pose residuals are compared after the leverage correction (rms / sqrt(1 - leverage)),
/// IMU residuals against the given white level.
std::vector<std::string> fitWarnings(const FitResult& result);

/// The default knot spacing [s] for these inputs (documented rule, see fit_init.cpp):
/// no IMU: the first stream's median sample period, clamped to [2.5 ms, 50 ms];
/// with IMU: 10 ms, or coarser for slow motion (see fit_init.cpp).
double defaultKnotSpacing(const FitInputs& inputs, const FitOptions& options);

/// Fits the trajectory. Throws InputError for bad inputs / unsupported options; a solver failure
/// is a result (FitResult::status), not an exception.
FitResult fitTrajectory(const FitInputs& inputs, const FitOptions& options);

/// world_T_body at the given times (pose clock, int64 ns), as a log (path empty). Output
/// quaternion signs are continuous from row to row. A time outside the fitted span throws
/// InputError (checkQueryTimes), or with clamp takes the pose at the nearest end (the row keeps
/// its own timestamp, as `interp --clamp`).
PoseLog sampleTrajectory(const FitResult& result, const std::vector<std::int64_t>& t_ns,
                         bool clamp = false);

/// The --report JSON (2-space indented, ends with '\n'); keys documented in fit_report.cpp.
std::string formatFitReportJson(const FitResult& result);
/// The one-screen summary printed on stderr.
std::string formatFitSummary(const FitResult& result);

}  // namespace dqpose::fusion
