// FitCore (fit_core.h): the calibration sigmas, the final residual statistics and the FitResult.
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "fusion/fit/core/fit_core.h"
#include "fusion/fit/solver/noise_estimation.h"

namespace dqpose::fusion::detail::fitcore {

void FitCore::calibrationSigma() {
  const bool wanted = options_.estimate_time_offset || options_.estimate_time_drift ||
                      options_.estimate_extrinsic_rotation || options_.estimate_lever_arm ||
                      options_.estimate_gravity;
  if (!setup_.imu || !banded_ || options_.solver != FitSolver::kBanded || !wanted) return;
  const BandedSolver::BorderCovariance bc = banded_->borderCovariance();
  if (!bc.ok) return;
  const int d = banded_->borderColumns();
  const Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> C(
      bc.covariance.data(), d, d);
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
    s.gravity_direction_rad = std::sqrt(
        std::max(0.0, Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(Cd).eigenvalues()[1]));
  }
  const Eigen::VectorXd inv = C.diagonal().cwiseMax(1e-300).cwiseSqrt().cwiseInverse();
  const Eigen::VectorXd ev = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(
                                 inv.asDiagonal() * Eigen::MatrixXd(C) * inv.asDiagonal())
                                 .eigenvalues();
  s.min_correlation_eigenvalue =
      ev.size() > 0 && ev[ev.size() - 1] > 0.0 ? ev[0] / ev[ev.size() - 1] : 0.0;
  s.available = true;
}

void FitCore::finalStatistics() {
  std::vector<Eigen::Vector3d> rr, tr;
  allPoseRaw(&rr, &tr);
  stats_.assign(noise_.size(), {});
  for (std::size_t j = 0; j < pose_rows_.size(); ++j) {
    const PoseRow& it = pose_rows_[j];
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
      const PoseRow& a = pose_rows_[j];
      const PoseRow& b = pose_rows_[j + 1];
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
        gyro_sq_ += gyroRaw(j).squaredNorm();
        ++gyro_n_;
      }
      if (imu_rows_[j].accel_gate > 0.0) {
        accel_sq_ += accelRaw(j).squaredNorm();
        ++accel_n_;
      }
    }
  }
}

void FitCore::fillResult(FitResult* r) const {
  r->trajectory = makeTrajectory();
  r->origin_ns = setup_.origin_ns;
  r->span_begin_ns = setup_.span_begin_ns;
  r->span_end_ns = setup_.span_end_ns;
  r->coupling = coupling();
  r->order = order();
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
    s.translation_rms =
        stats_[k].trans_n ? std::sqrt(stats_[k].trans_sq / (3.0 * stats_[k].trans_n)) : 0.0;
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
  r->time_offset_ns =
      options_.time_offset_ns + std::llround((1.0 + options_.time_drift) * cal_offset_[0] * 1e9);
  r->time_drift = (1.0 + options_.time_drift) * (1.0 + cal_drift_[0]) - 1.0;
  r->calibration_sigma = calibration_sigma_;
  if (setup_.imu) {
    const PreparedImu& imu = *setup_.imu;
    const double dt = std::max(imu.median_period, 1e-5);
    auto sensor = [&](const char* kind, double white, double inflation, double rho, bool given,
                      double sq, std::size_t kept, double leverage) {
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
    r->streams.push_back(sensor("gyro", sigma_gyro_, gyro_f_, rho_rot_, gyro_given_, gyro_sq_,
                                gyro_n_, leverage_gyro_));
    r->streams.push_back(sensor("accel", sigma_accel_, accel_f_, rho_trans_, accel_given_,
                                accel_sq_, accel_n_, leverage_accel_));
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
    r->gyro_intrinsics = Eigen::Matrix3d::Identity() +
                         Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(eg_);
    r->accel_intrinsics = Eigen::Matrix3d::Identity() +
                          Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(ea_);
    if (options_.estimate_intrinsics) r->estimated.push_back("imu-intrinsics");
    if (options_.estimate_biases) r->estimated.push_back("biases");
    if (options_.estimate_gravity) r->estimated.push_back("gravity");
    if (options_.estimate_time_offset) r->estimated.push_back("time-offset");
    if (options_.estimate_time_drift) r->estimated.push_back("time-drift");
    if (options_.estimate_extrinsic_rotation) r->estimated.push_back("extrinsic-rotation");
    if (options_.estimate_lever_arm) r->estimated.push_back("lever-arm");
    const ImuCalibration cal = calibration();
    for (double u : imu.t)
      r->max_time_shift_s = std::max(r->max_time_shift_s, std::fabs(cal.time(u) - u));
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

}  // namespace dqpose::fusion::detail::fitcore
