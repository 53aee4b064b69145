// What the continuous-time fitters share, whatever the trajectory representation: the
// measurement bookkeeping, the IMU / bias / gravity parameters, the per-segment stacking of
// residual blocks, the Ceres solve, the rounds loop with noise and smoothness re-estimation and
// outlier gating, the final statistics and the FitResult (internal; used by the split fitter
// fit_split_fitter.h and the coupled fitter fit_dq_fitter.h).
//
// FitCore<K, Derived> (CRTP) owns everything but the control points and the residual costs.
// Derived (a fitter of one trajectory representation) provides, as members FitCore can call
// (befriend FitCore):
//   void initControlPoints(const std::vector<Eigen::Quaterniond>& q0, const std::vector<Eigen::Vector3d>& p0);
//       start values (initialControlPoints of stream 0) and their parameter blocks in problem_
//       (called by buildProblem, after problem_ exists; q0 / p0 also seed gravity)
//   void addCosts();
//       every measurement and smoothness cost (called once by buildProblem, after pose_rows_,
//       imu_rows_, the bias / gravity / intrinsic blocks and has_smoothness_ are set): the split
//       fitter adds one residual block per segment and kind; the coupled fitter per-measurement
//       costs through addStacked
//   void poseRaw(std::size_t j, Eigen::Vector3d* rot, Eigen::Vector3d* trans) const;   unwhitened [rad], [m]
//   Eigen::Vector3d gyroRaw(std::size_t j) const;  Eigen::Vector3d accelRaw(std::size_t j) const;
//   void setPoseGates(std::size_t j, double rot_gate, double pos_gate);
//   void setImuGates(std::size_t j, double gyro_gate, double accel_gate);
//   void addSmoothnessSurrogate(BandedSpd* Nt, BandedSpd* Nr) const;
//   SmoothnessTerms smoothnessTerms(const BandedSpd& Nt, const BandedSpd& Nr) const;
//       tr(N^-1 S) and c^T S c of the translation and rotation priors (Fellner-Schall)
//   std::shared_ptr<const Trajectory> makeTrajectory() const;  Coupling coupling() const;
// A fitter may put per-measurement costs through addStacked(segment, group, ...): the costs of
// one spline segment and group are stacked into one Ceres residual block (fusion/fit/solver/stacked_cost.h:
// the same objective, robust loss included); FitCore adds the stacks to the problem at the end of
// buildProblem.
// Solve: by default the envelope Levenberg-Marquardt of fusion/fit/solver/banded_solver.h on the same Ceres
// problem (structure analysed once for all rounds; Derived::bandBlocks(std::vector<double*>*)
// lists the control point blocks in time order, the bias knots are interleaved after them by
// the solver, gravity and the intrinsics form the border); FitSolver::kCeres: ceres::Solve with
// SPARSE_NORMAL_CHOLESKY (Eigen's simplicial Cholesky preferred). Both start near Gauss-Newton
// (radius 1e12). FitOptions::log (set by `dqpose fuse` under DQPOSE_FIT_DEBUG) gets the stage
// timings, a per-round line (banded) or Ceres' per-iteration lines and full report. A solver
// failure throws detail::SolverFailure, which fitTrajectory returns as FitResult::status.
// The models and the estimation rules are documented in fit.h, noise_estimation.h and the
// residual headers; this file only sequences them.
#pragma once

#include <ceres/ceres.h>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "dq/spline/pose_spline.h"
#include "dq/spline/basis.h"
#include "fusion/fit/solver/banded_solver.h"
#include "fusion/fit/model/bias_model.h"
#include "fusion/fit/fit.h"
#include "fusion/fit/fit_internal.h"
#include "fusion/fit/model/gravity.h"
#include "fusion/fit/model/imu_calibration.h"
#include "fusion/fit/model/imu_gate.h"
#include "fusion/fit/model/imu_residual.h"
#include "fusion/fit/solver/noise_estimation.h"
#include "fusion/fit/solver/ceres_iteration_log.h"
#include "fusion/fit/solver/solver_failure.h"
#include "fusion/fit/fit_weight_selection.h"
#include "fusion/fit/solver/stacked_cost.h"

namespace fusion::detail::fitcore {

constexpr double kCauchyScale = 4.0;  // whitened residual norm where the Cauchy loss halves the weight
constexpr double kHuberScale = 3.0;
constexpr double kGateNorm = 10.0;  // whitened residual norm beyond which a pose block is gated out
// The problem is close to linear least squares with very smooth (low-eigenvalue) modes; a small
// initial trust region (Ceres' 1e4) damps them so much that every round crawled through 15-60
// iterations. Start near Gauss-Newton; LM still shrinks on a bad step.
constexpr double kInitialTrustRegionRadius = 1e12;
constexpr int kRoundsWithImu = 4, kRoundsWithoutImu = 16;  // FitOptions::rounds = 0
constexpr double kInitialInflation = 10.0;  // IMU model-error inflation of the first round (estimated white level)

/// Row groups of the cross-validation's window linearization (BandedSolver::linearizeWindow,
/// fit_weight_selection.h): what a residual row is, so its weight can be changed or zeroed.
enum CvGroup { kFixedRows = 0, kGyroRows = 1, kAccelRows = 2, kRotationPriorRows = 3, kPositionPriorRows = 4, kFirstFold = 5 };
constexpr double kMaxLeverage = 0.9;  // above it, a stream's noise is not re-estimated

/// Noise of one pose stream (discrete std per axis) and its inverse, read by the costs.
struct StreamNoise {
  double sigma_rot = 1e-3, sigma_trans = 1e-3;
  double inv_rot = 1e3, inv_trans = 1e3;
  bool rot_given = false, trans_given = false;
  void set(double rot, double trans) {
    sigma_rot = rot;
    sigma_trans = trans;
    inv_rot = 1.0 / rot;
    inv_trans = 1.0 / trans;
  }
};

/// The IRLS weight of a squared whitened norm s under the fitter's robust loss.
inline double robustWeight(RobustLoss loss, double s) {
  switch (loss) {
    case RobustLoss::kCauchy: return 1.0 / (1.0 + s / (kCauchyScale * kCauchyScale));
    case RobustLoss::kHuber: return s <= kHuberScale * kHuberScale ? 1.0 : kHuberScale / std::sqrt(s);
    case RobustLoss::kNone: break;
  }
  return 1.0;
}

inline double seconds(std::chrono::steady_clock::time_point a, std::chrono::steady_clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

/// One pose measurement: where it acts on the spline, and its gates (the factor on its whitened
/// residual: 1 at the start, then the square root of its IRLS weight; 0 rejected).
template <int K>
struct PoseRow {
  int stream = 0;
  int index = 0;  // into the stream's samples
  int segment = 0;
  double t = 0;
  std::array<double, K> basis{};  // B_i(t), the surrogate weights
  bool has_pos = false;
  double rot_gate = 1.0, pos_gate = 1.0;
};

/// One IMU sample: its segment, surrogate weights B_i'(t), B_i''(t) and bias-knot weights.
template <int K>
struct ImuRow {
  int segment = 0;
  std::array<double, K> b1{}, b2{};
  BiasKnots::Weights bias;
  double gyro_gate = 1.0, accel_gate = 1.0;  // 1 in, 0 gated out (imu_gate.h)
};

/// Smoothness quantities of the Fellner-Schall update (noise_estimation.h).
struct SmoothnessTerms {
  double trace_p = 0, trace_r = 0;        // tr(N^-1 S) over the band
  double integral_p = 0, integral_r = 0;  // c^T S c = int |p''|^2, int |alpha|^2
};

template <int K, class Derived>
class FitCore {
 public:
  FitCore(FitSetup setup, const FitOptions& options) : setup_(std::move(setup)), options_(options) {}

  FitResult run() {
    const auto wall0 = std::chrono::steady_clock::now();
    const std::clock_t cpu0 = std::clock();
    auto lap = [this, t = wall0](const char* what) mutable {
      const auto now = std::chrono::steady_clock::now();
      if (options_.log) {
        char buf[160];
        std::snprintf(buf, sizeof buf, "fit: %s %.3f s", what, seconds(t, now));
        options_.log(buf);
      }
      t = now;
    };
    setStage("initializing the trajectory (" + std::to_string(setup_.knots.numControlPoints()) + " control points)");
    initialize();
    lap("initialize");
    setStage("building the problem (cost functions of every measurement)");
    buildProblem();
    lap("build");
    FitResult result;
    result.rounds.reserve(static_cast<std::size_t>(std::max(1, options_.rounds)));
    // Rounds = the outer iterations of the noise / smoothness / IRLS-weight estimation. The first
    // round is solved to the tolerances; after it the IMU inflations are chosen by
    // cross-validation (selectWeights); the middle rounds take one solver
    // step each (their weights change afterwards anyway); the last (options_.rounds reached, or
    // the estimates moved by < 1 % after round 2) is solved to the tolerances again.
    const int rounds = options_.rounds > 0 ? options_.rounds : setup_.imu ? kRoundsWithImu : kRoundsWithoutImu;
    for (int round = 0; round < rounds; ++round) {
      bool last = round + 1 == rounds;
      if (round > 0) {
        double change = reestimate();
        lap("re-estimate");
        if (round == 1) {
          setStage("choosing the weights by cross-validation");
          change = std::max(change, selectWeights());
          lap("weight selection");
        }
        last = last || (change < 0.01 && round >= 2);
      }
      result.rounds.push_back(solve(round, last));
      lap("solve");
      if (last) break;
    }
    calibrationSigma();
    lap("covariance");
    finalStatistics();
    fillResult(&result);
    lap("statistics");
    result.wall_seconds = seconds(wall0, std::chrono::steady_clock::now());
    result.cpu_seconds = static_cast<double>(std::clock() - cpu0) / CLOCKS_PER_SEC;
    return result;
  }

 protected:
  /// What the fit is doing now (the out-of-memory message, fitTrajectory).
  void setStage(std::string what, std::size_t bytes = 0) {
    if (setup_.stage == nullptr) return;
    setup_.stage->what = std::move(what);
    setup_.stage->bytes = bytes;
  }

  Derived& derived() { return static_cast<Derived&>(*this); }
  const Derived& derived() const { return static_cast<const Derived&>(*this); }

  // ---------------------------------------------------------------- set-up
  void initialize() {
    n_ = setup_.knots.numControlPoints();
    initialControlPoints(setup_, &q0_, &p0_);
    noise_.resize(setup_.streams.size());
    for (std::size_t k = 0; k < setup_.streams.size(); ++k) {
      const PreparedStream& s = setup_.streams[k];
      StreamNoise& nz = noise_[k];
      nz.rot_given = s.rotation_noise.has_value();
      nz.trans_given = s.translation_noise.has_value() || s.rotation_only;
      const double r = s.rotation_noise ? *s.rotation_noise : initialRotationNoise(s);
      const double p = s.translation_noise ? *s.translation_noise : (s.rotation_only ? 1.0 : initialTranslationNoise(s));
      nz.set(r, p);
    }
    const PreparedStream& s0 = setup_.streams[0];
    if (options_.smoothness) {
      lambda_given_ = true;
      lambda_p_ = lambda_r_ = *options_.smoothness;
    } else {
      lambda_p_ = 1.0 / initialTranslationPsd(s0, noise_[0].sigma_trans);
      lambda_r_ = 1.0 / initialRotationPsd(s0, noise_[0].sigma_rot);
    }
    updateSqrtLambda();
    extrinsic_.R_MI = options_.marker_R_imu.normalized().toRotationMatrix();
    extrinsic_.p_MI = options_.marker_p_imu;
    cal_model_.marker_R_ref = options_.marker_R_imu.normalized();
    cal_model_.lever_free = options_.estimate_lever_arm;
    for (int k = 0; k < 3; ++k) cal_lever_[k] = options_.marker_p_imu[k];
    if (setup_.imu) initializeImu();
  }

  void initializeImu() {
    const PreparedImu& imu = *setup_.imu;
    const double dt = std::max(imu.median_period, 1e-5);
    const ImuNoiseOptions& in = options_.imu_noise;
    gyro_given_ = in.gyro.has_value();
    accel_given_ = in.accel.has_value();
    sigma_gyro_ = gyro_given_ ? *in.gyro / std::sqrt(dt) : initialImuNoise(imu.gyro);
    sigma_accel_ = accel_given_ ? *in.accel / std::sqrt(dt) : initialImuNoise(imu.accel);
    // Model-error inflation on top of the white level (given or estimated), chosen by
    // cross-validation after the first round (selectWeights); 1 and fixed without inflation.
    inflate_ = options_.inflate_imu_noise;
    gyro_f_ = options_.gyro_inflation.value_or(inflate_ ? kInitialInflation : 1.0);
    accel_f_ = options_.accel_inflation.value_or(inflate_ ? kInitialInflation : 1.0);
    updateImuWeights();
    walk_given_ = in.gyro_walk.has_value() || in.accel_walk.has_value();
    gyro_walk_ = in.gyro_walk.value_or(options_.default_gyro_walk);
    accel_walk_ = in.accel_walk.value_or(options_.default_accel_walk);
    bias_knots_ = BiasKnots::make(imu.t.front(), imu.t.back(), options_.bias_knot_spacing_s);
    inv_walk_gyro_ = 1.0 / (gyro_walk_ * std::sqrt(bias_knots_.spacing()));
    inv_walk_accel_ = 1.0 / (accel_walk_ * std::sqrt(bias_knots_.spacing()));
    bg_.assign(3 * static_cast<std::size_t>(bias_knots_.count()), 0.0);
    ba_.assign(3 * static_cast<std::size_t>(bias_knots_.count()), 0.0);
    for (int k = 0; k < bias_knots_.count(); ++k)
      for (int a = 0; a < 3; ++a) {
        if (options_.gyro_bias) bg_[3 * static_cast<std::size_t>(k) + a] = (*options_.gyro_bias)[a];
        if (options_.accel_bias) ba_[3 * static_cast<std::size_t>(k) + a] = (*options_.accel_bias)[a];
      }
    if (options_.gravity_world) {
      gravity_ = GravityModel::fromDirection(*options_.gravity_world, options_.gravity_magnitude);
    } else if (options_.estimate_gravity) {
      // Both representations rotate as the SO3 spline of the initial control rotations.
      const dq::RotationSpline<double> rs(setup_.knots, q0_);
      gravity_ = GravityModel::fromDirection(initialGravityDirection(imu, rs, extrinsic_.R_MI), options_.gravity_magnitude);
    } else {
      gravity_ = GravityModel::fromDirection(Eigen::Vector3d(0, 0, -1), options_.gravity_magnitude);
    }
  }

  void updateImuWeights() {
    inv_gyro_ = 1.0 / (sigma_gyro_ * gyro_f_);
    inv_accel_ = 1.0 / (sigma_accel_ * accel_f_);
  }

  void updateSqrtLambda() {
    sqrt_lambda_p_ = std::sqrt(std::max(lambda_p_, 0.0));
    sqrt_lambda_r_ = std::sqrt(std::max(lambda_r_, 0.0));
  }

  /// The calibration at its blocks' current values (imu_calibration.h).
  ImuCalibration calibration() const { return ImuCalibration::at(cal_model_, cal_rot_, cal_lever_, cal_offset_, cal_drift_); }
  /// The calibration at the values of a residual's calibration blocks b (gyro: rotation,
  /// offset, drift; accelerometer: rotation, lever arm, offset, drift).
  ImuCalibration calibrationAt(double const* const* b, bool gyro) const {
    return gyro ? ImuCalibration::at(cal_model_, b[0], cal_lever_, b[1], b[2])
                : ImuCalibration::at(cal_model_, b[0], b[1], b[2], b[3]);
  }
  /// The calibration blocks of a gyro residual (rotation, offset, drift) / of an accelerometer
  /// residual (rotation, lever arm, offset, drift), in that order.
  void gyroCalibrationBlocks(std::vector<double*>* blocks) {
    blocks->insert(blocks->end(), {cal_rot_, cal_offset_, cal_drift_});
  }
  void accelCalibrationBlocks(std::vector<double*>* blocks) {
    blocks->insert(blocks->end(), {cal_rot_, cal_lever_, cal_offset_, cal_drift_});
  }

  /// accelCalibrationBlocks, const (raw residual evaluation); p must have room for 4.
  void accelCalibrationParams(const double** p) const {
    p[0] = cal_rot_;
    p[1] = cal_lever_;
    p[2] = cal_offset_;
    p[3] = cal_drift_;
  }

  /// Appends the gyro-bias knots and E_g of IMU row j to blocks.
  void gyroBlocks(const ImuRow<K>& row, std::vector<double*>* blocks) {
    for (int c = 0; c < row.bias.count; ++c) blocks->push_back(&bg_[3 * static_cast<std::size_t>(row.bias.first + c)]);
    blocks->push_back(eg_);
  }
  /// Appends the accel-bias knots, gravity and E_a of IMU row j to blocks.
  void accelBlocks(const ImuRow<K>& row, std::vector<double*>* blocks) {
    for (int c = 0; c < row.bias.count; ++c) blocks->push_back(&ba_[3 * static_cast<std::size_t>(row.bias.first + c)]);
    blocks->push_back(grav_);
    blocks->push_back(ea_);
  }
  /// The same, const (raw residual evaluation); p must have room.
  int gyroParams(const ImuRow<K>& row, const double** p) const {
    int m = 0;
    for (int c = 0; c < row.bias.count; ++c) p[m++] = &bg_[3 * static_cast<std::size_t>(row.bias.first + c)];
    p[m++] = eg_;
    return m;
  }
  int accelParams(const ImuRow<K>& row, const double** p) const {
    int m = 0;
    for (int c = 0; c < row.bias.count; ++c) p[m++] = &ba_[3 * static_cast<std::size_t>(row.bias.first + c)];
    p[m++] = grav_;
    p[m++] = ea_;
    return m;
  }

  /// Stacking groups of one segment (stacked_cost.h); a fitter puts costs on the same control
  /// points into the same group (split: rotation rows / position rows / accel rows).
  enum Group { kRotGroup = 0, kPosGroup = 1, kAccelGroup = 2, kNumGroups = 3 };

  /// Collects cost (not owned) on blocks into the stack of (segment, group); rows: its rows'
  /// cross-validation groups (StackedCost::Groups, CvGroup).
  void addStacked(int segment, Group group, ceres::CostFunction* cost, const std::vector<double*>& blocks,
                  const StackedCost::Groups& rows = {}) {
    const std::size_t key = static_cast<std::size_t>(segment) * kNumGroups + group;
    if (key >= stacks_.size()) stacks_.resize(key + 1);
    if (!stacks_[key]) stacks_[key] = std::make_unique<StackedCost>(&cv_group_);
    stacks_[key]->add(cost, blocks, rows);
  }

  void buildProblem() {
    ceres::Problem::Options po;
    po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    po.disable_all_safety_checks = true;
    problem_ = std::make_unique<ceres::Problem>(po);
    const dq::KnotVector& kv = setup_.knots;
    derived().initControlPoints(q0_, p0_);

    std::size_t total_poses = 0;
    for (const PreparedStream& st : setup_.streams) total_poses += st.t.size();
    pose_rows_.reserve(total_poses);
    for (std::size_t k = 0; k < setup_.streams.size(); ++k) {
      const PreparedStream& st = setup_.streams[k];
      for (std::size_t j = 0; j < st.t.size(); ++j) {
        PoseRow<K> row;
        row.stream = static_cast<int>(k);
        row.index = static_cast<int>(j);
        row.t = st.t[j];
        row.segment = kv.segment(st.t[j]);
        row.has_pos = !st.rotation_only;
        row.basis = dq::basisFromCumulative<K>(kv.template basis<K>(row.segment, st.t[j], 0).value);
        pose_rows_.push_back(row);
      }
    }

    if (setup_.imu) {
      const PreparedImu& imu = *setup_.imu;
      for (int k = 0; k < bias_knots_.count(); ++k) {
        problem_->AddParameterBlock(&bg_[3 * k], 3);
        problem_->AddParameterBlock(&ba_[3 * k], 3);
        if (!options_.estimate_biases) {
          problem_->SetParameterBlockConstant(&bg_[3 * k]);
          problem_->SetParameterBlockConstant(&ba_[3 * k]);
        }
      }
      problem_->AddParameterBlock(grav_, 2);
      if (!options_.estimate_gravity) problem_->SetParameterBlockConstant(grav_);
      problem_->AddParameterBlock(eg_, 9);
      problem_->AddParameterBlock(ea_, 9);
      if (options_.estimate_intrinsics) {
        intrinsic_priors_.push_back(std::make_unique<IntrinsicPriorCost>(options_.intrinsics_prior));
        problem_->AddResidualBlock(intrinsic_priors_.back().get(), nullptr, eg_);
        intrinsic_priors_.push_back(std::make_unique<IntrinsicPriorCost>(options_.intrinsics_prior));
        problem_->AddResidualBlock(intrinsic_priors_.back().get(), nullptr, ea_);
      } else {
        problem_->SetParameterBlockConstant(eg_);
        problem_->SetParameterBlockConstant(ea_);
      }
      // The calibration blocks (imu_calibration.h): constant unless estimated.
      const std::pair<double*, std::pair<int, bool>> cal[] = {
          {cal_rot_, {3, options_.estimate_extrinsic_rotation}},
          {cal_lever_, {3, options_.estimate_lever_arm}},
          {cal_offset_, {1, options_.estimate_time_offset}},
          {cal_drift_, {1, options_.estimate_time_drift}}};
      for (const auto& [block, spec] : cal) {
        problem_->AddParameterBlock(block, spec.first);
        if (!spec.second) problem_->SetParameterBlockConstant(block);
      }
      imu_rows_.reserve(imu.t.size());
      for (std::size_t j = 0; j < imu.t.size(); ++j) {
        ImuRow<K> row;
        row.segment = kv.segment(imu.t[j]);
        const dq::CumulativeBasis<K> b = kv.template basis<K>(row.segment, imu.t[j], 2);
        row.b1 = dq::basisFromCumulative<K>(b.d1);
        row.b2 = dq::basisFromCumulative<K>(b.d2);
        row.bias = bias_knots_.weights(imu.t[j]);
        imu_rows_.push_back(row);
      }
      if (options_.estimate_biases) {
        for (int k = 0; k + 1 < bias_knots_.count(); ++k) {
          walk_costs_.push_back(std::make_unique<BiasWalkCost>(&inv_walk_gyro_));
          problem_->AddResidualBlock(walk_costs_.back().get(), nullptr, &bg_[3 * k], &bg_[3 * (k + 1)]);
          walk_costs_.push_back(std::make_unique<BiasWalkCost>(&inv_walk_accel_));
          problem_->AddResidualBlock(walk_costs_.back().get(), nullptr, &ba_[3 * k], &ba_[3 * (k + 1)]);
        }
      }
    }

    has_smoothness_ = lambda_p_ > 0.0 || lambda_r_ > 0.0 || !lambda_given_;
    derived().addCosts();
    for (const auto& st : stacks_)
      if (st) problem_->AddResidualBlock(st.get(), nullptr, st->parameterBlocks());
    if (options_.robust != RobustLoss::kNone) {
      setFirstRoundGates();
      if (setup_.imu) setFirstRoundImuGates();
    }
  }

  /// IMU gates of the first round, from the data alone (imu_gate.h).
  void setFirstRoundImuGates() {
    applyImuGates("first round", firstRoundImuGates(setup_.imu->gyro, sigma_gyro_),
                  firstRoundImuGates(setup_.imu->accel, sigma_accel_));
  }

  /// Sets the gates of every IMU row; returns 1 if one changed, else 0. DQPOSE_FIT_DEBUG /
  /// progress: a line with the counts and limits.
  double applyImuGates(const char* when, const SensorGates& g, const SensorGates& a) {
    double change = 0.0;
    for (std::size_t j = 0; j < imu_rows_.size(); ++j) {
      ImuRow<K>& it = imu_rows_[j];
      if (g.gate[j] != it.gyro_gate || a.gate[j] != it.accel_gate) change = 1.0;
      it.gyro_gate = g.gate[j];
      it.accel_gate = a.gate[j];
      derived().setImuGates(j, it.gyro_gate, it.accel_gate);
    }
    if (options_.progress || std::getenv("DQPOSE_FIT_DEBUG") != nullptr) {
      char buf[256];
      std::snprintf(buf, sizeof buf, "imu gates (%s): gyro %zu, accel %zu of %zu out (largest / limit %.3g / %.3g, %.3g / %.3g)",
                    when, g.out, a.out, imu_rows_.size(), g.largest, g.limit, a.largest, a.limit);
      report(buf);
    }
    return change;
  }

  /// The robust loss is carried by the pose gates: the first round gates out gross outliers by
  /// their neighbours (firstRoundGates), later rounds weight by the fit's residuals (reestimate).
  void setFirstRoundGates() {
    for (std::size_t k = 0; k < setup_.streams.size(); ++k) {
      const PreparedStream& st = setup_.streams[k];
      const std::vector<double> gr = firstRoundGates(st, true, noise_[k].sigma_rot, kGateNorm);
      const std::vector<double> gp = st.rotation_only ? std::vector<double>(st.t.size(), 1.0)
                                                      : firstRoundGates(st, false, noise_[k].sigma_trans, kGateNorm);
      std::size_t j0 = 0;
      while (pose_rows_[j0].stream != static_cast<int>(k)) ++j0;
      for (std::size_t i = 0; i < st.t.size(); ++i) {
        PoseRow<K>& row = pose_rows_[j0 + i];
        row.rot_gate = gr[i];
        if (row.has_pos) row.pos_gate = gp[i];
        derived().setPoseGates(j0 + i, row.rot_gate, row.pos_gate);
      }
    }
  }

  // ---------------------------------------------------------------- solve
  RoundReport solve(int round, bool last) {
    const int max_iterations = round == 0 ? 2 * options_.max_iterations : last ? options_.max_iterations : 1;
    const bool debug = static_cast<bool>(options_.log);
    RoundReport r;
    const auto t0 = std::chrono::steady_clock::now();
    if (options_.solver == FitSolver::kBanded) {
      if (linear_solver_name_.empty()) {
        setStage("analysing the problem and allocating the normal matrix");
        ensureBanded();
        setStage("solving (round " + std::to_string(round + 1) + ")");
        linear_solver_name_ = "ENVELOPE_CHOLESKY (" + std::to_string(banded_->bandColumns()) + " band columns, bandwidth " +
                              std::to_string(banded_->bandwidth()) + ", " + std::to_string(banded_->interleavedColumns()) +
                              " interleaved, " + std::to_string(banded_->borderColumns()) + " border columns, " +
                              std::to_string(banded_->envelopeEntries()) + " entries)";
      }
      BandedSolverOptions bo;
      bo.max_iterations = max_iterations;
      bo.function_tolerance = options_.function_tolerance;
      bo.parameter_tolerance = options_.parameter_tolerance;
      bo.gradient_tolerance = options_.gradient_tolerance;
      bo.initial_trust_region_radius = kInitialTrustRegionRadius;
      bo.num_threads = std::max(1, options_.num_threads);
      const BandedSolverSummary s = banded_->solve(bo);
      if (debug) {
        char buf[320];
        std::snprintf(buf, sizeof buf, "banded: %d steps (%d taken), cost %.9g -> %.9g, %s; evaluation %.3f s, linear %.3f s",
                      s.iterations, s.successful_steps, s.initial_cost, s.final_cost, s.message.c_str(), s.evaluate_seconds,
                      s.linear_seconds);
        options_.log(buf);
      }
      if (s.failed) throw SolverFailure(s.message);
      r.iterations = s.iterations;
      r.initial_cost = s.initial_cost;
      r.final_cost = s.final_cost;
      r.termination = s.converged ? "CONVERGENCE" : "NO_CONVERGENCE";
    } else {
      solveCeres(max_iterations, debug, &r);
    }
    r.seconds = seconds(t0, std::chrono::steady_clock::now());
    if (options_.progress || debug) {
      char buf[256];
      std::snprintf(buf, sizeof buf, "round %d: %d iterations, cost %.6g -> %.6g, %.2f s (%s)", round + 1, r.iterations,
                    r.initial_cost, r.final_cost, r.seconds, r.termination.c_str());
      report(buf);
    }
    return r;
  }

  void solveCeres(int max_iterations, bool debug, RoundReport* r) {
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
    // Eigen's simplicial Cholesky (AMD ordering): on this banded normal matrix it needs less CPU
    // than CHOLMOD's supernodal factorization (whose BLAS / OpenMP threads also spin).
    so.sparse_linear_algebra_library_type = ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::EIGEN_SPARSE)
                                                ? ceres::EIGEN_SPARSE
                                                : ceres::SUITE_SPARSE;
    so.initial_trust_region_radius = kInitialTrustRegionRadius;
    so.num_threads = std::max(1, options_.num_threads);
    so.max_num_iterations = max_iterations;
    so.function_tolerance = options_.function_tolerance;
    so.parameter_tolerance = options_.parameter_tolerance;
    so.gradient_tolerance = options_.gradient_tolerance;
    so.logging_type = ceres::SILENT;  // per-iteration lines go to FitOptions::log
    CeresIterationLog iteration_log(options_.log);
    if (debug) so.callbacks.push_back(&iteration_log);
    linear_solver_name_ = std::string("SPARSE_NORMAL_CHOLESKY/") +
                          ceres::SparseLinearAlgebraLibraryTypeToString(so.sparse_linear_algebra_library_type);
    ceres::Solver::Summary summary;
    ceres::Solve(so, problem_.get(), &summary);
    if (debug) options_.log(summary.FullReport());
    r->iterations = static_cast<int>(summary.iterations.size()) - 1;
    r->initial_cost = summary.initial_cost;
    r->final_cost = summary.final_cost;
    r->termination = ceres::TerminationTypeToString(summary.termination_type);
    if (summary.termination_type == ceres::FAILURE) throw SolverFailure(summary.message);
  }

  /// A progress line: to options_.progress, else to options_.log.
  void report(const char* line) const {
    if (options_.progress) {
      options_.progress(line);
    } else if (options_.log) {
      options_.log(std::string("fit: ") + line);
    }
  }

  // ---------------------------------------------------------------- estimation
  void allPoseRaw(std::vector<Eigen::Vector3d>* rot, std::vector<Eigen::Vector3d>* trans) const {
    rot->resize(pose_rows_.size());
    trans->resize(pose_rows_.size());
    for (std::size_t j = 0; j < pose_rows_.size(); ++j) {
      derived().poseRaw(j, &(*rot)[j], &(*trans)[j]);
      if (!pose_rows_[j].has_pos) (*trans)[j].setZero();
    }
  }

  /// Re-estimates noise (leverage-corrected robust scale, whiteness inflation of the IMU) and
  /// smoothness (Fellner-Schall), gates gross outliers, recentres gravity. Returns the largest
  /// relative change of an estimate.
  double reestimate() {
    std::vector<Eigen::Vector3d> rr, tr;
    allPoseRaw(&rr, &tr);
    // Banded surrogates (noise_estimation.h): translation and rotation channel.
    BandedSpd Nt(n_, K - 1), Nr(n_, K - 1);
    std::vector<double> w_rot(pose_rows_.size()), w_pos(pose_rows_.size());
    for (std::size_t j = 0; j < pose_rows_.size(); ++j) {
      const PoseRow<K>& it = pose_rows_[j];
      const StreamNoise& nz = noise_[it.stream];
      w_rot[j] = it.rot_gate * it.rot_gate * nz.inv_rot * nz.inv_rot;
      Nr.addOuter(it.segment, it.basis.data(), K, w_rot[j]);
      if (it.has_pos) {
        w_pos[j] = it.pos_gate * it.pos_gate * nz.inv_trans * nz.inv_trans;
        Nt.addOuter(it.segment, it.basis.data(), K, w_pos[j]);
      }
    }
    for (const ImuRow<K>& it : imu_rows_) {
      Nr.addOuter(it.segment, it.b1.data(), K, it.gyro_gate * inv_gyro_ * inv_gyro_);
      Nt.addOuter(it.segment, it.b2.data(), K, it.accel_gate * inv_accel_ * inv_accel_);
    }
    if (has_smoothness_) derived().addSmoothnessSurrogate(&Nt, &Nr);
    Nt.factorAndInvert();
    Nr.factorAndInvert();

    double change = 0.0;
    auto update = [&change](double* sigma, double estimate) {
      if (!(estimate > 0.0) || !std::isfinite(estimate)) return;
      change = std::max(change, std::fabs(estimate - *sigma) / *sigma);
      *sigma = estimate;
    };
    // Pose streams.
    stream_leverage_rot_.assign(noise_.size(), 0.0);
    stream_leverage_trans_.assign(noise_.size(), 0.0);
    for (std::size_t k = 0; k < noise_.size(); ++k) {
      std::vector<double> cr, ct;
      double hr = 0.0, ht = 0.0;
      std::size_t nr = 0, nt = 0;
      for (std::size_t j = 0; j < pose_rows_.size(); ++j) {
        const PoseRow<K>& it = pose_rows_[j];
        if (it.stream != static_cast<int>(k)) continue;
        if (it.rot_gate > 0.0) {
          for (int a = 0; a < 3; ++a) cr.push_back(rr[j][a]);
          hr += w_rot[j] * Nr.inverseQuadratic(it.segment, it.basis.data(), K);
          ++nr;
        }
        if (it.has_pos && it.pos_gate > 0.0) {
          for (int a = 0; a < 3; ++a) ct.push_back(tr[j][a]);
          ht += w_pos[j] * Nt.inverseQuadratic(it.segment, it.basis.data(), K);
          ++nt;
        }
      }
      StreamNoise& nz = noise_[k];
      if (nr > 0) {
        stream_leverage_rot_[k] = hr / static_cast<double>(nr);
        if (!nz.rot_given)
          update(&nz.sigma_rot, dofCorrected(robustScale(cr), stream_leverage_rot_[k]));
      }
      if (nt > 0) {
        stream_leverage_trans_[k] = ht / static_cast<double>(nt);
        if (!nz.trans_given)
          update(&nz.sigma_trans, dofCorrected(robustScale(ct), stream_leverage_trans_[k]));
      }
      nz.set(nz.sigma_rot, nz.sigma_trans);
    }
    // IMU.
    if (setup_.imu) {
      double hg = 0.0, ha = 0.0;
      for (const ImuRow<K>& it : imu_rows_) {
        hg += it.gyro_gate * inv_gyro_ * inv_gyro_ * Nr.inverseQuadratic(it.segment, it.b1.data(), K);
        ha += it.accel_gate * inv_accel_ * inv_accel_ * Nt.inverseQuadratic(it.segment, it.b2.data(), K);
      }
      const double m = static_cast<double>(std::max<std::size_t>(1, imu_rows_.size()));
      leverage_gyro_ = hg / m;
      leverage_accel_ = ha / m;
      // The white-noise level comes from the IMU data alone (initialImuNoise, set once): from
      // the fit's residuals it depended on how much the first round trusted the IMU (2-4x the
      // truth on exact-model data). The inflations on top are chosen by cross-validation
      // (selectWeights, after the first round) and kept.
      updateImuWeights();
      if (options_.robust != RobustLoss::kNone) change = std::max(change, setImuGates());
      if (options_.estimate_gravity) gravity_.recenter(grav_);
      if (options_.estimate_extrinsic_rotation) cal_model_.recenter(cal_rot_);
    }
    // Smoothness (Fellner-Schall). Blocked cross-validation of lambda (as for the IMU
    // inflations) was measured worse on white pose noise: 0.546 vs 0.458 mm (slow motion) and
    // 0.772 vs 0.643 mm (fast) against the truth, test FitSmoothing.EstimatedLambdaIsNearTheBestFixedOne.
    if (has_smoothness_ && !lambda_given_) {
      const SmoothnessTerms st = derived().smoothnessTerms(Nt, Nr);
      const double rank = 3.0 * (n_ - 2);
      auto fs = [&](double lambda, double trace, double integral) {
        const double num = std::max(rank - lambda * 3.0 * trace, 0.02 * rank);
        return std::clamp(num / std::max(integral, 1e-300), 1e-9, 1e12);
      };
      const double lp = fs(lambda_p_, st.trace_p, st.integral_p);
      const double lr = fs(lambda_r_, st.trace_r, st.integral_r);
      change = std::max(change, std::fabs(lp - lambda_p_) / lambda_p_);
      change = std::max(change, std::fabs(lr - lambda_r_) / lambda_r_);
      lambda_p_ = lp;
      lambda_r_ = lr;
      updateSqrtLambda();
    }
    // Robust loss from now on as IRLS weights (fixed within a round: each round is a weighted
    // least-squares problem that Gauss-Newton solves in a step or two, while the loss inside the
    // solver made the inliers' weights move with every step and the rounds crawl), gross
    // outliers gated out.
    if (options_.robust != RobustLoss::kNone) {
      for (std::size_t j = 0; j < pose_rows_.size(); ++j) {
        PoseRow<K>& it = pose_rows_[j];
        const StreamNoise& nz = noise_[it.stream];
        const double old_r = it.rot_gate, old_p = it.pos_gate;
        it.rot_gate = irlsGate(rr[j].squaredNorm() * nz.inv_rot * nz.inv_rot);
        if (it.has_pos) it.pos_gate = irlsGate(tr[j].squaredNorm() * nz.inv_trans * nz.inv_trans);
        derived().setPoseGates(j, it.rot_gate, it.pos_gate);
        if ((old_r > 0.0) != (it.rot_gate > 0.0) || (old_p > 0.0) != (it.pos_gate > 0.0)) change = std::max(change, 1.0);
        change = std::max({change, std::fabs(old_r * old_r - it.rot_gate * it.rot_gate),
                           std::fabs(old_p * old_p - it.pos_gate * it.pos_gate)});
      }
    }
    if (options_.progress || options_.log) {
      char buf[320];
      int len = std::snprintf(buf, sizeof buf, "noise: pose %.3g rad / %.3g m", noise_[0].sigma_rot, noise_[0].sigma_trans);
      if (setup_.imu)
        len += std::snprintf(buf + len, sizeof buf - len, ", gyro %.3g rad/s x%.3g, accel %.3g m/s^2 x%.3g", sigma_gyro_,
                             gyro_f_, sigma_accel_, accel_f_);
      std::snprintf(buf + len, sizeof buf - len, ", lambda %.3g s^3/m^2, %.3g s^3/rad^2", lambda_p_, lambda_r_);
      report(buf);
    }
    return change;
  }

  /// Gates the IMU samples for the next round by the current fit's whitened residuals
  /// (residualImuGates, each sensor on its own); a sample gated out earlier is judged again.
  /// Returns 1 if a gate changed, else 0.
  double setImuGates() {
    std::vector<double> ng(imu_rows_.size()), na(imu_rows_.size());
    for (std::size_t j = 0; j < imu_rows_.size(); ++j) {
      ng[j] = derived().gyroRaw(j).norm() * inv_gyro_;
      na[j] = derived().accelRaw(j).norm() * inv_accel_;
    }
    return applyImuGates("by the residuals", residualImuGates(ng), residualImuGates(na));
  }

  // ---------------------------------------------------------------- weight selection
  /// The cross-validation group of pose row j (read by the fitters' RowGroupedCost rows).
  int cvGroup(std::size_t j) const { return j < cv_group_.size() ? cv_group_[j] : kFixedRows; }

  /// Chooses the IMU inflations by blocked cross-validation of the pose samples on local linearizations (fit_weight_selection.h).
  /// Returns the largest relative change of a weight.
  double selectWeights() {
    const bool imu = setup_.imu.has_value();
    gyro_free_ = imu && inflate_ && !options_.gyro_inflation;
    accel_free_ = imu && inflate_ && !options_.accel_inflation;
    if (!gyro_free_ && !accel_free_) return 0.0;
    const CvSettings& cv = options_.cross_validation;
    const std::vector<CvWindow> windows = crossValidationWindows(setup_.t_begin, setup_.t_end, cv);
    // Held-out rows per window and fold; their groups.
    cv_group_.assign(pose_rows_.size(), kFixedRows);
    std::vector<std::vector<std::vector<std::size_t>>> held(windows.size(),
                                                            std::vector<std::vector<std::size_t>>(static_cast<std::size_t>(cv.folds)));
    int held_count = 0;
    for (std::size_t j = 0; j < pose_rows_.size(); ++j) {
      const PoseRow<K>& row = pose_rows_[j];
      if (!(row.rot_gate > 0.0) && !(row.has_pos && row.pos_gate > 0.0)) continue;
      for (std::size_t w = 0; w < windows.size(); ++w) {
        if (row.t < windows[w].score_begin_s || row.t > windows[w].score_end_s) continue;
        const int fold = crossValidationFold(row.t, windows[w].begin_s, cv);
        cv_group_[j] = kFirstFold + fold;
        held[w][static_cast<std::size_t>(fold)].push_back(j);
        ++held_count;
        break;
      }
    }
    BandedSolver& solver = ensureBanded();
    const int per_cp = derived().bandBlocksPerControlPoint();
    std::vector<BandedSolverWindow> lin;
    for (const CvWindow& w : windows) {
      const int s0 = setup_.knots.segment(w.begin_s), s1 = setup_.knots.segment(w.end_s);
      lin.push_back(solver.linearizeWindow(per_cp * s0, per_cp * (s1 + K), kFirstFold + cv.folds));
    }
    cv_group_.clear();
    // Held-out sums of squares for group weights c (folds at 1; each fold 0 in its turn).
    std::vector<double> c(static_cast<std::size_t>(kFirstFold + cv.folds), 1.0);
    auto heldOut = [&](double* pos_sse, double* rot_sse) {
      *pos_sse = *rot_sse = 0.0;
      Eigen::Vector3d rr, tr;
      for (std::size_t w = 0; w < windows.size(); ++w) {
        for (int k = 0; k < cv.folds; ++k) {
          c[static_cast<std::size_t>(kFirstFold + k)] = 0.0;
          const bool ok = solver.stepWindow(lin[w], c);
          c[static_cast<std::size_t>(kFirstFold + k)] = 1.0;
          if (!ok) {
            *pos_sse = *rot_sse = std::numeric_limits<double>::infinity();
            solver.restoreWindow(lin[w]);
            return;
          }
          for (std::size_t j : held[w][static_cast<std::size_t>(k)]) {
            const PoseRow<K>& row = pose_rows_[j];
            tr.setZero();
            derived().poseRaw(j, &rr, &tr);
            if (row.rot_gate > 0.0) *rot_sse += rr.squaredNorm();
            if (row.has_pos && row.pos_gate > 0.0) *pos_sse += tr.squaredNorm();
          }
        }
        solver.restoreWindow(lin[w]);
      }
    };
    double change = 0.0;
    auto record = [&](const char* name, double reference, double x, std::vector<CvPoint> curve) {
      WeightSelection ws;
      ws.parameter = name;
      ws.reference = reference;
      ws.chosen = reference * std::pow(10.0, x);
      ws.curve = std::move(curve);
      ws.held_out = held_count;
      selections_.push_back(std::move(ws));
      change = std::max(change, std::fabs(std::pow(10.0, x) - 1.0));
    };
    constexpr double kStep = 0.5;  // decades (then a parabola through the best three)
    // x = log10 of the inflation; the window systems were formed with gyro_f_, accel_f_.
    const double fg0 = gyro_f_, fa0 = accel_f_;
    double xg = std::log10(fg0), xa = std::log10(fa0);
    auto set = [&](double x_g, double x_a) {
      c[kGyroRows] = std::pow(fg0 / std::pow(10.0, x_g), 2);
      c[kAccelRows] = std::pow(fa0 / std::pow(10.0, x_a), 2);
    };
    const double lo_g = gyro_given_ ? 0.0 : -0.5, lo_a = accel_given_ ? 0.0 : -0.5, hi = 3.0;
    std::vector<CvPoint> curve_a, curve_g;
    if (accel_free_) {
      xa = minimizeOnLogGrid([&](double x) {
        set(xg, x);
        double p, r;
        heldOut(&p, &r);
        return p;
      }, lo_a, hi, kStep, &curve_a);
      record("accel_inflation", 1.0, xa, std::move(curve_a));
    }
    if (gyro_free_) {
      xg = minimizeOnLogGrid([&](double x) {
        set(x, xa);
        double p, r;
        heldOut(&p, &r);
        return r;
      }, lo_g, hi, kStep, &curve_g);
      record("gyro_inflation", 1.0, xg, std::move(curve_g));
    }
    change = std::max({std::fabs(std::pow(10.0, xa) / fa0 - 1.0), std::fabs(std::pow(10.0, xg) / fg0 - 1.0)});
    accel_f_ = std::pow(10.0, xa);
    gyro_f_ = std::pow(10.0, xg);
    updateImuWeights();
    if (options_.progress || options_.log) {
      char buf[256];
      for (const WeightSelection& ws : selections_) {
        std::snprintf(buf, sizeof buf, "weights: %s %.4g (%zu candidates, %d held-out poses in %zu windows)",
                      ws.parameter.c_str(), ws.chosen, ws.curve.size(), ws.held_out, windows.size());
        report(buf);
      }
    }
    return change;
  }

  /// The banded solver of the problem (built by the first solve, or here for the
  /// cross-validation of a ceres::Solve fit).
  BandedSolver& ensureBanded() {
    if (!banded_) {
      std::vector<double*> order;
      derived().bandBlocks(&order);
      // The bias knots are interleaved after the control points of their support; the global
      // blocks form the border (banded_solver.h).
      std::vector<double*> border;
      if (setup_.imu) border = {grav_, eg_, ea_, cal_rot_, cal_lever_, cal_offset_, cal_drift_};
      banded_ = std::make_unique<BandedSolver>(*problem_, order, border);
    }
    return *banded_;
  }

  /// Noise from the robust scale of fitted residuals with mean leverage h: scale / sqrt(1 - h);
  /// NaN (keep the previous estimate) for h > kMaxLeverage, where the fit nearly interpolates the
  /// stream and its residuals say little about the noise (trusting them there let the noise
  /// and the smoothness weight shrink each other to zero round after round).
  static double dofCorrected(double scale, double h) {
    return h > kMaxLeverage ? std::numeric_limits<double>::quiet_NaN() : scale / std::sqrt(1.0 - h);
  }

  /// The gate of a pose cost for the next round: 0 beyond kGateNorm, else the square root of
  /// the loss's IRLS weight at squared whitened norm s.
  double irlsGate(double s) const {
    return std::sqrt(s) > kGateNorm ? 0.0 : std::sqrt(robustWeight(options_.robust, s));
  }

  struct StreamStats {
    std::size_t samples = 0, rejected = 0, rot_n = 0, trans_n = 0;
    double rot_sq = 0, trans_sq = 0;
  };

  /// 1-sigma of the border parameters (FitResult::CalibrationSigma) from the banded solver's
  /// border covariance at the solution, scaled by the whitened residuals' variance factor.
  void calibrationSigma() {
    const bool wanted = options_.estimate_time_offset || options_.estimate_time_drift ||
                        options_.estimate_extrinsic_rotation || options_.estimate_lever_arm || options_.estimate_gravity;
    if (!setup_.imu || !banded_ || options_.solver != FitSolver::kBanded || !wanted) return;
    const BandedSolver::BorderCovariance bc = banded_->borderCovariance();
    if (!bc.ok) return;
    const int d = banded_->borderColumns();
    const Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> C(bc.covariance.data(), d, d);
    FitResult::CalibrationSigma& s = calibration_sigma_;
    const int dof = bc.rows - banded_->columns();
    s.covariance_scale = dof > 0 ? 2.0 * bc.cost / dof : 1.0;
    auto sigma = [&](const double* block, int axis) {
      const int c = banded_->borderColumn(block);
      return c < 0 ? 0.0 : std::sqrt(s.covariance_scale * C(c + axis, c + axis));
    };
    s.time_offset_s = sigma(cal_offset_, 0);
    s.time_drift = sigma(cal_drift_, 0);
    for (int a = 0; a < 3; ++a) {
      s.rotation_rad[a] = sigma(cal_rot_, a);
      s.lever_arm_m[a] = sigma(cal_lever_, a);
    }
    if (const int c = banded_->borderColumn(grav_); c >= 0) {
      const Eigen::Matrix2d Cd = s.covariance_scale * C.block<2, 2>(c, c);
      Eigen::Matrix<double, 3, 2> Jg;
      gravity_.gravity(grav_, &Jg);
      s.gravity_m_s2 = (Jg * Cd * Jg.transpose()).diagonal().cwiseMax(0.0).cwiseSqrt();
      s.gravity_direction_rad = std::sqrt(std::max(0.0, Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(Cd).eigenvalues()[1]));
    }
    const Eigen::VectorXd inv = C.diagonal().cwiseMax(1e-300).cwiseSqrt().cwiseInverse();
    const Eigen::VectorXd ev =
        Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(inv.asDiagonal() * Eigen::MatrixXd(C) * inv.asDiagonal()).eigenvalues();
    s.min_correlation_eigenvalue = ev.size() > 0 && ev[ev.size() - 1] > 0.0 ? ev[0] / ev[ev.size() - 1] : 0.0;
    s.available = true;
  }

  void finalStatistics() {
    std::vector<Eigen::Vector3d> rr, tr;
    allPoseRaw(&rr, &tr);
    stats_.assign(noise_.size(), {});
    for (std::size_t j = 0; j < pose_rows_.size(); ++j) {
      const PoseRow<K>& it = pose_rows_[j];
      StreamStats& s = stats_[it.stream];
      ++s.samples;
      if (it.rot_gate > 0.0) {
        s.rot_sq += rr[j].squaredNorm();
        ++s.rot_n;
      }
      if (it.has_pos && it.pos_gate > 0.0) {
        s.trans_sq += tr[j].squaredNorm();
        ++s.trans_n;
      }
      if (it.rot_gate == 0.0 || (it.has_pos && it.pos_gate == 0.0)) ++s.rejected;
    }
    {  // Whiteness of the pose residuals (a diagnostic: model error shows as autocorrelation).
      std::vector<char> ok_r(pose_rows_.size(), 0), ok_t(pose_rows_.size(), 0);
      for (std::size_t j = 0; j + 1 < pose_rows_.size(); ++j) {
        const PoseRow<K>& a = pose_rows_[j];
        const PoseRow<K>& b = pose_rows_[j + 1];
        const double period = setup_.streams[static_cast<std::size_t>(a.stream)].median_period;
        if (a.stream != b.stream || !(b.t - a.t <= 1.5 * period)) continue;
        ok_r[j] = a.rot_gate > 0.0 && b.rot_gate > 0.0;
        ok_t[j] = a.has_pos && b.has_pos && a.pos_gate > 0.0 && b.pos_gate > 0.0;
      }
      rho_rot_ = lagOneAutocorrelation(rr, ok_r);
      rho_trans_ = lagOneAutocorrelation(tr, ok_t);
    }
    if (setup_.imu) {  // over the samples kept (kImuGateNorm)
      gyro_sq_ = accel_sq_ = 0.0;
      gyro_n_ = accel_n_ = 0;
      for (std::size_t j = 0; j < imu_rows_.size(); ++j) {
        if (imu_rows_[j].gyro_gate > 0.0) {
          gyro_sq_ += derived().gyroRaw(j).squaredNorm();
          ++gyro_n_;
        }
        if (imu_rows_[j].accel_gate > 0.0) {
          accel_sq_ += derived().accelRaw(j).squaredNorm();
          ++accel_n_;
        }
      }
    }
  }

  void fillResult(FitResult* r) const {
    r->trajectory = derived().makeTrajectory();
    r->origin_ns = setup_.origin_ns;
    r->span_begin_ns = setup_.span_begin_ns;
    r->span_end_ns = setup_.span_end_ns;
    r->coupling = derived().coupling();
    r->order = K;
    r->knot_dt_s = setup_.knots.uniformSpacing();
    r->knot_dt_default = setup_.knot_dt_default;
    r->num_control_points = n_;
    for (std::size_t k = 0; k < noise_.size(); ++k) {
      const PreparedStream& st = setup_.streams[k];
      StreamReport s;
      s.path = st.path;
      s.kind = st.rotation_only ? "orientations" : "poses";
      s.samples = stats_[k].samples;
      s.rejected = stats_[k].rejected;
      s.rotation_sigma = noise_[k].sigma_rot;
      s.translation_sigma = st.rotation_only ? 0.0 : noise_[k].sigma_trans;
      s.estimated = !noise_[k].rot_given || (!st.rotation_only && !noise_[k].trans_given);
      s.rotation_given = noise_[k].rot_given;
      s.translation_given = !st.rotation_only && st.translation_noise.has_value();
      s.rotation_rms = stats_[k].rot_n ? std::sqrt(stats_[k].rot_sq / (3.0 * stats_[k].rot_n)) : 0.0;
      s.translation_rms = stats_[k].trans_n ? std::sqrt(stats_[k].trans_sq / (3.0 * stats_[k].trans_n)) : 0.0;
      s.leverage = k < stream_leverage_trans_.size()
                       ? (st.rotation_only ? stream_leverage_rot_[k] : stream_leverage_trans_[k])
                       : 0.0;
      r->streams.push_back(s);
    }
    r->lambda_position = lambda_p_;
    r->lambda_rotation = lambda_r_;
    r->smoothness_estimated = !lambda_given_;
    r->marker_R_imu = cal_model_.rotation(cal_rot_);
    r->marker_p_imu = Eigen::Vector3d(cal_lever_[0], cal_lever_[1], cal_lever_[2]);
    r->time_offset_ns = options_.time_offset_ns + std::llround((1.0 + options_.time_drift) * cal_offset_[0] * 1e9);
    r->time_drift = (1.0 + options_.time_drift) * (1.0 + cal_drift_[0]) - 1.0;
    r->calibration_sigma = calibration_sigma_;
    if (setup_.imu) {
      const PreparedImu& imu = *setup_.imu;
      const double dt = std::max(imu.median_period, 1e-5);
      auto sensor = [&](const char* kind, double white, double inflation, double rho, bool given, double sq,
                        std::size_t kept, double leverage) {
        const double m = static_cast<double>(std::max<std::size_t>(1, kept));
        StreamReport g;
        g.path = imu.path;
        g.kind = kind;
        g.samples = imu_rows_.size();
        g.rejected = imu_rows_.size() - kept;
        g.sigma = white * inflation;  // the weight used
        g.density = g.sigma * std::sqrt(dt);
        g.white_sigma = white;
        g.inflation = inflation;
        g.whiteness_rho = rho;
        g.estimated = !given;
        g.rms = std::sqrt(sq / (3.0 * m));
        g.leverage = leverage;
        return g;
      };
      r->streams.push_back(sensor("gyro", sigma_gyro_, gyro_f_, rho_rot_, gyro_given_, gyro_sq_, gyro_n_, leverage_gyro_));
      r->streams.push_back(sensor("accel", sigma_accel_, accel_f_, rho_trans_, accel_given_, accel_sq_, accel_n_, leverage_accel_));
      r->has_imu = true;
      r->imu_samples = imu_rows_.size();
      r->imu_repeats_dropped = imu.repeats_dropped;
      r->imu_outside_dropped = imu.outside_dropped;
      r->accel_walk = accel_walk_;
      r->gyro_walk = gyro_walk_;
      r->walk_given = walk_given_;
      for (int k = 0; k < bias_knots_.count(); ++k) {
        r->bias_knot_times_s.push_back(bias_knots_.knotTime(k));
        r->gyro_bias.emplace_back(bg_[3 * k], bg_[3 * k + 1], bg_[3 * k + 2]);
        r->accel_bias.emplace_back(ba_[3 * k], ba_[3 * k + 1], ba_[3 * k + 2]);
      }
      r->gravity = gravity_.gravity(grav_, nullptr);
      r->gyro_intrinsics = Eigen::Matrix3d::Identity() + Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(eg_);
      r->accel_intrinsics = Eigen::Matrix3d::Identity() + Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(ea_);
      if (options_.estimate_intrinsics) r->estimated.push_back("imu-intrinsics");
      if (options_.estimate_biases) r->estimated.push_back("biases");
      if (options_.estimate_gravity) r->estimated.push_back("gravity");
      if (options_.estimate_time_offset) r->estimated.push_back("time-offset");
      if (options_.estimate_time_drift) r->estimated.push_back("time-drift");
      if (options_.estimate_extrinsic_rotation) r->estimated.push_back("extrinsic-rotation");
      if (options_.estimate_lever_arm) r->estimated.push_back("lever-arm");
      const ImuCalibration cal = calibration();
      for (double u : imu.t) r->max_time_shift_s = std::max(r->max_time_shift_s, std::fabs(cal.time(u) - u));
    }
    r->iterations = 0;
    for (const RoundReport& rr : r->rounds) r->iterations += rr.iterations;
    if (!r->rounds.empty()) {
      r->initial_cost = r->rounds.front().initial_cost;
      r->final_cost = r->rounds.back().final_cost;
    }
    r->linear_solver = linear_solver_name_;
    r->weight_selection = selections_;
    r->warnings = setup_.warnings;
    for (std::string& w : fitWarnings(*r)) r->warnings.push_back(std::move(w));
  }

  FitSetup setup_;
  const FitOptions& options_;
  int n_ = 0;
  std::vector<Eigen::Quaterniond> q0_;  // initial control points (initialControlPoints)
  std::vector<Eigen::Vector3d> p0_;
  std::vector<PoseRow<K>> pose_rows_;
  std::vector<ImuRow<K>> imu_rows_;
  std::vector<double> bg_, ba_;
  double grav_[2] = {0.0, 0.0};
  double eg_[9] = {}, ea_[9] = {};  // IMU scale-misalignment E (M = I + E), row-major
  GravityModel gravity_;
  ImuExtrinsic extrinsic_;  // the start values (gravity initialization)
  // Calibration blocks (imu_calibration.h): rotation phi, lever arm, offset change, drift.
  double cal_rot_[3] = {0.0, 0.0, 0.0}, cal_lever_[3] = {0.0, 0.0, 0.0}, cal_offset_[1] = {0.0}, cal_drift_[1] = {0.0};
  ImuCalibrationModel cal_model_;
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
  std::vector<int> cv_group_;          // per pose row: its CvGroup while the windows are linearized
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

}  // namespace fusion::detail::fitcore
