// FitCore (fit_core.h): the rounds loop and the set-up of the noise, smoothness, IMU, bias,
// gravity and calibration parameters, and the parameter-block lists the models' costs use.
#include "fusion/fit/core/fit_core.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <string>
#include <utility>
#include <vector>

#include "dq/spline/pose_spline.h"
#include "fusion/fit/fit_internal.h"

namespace dqpose::fusion::detail::fitcore {

FitCore::FitCore(FitSetup setup, const FitOptions& options)
    : setup_(std::move(setup)), options_(options) {}

FitCore::~FitCore() = default;

FitResult FitCore::run() {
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
  setStage("initializing the trajectory (" + std::to_string(setup_.knots.numControlPoints()) +
           " control points)");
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
  const int rounds = options_.rounds > 0 ? options_.rounds
                     : setup_.imu        ? kRoundsWithImu
                                         : kRoundsWithoutImu;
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

void FitCore::setStage(std::string what, std::size_t bytes) {
  if (setup_.stage == nullptr) return;
  setup_.stage->what = std::move(what);
  setup_.stage->bytes = bytes;
}

void FitCore::initialize() {
  n_ = setup_.knots.numControlPoints();
  initialControlPoints(setup_, &q0_, &p0_);
  noise_.resize(setup_.streams.size());
  for (std::size_t k = 0; k < setup_.streams.size(); ++k) {
    const PreparedStream& s = setup_.streams[k];
    StreamNoise& nz = noise_[k];
    nz.rot_given = s.rotation_noise.has_value();
    nz.trans_given = s.translation_noise.has_value() || s.rotation_only;
    const double r = s.rotation_noise ? *s.rotation_noise : initialRotationNoise(s);
    const double p = s.translation_noise ? *s.translation_noise
                                         : (s.rotation_only ? 1.0 : initialTranslationNoise(s));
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

void FitCore::initializeImu() {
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
    gravity_ = GravityModel::fromDirection(initialGravityDirection(imu, rs, extrinsic_.R_MI),
                                           options_.gravity_magnitude);
  } else {
    gravity_ = GravityModel::fromDirection(Eigen::Vector3d(0, 0, -1), options_.gravity_magnitude);
  }
}

void FitCore::updateImuWeights() {
  inv_gyro_ = 1.0 / (sigma_gyro_ * gyro_f_);
  inv_accel_ = 1.0 / (sigma_accel_ * accel_f_);
}

void FitCore::updateSqrtLambda() {
  sqrt_lambda_p_ = std::sqrt(std::max(lambda_p_, 0.0));
  sqrt_lambda_r_ = std::sqrt(std::max(lambda_r_, 0.0));
}

ImuCalibration FitCore::calibration() const {
  return calibration_fixed_
             ? fixed_calibration_
             : ImuCalibration::at(cal_model_, cal_rot_, cal_lever_, cal_offset_, cal_drift_);
}

ImuCalibration FitCore::calibrationAt(double const* const* b, bool gyro) const {
  if (calibration_fixed_) return fixed_calibration_;
  return gyro ? ImuCalibration::at(cal_model_, b[0], cal_lever_, b[1], b[2])
              : ImuCalibration::at(cal_model_, b[0], b[1], b[2], b[3]);
}

void FitCore::gyroCalibrationBlocks(std::vector<double*>* blocks) {
  if (calibration_fixed_) return;
  blocks->insert(blocks->end(), {cal_rot_, cal_offset_, cal_drift_});
}

void FitCore::accelCalibrationBlocks(std::vector<double*>* blocks) {
  if (calibration_fixed_) return;
  blocks->insert(blocks->end(), {cal_rot_, cal_lever_, cal_offset_, cal_drift_});
}

void FitCore::accelCalibrationParams(const double** p) const {
  p[0] = cal_rot_;
  p[1] = cal_lever_;
  p[2] = cal_offset_;
  p[3] = cal_drift_;
}

void FitCore::gyroBlocks(const ImuRow& row, std::vector<double*>* blocks) {
  for (int c = 0; c < row.bias.count; ++c)
    blocks->push_back(&bg_[3 * static_cast<std::size_t>(row.bias.first + c)]);
  blocks->push_back(eg_);
}

void FitCore::accelBlocks(const ImuRow& row, std::vector<double*>* blocks) {
  for (int c = 0; c < row.bias.count; ++c)
    blocks->push_back(&ba_[3 * static_cast<std::size_t>(row.bias.first + c)]);
  blocks->push_back(grav_);
  blocks->push_back(ea_);
}

int FitCore::gyroParams(const ImuRow& row, const double** p) const {
  int m = 0;
  for (int c = 0; c < row.bias.count; ++c)
    p[m++] = &bg_[3 * static_cast<std::size_t>(row.bias.first + c)];
  p[m++] = eg_;
  return m;
}

int FitCore::accelParams(const ImuRow& row, const double** p) const {
  int m = 0;
  for (int c = 0; c < row.bias.count; ++c)
    p[m++] = &ba_[3 * static_cast<std::size_t>(row.bias.first + c)];
  p[m++] = grav_;
  p[m++] = ea_;
  return m;
}

}  // namespace dqpose::fusion::detail::fitcore
