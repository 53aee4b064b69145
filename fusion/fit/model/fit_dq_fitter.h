// The COUPLED fitter of order K (`--coupling dq`): world_T_M(t) as one cumulative B-spline of
// unit dual quaternions (dq/spline/segment.h; SE3 screw motion between control points), on the
// same knots, with the same measurement models, noise estimation rounds, gating, robust loss,
// bias model and gravity model as the split fitter: all of that is fitcore::FitCore
// (fusion/fit/core/fit_core.h, compiled once); this file holds what depends on the representation
// (internal; instantiated once per order in fit_problem_dq_k<K>.cpp, dispatched by
// fit_problem.cpp).
//
// Parameter blocks: n control points [8] (RightDualQuaternionManifold, 6 DoF, X exp(delta)),
// plus FitCore's bias knots, gravity direction and IMU intrinsics. Residual blocks
// (fit_dq_residual.h, analytic Jacobians): per pose sample one rotation and (full poses) one
// translation cost (the robust loss as FitCore's gates); per IMU sample one cost (gyro + accel);
// per segment ONE smoothness cost (linear acceleration of the body origin and angular acceleration,
// Gauss-Legendre quadrature). Every cost touches K consecutive control points (+ globals):
// banded normal matrix (plus a thin border), cost linear in duration. FitCore stacks them
// per segment (stacked_cost.h): the pose and smoothness costs of a segment (all on the same K
// control points) form one block, its IMU costs another.
//
// Initialization: X_i = (q_i, p_i) from initialControlPoints (Markley mean / mean of stream 0's
// poses around the Greville abscissa, sign-aligned), no split fit needed; the rotation part of
// the SE3 spline is exactly the SO3 spline of the control rotations (the real part of the
// dual-quaternion product and log), so the gravity initialization applies unchanged.
// Noise / smoothness re-estimation: FitCore's scalar banded surrogates with B_i, B_i', B_i''
// as the (first-order) per-control-point weights; both smoothness priors enter them by the
// quadrature of the residual.
#pragma once

#include <array>
#include <cmath>
#include <memory>
#include <vector>

#include "dq/dual_quaternion.h"
#include "dq/spline/basis.h"
#include "dq/spline/pose_spline.h"
#include "dq/spline/segment.h"
#include "fusion/fit/core/fit_core.h"
#include "fusion/fit/fit.h"
#include "fusion/fit/fit_internal.h"
#include "fusion/fit/model/fit_dq_residual.h"
#include "fusion/fit/model/smoothness_residual.h"
#include "fusion/fit/solver/noise_estimation.h"

namespace dqpose::fusion::detail {

/// The coupled (dual-quaternion) trajectory of a fit.
class DqTrajectory final : public Trajectory {
 public:
  explicit DqTrajectory(dq::DualQuaternionSpline<double> spline) : spline_(std::move(spline)) {}
  dq::PoseSample<double> evaluate(double t_s, int derivatives) const override {
    const dq::Se3Sample<double> s = spline_.evaluate(t_s, derivatives);
    dq::PoseSample<double> out;
    out.rotation = s.pose.rotation();
    out.position = s.pose.translation();
    out.angular_velocity = s.twist.tail<3>();
    out.angular_acceleration = s.twist_rate.tail<3>();
    out.velocity = s.linearVelocityWorld();
    out.acceleration = s.linearAccelerationWorld();
    return out;
  }
  double tMin() const override { return spline_.tMin(); }
  double tMax() const override { return spline_.tMax(); }
  const dq::DualQuaternionSpline<double>& spline() const { return spline_; }

 private:
  dq::DualQuaternionSpline<double> spline_;
};

namespace dqfit {

template <int K>
class DqFitter final : public fitcore::FitCore {
  using Base = fitcore::FitCore;

 public:
  DqFitter(FitSetup setup, const FitOptions& options) : Base(std::move(setup), options) {
    if (options.differentiation != Differentiation::kAnalytic)
      throw InputError(
          "numeric differentiation (a benchmark mode) is available with --coupling split only");
  }
  ~DqFitter() { this->problem_.reset(); }  // before the costs it refers to

 private:
  // ---------------------------------------------------------------- FitCore hooks
  void initControlPoints(const std::vector<Eigen::Quaterniond>& q0,
                         const std::vector<Eigen::Vector3d>& p0) override {
    ctrl_.resize(8 * static_cast<std::size_t>(this->n_));
    for (int i = 0; i < this->n_; ++i) {
      Eigen::Map<dq::Vector8<double>>{ctrlBlock(i)} =
          dq::DualQuaterniond::fromRotationTranslation(q0[i], p0[i]).normalized().coeffs();
      this->problem_->AddParameterBlock(ctrlBlock(i), 8, &manifold_);
    }
  }

  /// Per pose row one rotation and (full poses) one translation cost, per IMU row one cost,
  /// the smoothness costs; stacked per segment.
  void addCosts() override {
    const dq::KnotVector& kv = this->setup_.knots;
    for (const fitcore::PoseRow& row : this->pose_rows_) {
      const PreparedStream& st = this->setup_.streams[static_cast<std::size_t>(row.stream)];
      const std::size_t i = static_cast<std::size_t>(row.index);
      addPoseResiduals(row, kv.template basis<K>(row.segment, row.t, 0), st.q[i],
                       row.has_pos ? st.p[i] : Eigen::Vector3d::Zero());
    }
    if (this->setup_.imu) {
      const PreparedImu& imu = *this->setup_.imu;
      for (std::size_t j = 0; j < this->imu_rows_.size(); ++j) {
        const fitcore::ImuRow& row = this->imu_rows_[j];
        addImuResiduals(row, kv.template basis<K>(row.segment, imu.t[j], 2), imu.t[j], imu.gyro[j],
                        imu.accel[j]);
      }
    }
    if (this->has_smoothness_) addSmoothness();
  }

  void addPoseResiduals(const fitcore::PoseRow& row, const dq::CumulativeBasis<K>& b,
                        const Eigen::Quaterniond& q, const Eigen::Vector3d& p) {
    fitcore::StreamNoise& nz = this->noise_[static_cast<std::size_t>(row.stream)];
    segmentBlocks(row.segment);
    PoseCosts c;
    StackedCost::Groups rows;
    rows.pose_row = static_cast<int>(&row - this->pose_rows_.data());
    c.rot = std::make_unique<DqPoseCost<K>>(DqPoseChannel::kRotation, b, q, p, &nz.inv_rot);
    this->addStacked(row.segment, Base::kRotGroup, c.rot.get(), blocks_, rows);
    if (row.has_pos) {
      c.pos = std::make_unique<DqPoseCost<K>>(DqPoseChannel::kTranslation, b, q, p, &nz.inv_trans);
      this->addStacked(row.segment, Base::kRotGroup, c.pos.get(), blocks_, rows);
    }
    pose_costs_.push_back(std::move(c));
  }

  void addImuResiduals(const fitcore::ImuRow& row, const dq::CumulativeBasis<K>& b, double u,
                       const Eigen::Vector3d& gyro, const Eigen::Vector3d& accel) {
    if (this->calibration_fixed_) {  // no calibration blocks (FitCore's fast path)
      imu_costs_.push_back(std::make_unique<DqImuCost<K>>(b, gyro, accel, row.bias,
                                                          this->fixed_calibration_, &this->gravity_,
                                                          &this->inv_gyro_, &this->inv_accel_));
    } else {
      const DqImuTiming timing{&this->cal_model_, &this->setup_.knots, row.segment, u};
      imu_costs_.push_back(std::make_unique<DqImuCost<K>>(
          b, gyro, accel, row.bias, &this->gravity_, &this->inv_gyro_, &this->inv_accel_, timing));
    }
    segmentBlocks(row.segment);
    this->gyroBlocks(row, &blocks_);
    this->accelBlocks(row, &blocks_);
    this->accelCalibrationBlocks(
        &blocks_);  // the union of the gyro's and the accelerometer's (none if fixed)
    this->addStacked(row.segment, Base::kAccelGroup, imu_costs_.back().get(), blocks_,
                     StackedCost::Groups{-1, 3, fitcore::kGyroRows,
                                         fitcore::kAccelRows});  // rows: 3 gyro, 3 accel
  }

  void addSmoothness() {
    const dq::KnotVector& kv = this->setup_.knots;
    const double dt = kv.uniformSpacing();
    const GaussLegendre gl = GaussLegendre::onUnitInterval(kDqSmoothnessNodes<K>);
    for (std::size_t q = 0; q < gl.nodes.size(); ++q) {
      quad_bases_.push_back(dq::uniformCumulativeBasis<K>(gl.nodes[q], 1.0 / dt, 2));
      quad_b2_.push_back(dq::basisFromCumulative<K>(quad_bases_.back().d2));
      quad_scales_.push_back(std::sqrt(gl.weights[q] * dt));
    }
    for (int s = 0; s < kv.numSegments(); ++s) {
      smooth_.push_back(std::make_unique<DqSmoothnessCost<K>>(
          &quad_bases_, &quad_scales_, &this->sqrt_lambda_p_, &this->sqrt_lambda_r_));
      segmentBlocks(s);
      this->addStacked(
          s, Base::kRotGroup, smooth_.back().get(), blocks_,  // rows: 3 N linear, 3 N angular
          StackedCost::Groups{-1, 3 * kDqSmoothnessNodes<K>, fitcore::kPositionPriorRows,
                              fitcore::kRotationPriorRows});
    }
  }

  void poseRaw(std::size_t j, Eigen::Vector3d* rot, Eigen::Vector3d* trans) const override {
    std::array<const double*, K> p;
    segmentParams(this->pose_rows_[j].segment, p.data());
    const PoseCosts& c = pose_costs_[j];
    *rot = c.rot->rawResidual(p.data());
    if (c.pos) *trans = c.pos->rawResidual(p.data());
  }
  dq::Vector6<double> imuRaw(std::size_t j) const {
    std::array<const double*, K + 11> p{};
    segmentParams(this->imu_rows_[j].segment, p.data());
    int m = K + this->gyroParams(this->imu_rows_[j], p.data() + K);
    m += this->accelParams(this->imu_rows_[j], p.data() + m);
    this->accelCalibrationParams(p.data() + m);
    return imu_costs_[j]->rawResidual(p.data());
  }
  Eigen::Vector3d gyroRaw(std::size_t j) const override { return imuRaw(j).template head<3>(); }
  Eigen::Vector3d accelRaw(std::size_t j) const override { return imuRaw(j).template tail<3>(); }
  void setPoseGates(std::size_t j, double rot_gate, double pos_gate) override {
    pose_costs_[j].rot->setGate(rot_gate);
    if (pose_costs_[j].pos) pose_costs_[j].pos->setGate(pos_gate);
  }
  void setImuGates(std::size_t j, double gyro_gate, double accel_gate) override {
    imu_costs_[j]->setGates(gyro_gate, accel_gate);
  }

  /// Both priors enter the surrogates by the quadrature of the residual (B_i'' at the nodes).
  void addSmoothnessSurrogate(BandedSpd* Nt, BandedSpd* Nr) const override {
    for (int s = 0; s < this->setup_.knots.numSegments(); ++s) {
      for (std::size_t q = 0; q < quad_b2_.size(); ++q) {
        const double c2 = quad_scales_[q] * quad_scales_[q];
        Nt->addOuter(s, quad_b2_[q].data(), K, this->lambda_p_ * c2);
        Nr->addOuter(s, quad_b2_[q].data(), K, this->lambda_r_ * c2);
      }
    }
  }
  fitcore::SmoothnessTerms smoothnessTerms(const BandedSpd& Nt,
                                           const BandedSpd& Nr) const override {
    fitcore::SmoothnessTerms t;
    std::array<const double*, K> p;
    for (int s = 0; s < this->setup_.knots.numSegments(); ++s) {
      for (std::size_t q = 0; q < quad_b2_.size(); ++q) {
        const double c2 = quad_scales_[q] * quad_scales_[q];
        t.trace_p += c2 * Nt.inverseQuadratic(s, quad_b2_[q].data(), K);
        t.trace_r += c2 * Nr.inverseQuadratic(s, quad_b2_[q].data(), K);
      }
      segmentParams(s, p.data());
      double ip = 0.0, ir = 0.0;
      smooth_[static_cast<std::size_t>(s)]->integrals(p.data(), &ip, &ir);
      t.integral_p += ip;
      t.integral_r += ir;
    }
    return t;
  }

  std::shared_ptr<const Trajectory> makeTrajectory() const override {
    std::vector<dq::DualQuaterniond> x(static_cast<std::size_t>(this->n_));
    for (int i = 0; i < this->n_; ++i)
      x[i] = dq::DualQuaterniond::fromCoeffs(Eigen::Map<const dq::Vector8<double>>(ctrlBlock(i)))
                 .normalized();
    return std::make_shared<DqTrajectory>(
        dq::DualQuaternionSpline<double>(this->setup_.knots, std::move(x)));
  }
  Coupling coupling() const override { return Coupling::kDualQuaternion; }

  // ---------------------------------------------------------------- control points
  void bandBlocks(std::vector<double*>* out) override {
    for (int i = 0; i < this->n_; ++i) out->push_back(ctrlBlock(i));
  }
  int bandBlocksPerControlPoint() const override { return 1; }
  double* ctrlBlock(int i) { return &ctrl_[8 * static_cast<std::size_t>(i)]; }
  const double* ctrlBlock(int i) const { return &ctrl_[8 * static_cast<std::size_t>(i)]; }
  void segmentBlocks(int s) {
    blocks_.clear();
    for (int i = 0; i < K; ++i) blocks_.push_back(ctrlBlock(s + i));
  }
  void segmentParams(int s, const double** out) const {
    for (int i = 0; i < K; ++i) out[i] = ctrlBlock(s + i);
  }

  struct PoseCosts {
    std::unique_ptr<DqPoseCost<K>> rot, pos;  // pos null for rotation-only streams
  };

  std::vector<double> ctrl_;  // n x [r.x r.y r.z r.w d.x d.y d.z d.w]
  std::vector<double*> blocks_;
  std::vector<dq::CumulativeBasis<K>> quad_bases_;
  std::vector<std::array<double, K>> quad_b2_;
  std::vector<double> quad_scales_;
  RightDualQuaternionManifold manifold_;
  std::vector<PoseCosts> pose_costs_;
  std::vector<std::unique_ptr<DqImuCost<K>>> imu_costs_;
  std::vector<std::unique_ptr<DqSmoothnessCost<K>>> smooth_;
};

}  // namespace dqfit

/// Runs the coupled fitter of order K (defined in fit_problem_dq_k<K>.cpp).
template <int K>
FitResult fitDq(FitSetup setup, const FitOptions& options) {
  return dqfit::DqFitter<K>(std::move(setup), options).run();
}

}  // namespace dqpose::fusion::detail
