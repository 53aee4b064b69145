// FitCore (fit_core.h): the re-estimation between rounds: noise (leverage-corrected robust
// scale), smoothness (Fellner-Schall), IRLS gates of the poses, residual gates of the IMU.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "fusion/fit/core/fit_core.h"
#include "fusion/fit/solver/noise_estimation.h"

namespace dqpose::fusion::detail::fitcore {

void FitCore::allPoseRaw(std::vector<Eigen::Vector3d>* rot,
                         std::vector<Eigen::Vector3d>* trans) const {
  rot->resize(pose_rows_.size());
  trans->resize(pose_rows_.size());
  for (std::size_t j = 0; j < pose_rows_.size(); ++j) {
    poseRaw(j, &(*rot)[j], &(*trans)[j]);
    if (!pose_rows_[j].has_pos) (*trans)[j].setZero();
  }
}

double FitCore::reestimate() {
  std::vector<Eigen::Vector3d> rr, tr;
  allPoseRaw(&rr, &tr);
  // Banded surrogates (noise_estimation.h): translation and rotation channel.
  const int k_order = order();  // the spline order K
  BandedSpd Nt(n_, k_order - 1), Nr(n_, k_order - 1);
  std::vector<double> w_rot(pose_rows_.size()), w_pos(pose_rows_.size());
  for (std::size_t j = 0; j < pose_rows_.size(); ++j) {
    const PoseRow& it = pose_rows_[j];
    const StreamNoise& nz = noise_[it.stream];
    w_rot[j] = it.rot_gate * it.rot_gate * nz.inv_rot * nz.inv_rot;
    Nr.addOuter(it.segment, poseBasis(j), k_order, w_rot[j]);
    if (it.has_pos) {
      w_pos[j] = it.pos_gate * it.pos_gate * nz.inv_trans * nz.inv_trans;
      Nt.addOuter(it.segment, poseBasis(j), k_order, w_pos[j]);
    }
  }
  for (std::size_t j = 0; j < imu_rows_.size(); ++j) {
    const ImuRow& it = imu_rows_[j];
    Nr.addOuter(it.segment, imuBasisD1(j), k_order, it.gyro_gate * inv_gyro_ * inv_gyro_);
    Nt.addOuter(it.segment, imuBasisD2(j), k_order, it.accel_gate * inv_accel_ * inv_accel_);
  }
  if (has_smoothness_) addSmoothnessSurrogate(&Nt, &Nr);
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
      const PoseRow& it = pose_rows_[j];
      if (it.stream != static_cast<int>(k)) continue;
      if (it.rot_gate > 0.0) {
        for (int a = 0; a < 3; ++a) cr.push_back(rr[j][a]);
        hr += w_rot[j] * Nr.inverseQuadratic(it.segment, poseBasis(j), k_order);
        ++nr;
      }
      if (it.has_pos && it.pos_gate > 0.0) {
        for (int a = 0; a < 3; ++a) ct.push_back(tr[j][a]);
        ht += w_pos[j] * Nt.inverseQuadratic(it.segment, poseBasis(j), k_order);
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
    for (std::size_t j = 0; j < imu_rows_.size(); ++j) {
      const ImuRow& it = imu_rows_[j];
      hg += it.gyro_gate * inv_gyro_ * inv_gyro_ *
            Nr.inverseQuadratic(it.segment, imuBasisD1(j), k_order);
      ha += it.accel_gate * inv_accel_ * inv_accel_ *
            Nt.inverseQuadratic(it.segment, imuBasisD2(j), k_order);
    }
    const double m = static_cast<double>(std::max<std::size_t>(1, imu_rows_.size()));
    leverage_gyro_ = hg / m;
    leverage_accel_ = ha / m;
    // The white-noise level comes from the IMU data alone (initialImuNoise, set once): from
    // the fit's residuals it depended on how much the first round trusted the IMU (2-4x the
    // truth on exact-model data). The inflations on top are chosen by cross-validation
    // (selectWeights, after the first round) and kept.
    updateImuWeights();
    if (options_.robust != RobustLoss::kNone) change = std::max(change, setResidualImuGates());
    if (options_.estimate_gravity) gravity_.recenter(grav_);
    if (options_.estimate_extrinsic_rotation) cal_model_.recenter(cal_rot_);
  }
  // Smoothness (Fellner-Schall). Blocked cross-validation of lambda (as for the IMU
  // inflations) was measured worse on white pose noise: 0.546 vs 0.458 mm (slow motion) and
  // 0.772 vs 0.643 mm (fast) against the truth, test
  // FitSmoothing.EstimatedLambdaIsNearTheBestFixedOne.
  if (has_smoothness_ && !lambda_given_) {
    const SmoothnessTerms st = smoothnessTerms(Nt, Nr);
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
      PoseRow& it = pose_rows_[j];
      const StreamNoise& nz = noise_[it.stream];
      const double old_r = it.rot_gate, old_p = it.pos_gate;
      it.rot_gate = irlsGate(rr[j].squaredNorm() * nz.inv_rot * nz.inv_rot);
      if (it.has_pos) it.pos_gate = irlsGate(tr[j].squaredNorm() * nz.inv_trans * nz.inv_trans);
      setPoseGates(j, it.rot_gate, it.pos_gate);
      if ((old_r > 0.0) != (it.rot_gate > 0.0) || (old_p > 0.0) != (it.pos_gate > 0.0))
        change = std::max(change, 1.0);
      change = std::max({change, std::fabs(old_r * old_r - it.rot_gate * it.rot_gate),
                         std::fabs(old_p * old_p - it.pos_gate * it.pos_gate)});
    }
  }
  if (options_.progress || options_.log) {
    char buf[320];
    int len = std::snprintf(buf, sizeof buf, "noise: pose %.3g rad / %.3g m", noise_[0].sigma_rot,
                            noise_[0].sigma_trans);
    if (setup_.imu)
      len += std::snprintf(buf + len, sizeof buf - len,
                           ", gyro %.3g rad/s x%.3g, accel %.3g m/s^2 x%.3g", sigma_gyro_, gyro_f_,
                           sigma_accel_, accel_f_);
    std::snprintf(buf + len, sizeof buf - len, ", lambda %.3g s^3/m^2, %.3g s^3/rad^2", lambda_p_,
                  lambda_r_);
    report(buf);
  }
  return change;
}

double FitCore::setResidualImuGates() {
  std::vector<double> ng(imu_rows_.size()), na(imu_rows_.size());
  for (std::size_t j = 0; j < imu_rows_.size(); ++j) {
    ng[j] = gyroRaw(j).norm() * inv_gyro_;
    na[j] = accelRaw(j).norm() * inv_accel_;
  }
  return applyImuGates("by the residuals", residualImuGates(ng), residualImuGates(na));
}

double FitCore::dofCorrected(double scale, double h) {
  return h > kMaxLeverage ? std::numeric_limits<double>::quiet_NaN() : scale / std::sqrt(1.0 - h);
}

double FitCore::irlsGate(double s) const {
  return std::sqrt(s) > kGateNorm ? 0.0 : std::sqrt(robustWeight(options_.robust, s));
}

}  // namespace dqpose::fusion::detail::fitcore
