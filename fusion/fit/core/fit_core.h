// The fit driver, whatever the trajectory representation and the spline order (internal;
// compiled once): the measurement bookkeeping, the IMU / bias / gravity / calibration
// parameters, the per-segment stacking of residual blocks, the Ceres or banded solve, the rounds
// loop with noise and smoothness re-estimation and outlier gating, the cross-validated IMU
// weights, the calibration sigmas, the final statistics and the FitResult.
//
// FitCore owns everything but the control points and the residual costs: those are the
// trajectory model's (trajectory_model.h), a class derived from FitCore per (representation, K)
// in fit/model/ (fit_split_fitter.h, fit_dq_fitter.h). The order K is setup_.order here; the
// rows' basis weights are K per row in flat arrays (poseBasis, imuBasisD1, imuBasisD2).
// A model may put per-measurement costs through addStacked(segment, group, ...): the costs of
// one spline segment and group are stacked into one Ceres residual block (fusion/fit/solver/
// stacked_cost.h: the same objective, robust loss included); FitCore adds the stacks to the
// problem at the end of buildProblem.
// Solve: by default the envelope Levenberg-Marquardt of fusion/fit/solver/banded_solver.h on the
// same Ceres problem (structure analysed once for all rounds; the model's bandBlocks list the
// control point blocks in time order, the bias knots are interleaved after them by the solver,
// gravity, the intrinsics and the calibration blocks form the border); FitSolver::kCeres:
// ceres::Solve with SPARSE_NORMAL_CHOLESKY (Eigen's simplicial Cholesky preferred). Both start
// near Gauss-Newton (radius 1e12). FitOptions::log (set by `dqpose fuse` under
// DQPOSE_FIT_DEBUG) gets the stage timings, a per-round line (banded) or Ceres' per-iteration
// lines and full report. A solver failure throws detail::SolverFailure, which fitTrajectory
// returns as FitResult::status.
// The models and the estimation rules are documented in fit.h, noise_estimation.h and the
// residual headers; the driver only sequences them. Its definitions, one stage per file:
// fit_core.cpp (rounds loop, set-up), fit_build.cpp (problem, first-round gates),
// fit_solve.cpp, fit_reestimate.cpp (noise, smoothness, IRLS gates), fit_weights.cpp
// (cross-validation of the IMU inflations), fit_statistics.cpp (calibration sigmas, final
// statistics, FitResult).
#pragma once

#include <ceres/problem.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "fusion/fit/core/fit_rows.h"
#include "fusion/fit/core/trajectory_model.h"
#include "fusion/fit/fit.h"
#include "fusion/fit/fit_internal.h"
#include "fusion/fit/model/bias_model.h"
#include "fusion/fit/model/gravity.h"
#include "fusion/fit/model/imu_calibration.h"
#include "fusion/fit/model/imu_gate.h"
#include "fusion/fit/model/imu_residual.h"
#include "fusion/fit/solver/banded_solver.h"
#include "fusion/fit/solver/stacked_cost.h"

namespace dqpose::fusion::detail::fitcore {

class FitCore : public TrajectoryModel {
 public:
  FitCore(FitSetup setup, const FitOptions& options);
  ~FitCore() override;

  /// The whole fit (initialize, build, rounds, statistics).
  FitResult run();

 protected:
  /// What the fit is doing now (the out-of-memory message, fitTrajectory).
  void setStage(std::string what, std::size_t bytes = 0);
  /// The spline order K.
  int order() const { return setup_.order; }

  // ---------------------------------------------------------------- set-up (fit_core.cpp)
  void initialize();
  void initializeImu();
  void updateImuWeights();
  void updateSqrtLambda();

  /// The calibration at its blocks' current values (imu_calibration.h).
  ImuCalibration calibration() const;
  /// The calibration at the values of a residual's calibration blocks b (gyro: rotation,
  /// offset, drift; accelerometer: rotation, lever arm, offset, drift); with the calibration
  /// fixed, fixed_calibration_ (b is not read).
  ImuCalibration calibrationAt(double const* const* b, bool gyro) const;
  /// The calibration blocks of a gyro residual (rotation, offset, drift) / of an accelerometer
  /// residual (rotation, lever arm, offset, drift), in that order; none with the calibration
  /// fixed (calibration_fixed_).
  void gyroCalibrationBlocks(std::vector<double*>* blocks);
  void accelCalibrationBlocks(std::vector<double*>* blocks);
  /// accelCalibrationBlocks, const (raw residual evaluation); p must have room for 4.
  void accelCalibrationParams(const double** p) const;
  /// Appends the gyro-bias knots and E_g of an IMU row to blocks.
  void gyroBlocks(const ImuRow& row, std::vector<double*>* blocks);
  /// Appends the accel-bias knots, gravity and E_a of an IMU row to blocks.
  void accelBlocks(const ImuRow& row, std::vector<double*>* blocks);
  /// The same, const (raw residual evaluation); p must have room. Returns the count.
  int gyroParams(const ImuRow& row, const double** p) const;
  int accelParams(const ImuRow& row, const double** p) const;

  /// Basis weights of pose row j (K: B_i(t)) and of IMU row j (K: B_i'(t), B_i''(t)).
  const double* poseBasis(std::size_t j) const {
    return &pose_basis_[static_cast<std::size_t>(order()) * j];
  }
  const double* imuBasisD1(std::size_t j) const {
    return &imu_b1_[static_cast<std::size_t>(order()) * j];
  }
  const double* imuBasisD2(std::size_t j) const {
    return &imu_b2_[static_cast<std::size_t>(order()) * j];
  }

  // ---------------------------------------------------------------- problem (fit_build.cpp)
  /// Stacking groups of one segment (stacked_cost.h); a model puts costs on the same control
  /// points into the same group (split: rotation rows / position rows / accel rows).
  enum Group { kRotGroup = 0, kPosGroup = 1, kAccelGroup = 2, kNumGroups = 3 };
  /// Collects cost (not owned) on blocks into the stack of (segment, group); rows: its rows'
  /// cross-validation groups (StackedCost::Groups, CvGroup).
  void addStacked(int segment, Group group, ceres::CostFunction* cost,
                  const std::vector<double*>& blocks, const StackedCost::Groups& rows = {});
  void buildProblem();
  /// IMU gates of the first round, from the data alone (imu_gate.h).
  void setFirstRoundImuGates();
  /// Sets the gates of every IMU row; returns 1 if one changed, else 0. DQPOSE_FIT_DEBUG /
  /// progress: a line with the counts and limits.
  double applyImuGates(const char* when, const SensorGates& g, const SensorGates& a);
  /// The robust loss is carried by the pose gates: the first round gates out gross outliers by
  /// their neighbours (firstRoundGates), later rounds weight by the fit's residuals (reestimate).
  void setFirstRoundGates();

  // ---------------------------------------------------------------- solve (fit_solve.cpp)
  RoundReport solve(int round, bool last);
  void solveCeres(int max_iterations, bool debug, RoundReport* r);
  /// The banded solver of the problem (built by the first solve, or here for the
  /// cross-validation of a ceres::Solve fit).
  BandedSolver& ensureBanded();
  /// A progress line: to options_.progress, else to options_.log.
  void report(const char* line) const;

  // ---------------------------------------------------------------- estimation
  // (fit_reestimate.cpp)
  void allPoseRaw(std::vector<Eigen::Vector3d>* rot, std::vector<Eigen::Vector3d>* trans) const;
  /// Re-estimates noise (leverage-corrected robust scale, whiteness inflation of the IMU) and
  /// smoothness (Fellner-Schall), gates gross outliers, recentres gravity. Returns the largest
  /// relative change of an estimate.
  double reestimate();
  /// Gates the IMU samples for the next round by the current fit's whitened residuals
  /// (residualImuGates, each sensor on its own); a sample gated out earlier is judged again.
  /// Returns 1 if a gate changed, else 0.
  double setResidualImuGates();
  /// Noise from the robust scale of fitted residuals with mean leverage h: scale / sqrt(1 - h);
  /// NaN (keep the previous estimate) for h > kMaxLeverage, where the fit nearly interpolates the
  /// stream and its residuals say little about the noise (trusting them there let the noise
  /// and the smoothness weight shrink each other to zero round after round).
  static double dofCorrected(double scale, double h);
  /// The gate of a pose cost for the next round: 0 beyond kGateNorm, else the square root of
  /// the loss's IRLS weight at squared whitened norm s.
  double irlsGate(double s) const;

  // ---------------------------------------------------------------- weight selection
  // (fit_weights.cpp)
  /// The cross-validation group of pose row j (read by the models' RowGroupedCost rows).
  int cvGroup(std::size_t j) const { return j < cv_group_.size() ? cv_group_[j] : kFixedRows; }
  /// Chooses the IMU inflations by blocked cross-validation of the pose samples on local
  /// linearizations (fit_weight_selection.h). Returns the largest relative change of a weight.
  double selectWeights();

  // ---------------------------------------------------------------- statistics
  // (fit_statistics.cpp)
  struct StreamStats {
    std::size_t samples = 0, rejected = 0, rot_n = 0, trans_n = 0;
    double rot_sq = 0, trans_sq = 0;
  };
  /// 1-sigma of the border parameters (FitResult::CalibrationSigma) from the banded solver's
  /// border covariance at the solution, scaled by the whitened residuals' variance factor.
  void calibrationSigma();
  void finalStatistics();
  void fillResult(FitResult* r) const;

  FitSetup setup_;
  const FitOptions& options_;
  int n_ = 0;
  std::vector<Eigen::Quaterniond> q0_;  // initial control points (initialControlPoints)
  std::vector<Eigen::Vector3d> p0_;
  std::vector<PoseRow> pose_rows_;
  std::vector<ImuRow> imu_rows_;
  std::vector<double> pose_basis_, imu_b1_,
      imu_b2_;  // K per row (poseBasis, imuBasisD1, imuBasisD2)
  std::vector<double> bg_, ba_;
  double grav_[2] = {0.0, 0.0};
  double eg_[9] = {}, ea_[9] = {};  // IMU scale-misalignment E (M = I + E), row-major
  GravityModel gravity_;
  ImuExtrinsic extrinsic_;  // the start values (gravity initialization)
  // Calibration blocks (imu_calibration.h): rotation phi, lever arm, offset change, drift.
  double cal_rot_[3] = {0.0, 0.0, 0.0}, cal_lever_[3] = {0.0, 0.0, 0.0}, cal_offset_[1] = {0.0},
         cal_drift_[1] = {0.0};
  ImuCalibrationModel cal_model_;
  // The constant-calibration fast path: none of the calibration blocks is estimated, so they
  // keep their start values; the models leave them out of their residual blocks (no constant
  // columns, no time Jacobians) and evaluate every IMU residual at fixed_calibration_, built
  // once by buildProblem (the same ImuCalibration::at values, so the same results bit for bit).
  bool calibration_fixed_ = false;
  ImuCalibration fixed_calibration_;
  FitResult::CalibrationSigma calibration_sigma_;
  BiasKnots bias_knots_;
  std::vector<StreamNoise> noise_;
  double sigma_gyro_ = 1, sigma_accel_ = 1, inv_gyro_ = 1, inv_accel_ = 1;
  bool gyro_given_ = false, accel_given_ = false, walk_given_ = false;
  double gyro_walk_ = 0, accel_walk_ = 0, inv_walk_gyro_ = 1, inv_walk_accel_ = 1;
  double lambda_p_ = 0, lambda_r_ = 0, sqrt_lambda_p_ = 0, sqrt_lambda_r_ = 0;
  bool lambda_given_ = false, has_smoothness_ = false;
  double leverage_gyro_ = 0, leverage_accel_ = 0;
  // IMU model-error inflations (the IMU weight is 1 / (white sigma x inflation)); free: chosen by
  // cross-validation.
  bool inflate_ = true, gyro_free_ = false, accel_free_ = false;
  double gyro_f_ = 1, accel_f_ = 1;
  std::vector<int> cv_group_;  // per pose row: its CvGroup while the windows are linearized
  std::vector<WeightSelection> selections_;
  double rho_rot_ = 0, rho_trans_ = 0;  // lag-one autocorrelation of the pose residuals (final)
  std::vector<double> stream_leverage_rot_, stream_leverage_trans_;
  std::vector<StreamStats> stats_;
  double gyro_sq_ = 0, accel_sq_ = 0;  // over the kept samples (gyro_n_, accel_n_)
  std::size_t gyro_n_ = 0, accel_n_ = 0;
  std::string linear_solver_name_;

  std::vector<std::unique_ptr<BiasWalkCost>> walk_costs_;
  std::vector<std::unique_ptr<IntrinsicPriorCost>> intrinsic_priors_;
  std::vector<std::unique_ptr<StackedCost>> stacks_;  // (segment, group) -> stack, see addStacked
  std::unique_ptr<ceres::Problem> problem_;  // destroyed before the costs (declared after them)
  std::unique_ptr<BandedSolver> banded_;     // FitSolver::kBanded, built by the first solve
};

}  // namespace dqpose::fusion::detail::fitcore
