// Manifold and residuals of the COUPLED fitter (`--coupling dq`): the trajectory world_T_M(t)
// is one cumulative B-spline of unit dual quaternions (dq/spline/segment.h, screw motion between
// control points), M = the body frame of the first pose stream.
//
// Parameter blocks: each control point X_i is 8 doubles [r.x r.y r.z r.w d.x d.y d.z d.w]
// (DualQuaternion::coeffs()). The manifold perturbs on the RIGHT, the side of the spline
// Jacobians (Se3Jacobians):
//   Plus(X, delta)  = normalize(X exp(delta)),  delta = [v; w] in R^6 (body frame of X)
//   Minus(Y, X)     = log(X^-1 Y)
//   PlusJacobian  P = d (X exp(delta)) / d delta |0 = [ 0     P(r) ]   rows [r; d] (4 + 4),
//                                                     [ P(r)  P(d) ]   cols [v; w] (3 + 3)
//     (X (1/2)(w + eps v) = 1/2 r w + eps 1/2 (r v + d w); P(q) = d(q (0, x/2))/dx, 4 x 3,
//     RightQuaternionManifold::plusJacobian, linear in q)
//   MinusJacobian L = [ 4 P(d)^T  4 P(r)^T ]   (6 x 8: v = 2 vec(r^* dd + d^* dr), w = 2 vec(r^*
//   dr))
//                     [ 4 P(r)^T  0        ]
// For a unit X (|r| = 1, r.d = 0) L P = I exactly: P(r)^T P(r) = I/4 and P(r)^T P(d) is
// skew-symmetric (r^* d is a pure quaternion), so the off-diagonal block cancels. A residual
// with tangent Jacobian J_t (m x 6) reports the ambient Jacobian J_a = J_t L (m x 8), so that
// J_a P = J_t, which is what Ceres multiplies by PlusJacobian (ambientFromTangentDq).
//
// Residuals (the split fitter's models, pose_residual.h / imu_residual.h / smoothness_residual.h,
// on the coupled spline). With X(t) = (R, p), body twist xi = [v; w] and twist rate
// [v'; alpha] (dq/spline/segment.h), eps the body-frame pose error X <- X exp(eps):
//   rotation     r_R = log(q_meas^-1 R) / sigma_R,      d r_R / d delta_i = Jr^-1(r) J^pose_w,i
//   translation  r_p = (p - p_meas) / sigma_p,          d r_p / d delta_i = R J^pose_v,i
//     (X exp(eps) has translation p + R V(e_w) e_v ~= p + R e_v)
//   gyro         r_g = ((I + E_g) R_MI^T w + b_g(t) - omega_meas) / sigma_g
//   accel        r_a = ((I + E_a) R_MI^T f_M + b_a(t) - a_meas) / sigma_a,
//     f_M = R^T (p'' - g) + alpha x l + w x (w x l) = v' + w x v - R^T g + alpha x l + w x (w x l)
//     (p'' = R (v' + w x v), dq::Se3Sample::linearAccelerationBody), so
//     d f_M = J^rate_v + [w]x J^twist_v - [v]x J^twist_w - [R^T g]x J^pose_w - [l]x J^rate_w
//             + ((w.l) I + w l^T - 2 l w^T) J^twist_w,       d f_M / d d_g = -R^T dg/dd
//   smoothness   per segment, n-point Gauss-Legendre: r = [sqrt(lambda_p w_q dt) (v' + w x v)_q;
//                sqrt(lambda_R w_q dt) alpha_q], so |r|^2 ~= lambda_p int |p''|^2 + lambda_R int
//                |alpha|^2
//                (|p''| = |v' + w x v|: the world acceleration of the body origin, as in the split
//                fitter; but nonlinear here, so by quadrature instead of the exact Gram matrix).
// (J^x_v, J^x_w: the top / bottom 3 rows of the 6 x 6 Se3Jacobians for control point i.)
// Each cost reads its 1/sigma (or sqrt lambda) through a pointer and pose costs have a gate,
// as in the split fitter (re-estimated between solver rounds without rebuilding the problem).
// Parameter blocks, in order:
//   pose (rotation or translation): K control points [8]
//   IMU (gyro and accel of one sample in one block, residual 6: one SE3 evaluation for both):
//          K control points, 1 or 2 gyro-bias knots [3], E_g [9], 1 or 2 accel-bias knots [3],
//          gravity d [2], E_a [9], and in the fit the calibration blocks rotation phi [3], lever
//          arm [3], offset [1], drift [1] (imu_calibration.h: the same parameters and Jacobian
//          pieces as the split kernels)
//   smoothness: K control points
#pragma once

#include <ceres/cost_function.h>
#include <ceres/manifold.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <vector>

#include "dq/dual_quaternion.h"
#include "dq/exp_log.h"
#include "dq/quaternion.h"
#include "dq/spline/basis.h"
#include "dq/spline/segment.h"
#include "fusion/fit/model/bias_model.h"
#include "fusion/fit/model/gravity.h"
#include "fusion/fit/model/imu_calibration.h"
#include "fusion/fit/model/imu_residual.h"
#include "fusion/fit/model/quaternion_manifold.h"
#include "fusion/fit/model/smoothness_residual.h"

namespace dqpose::fusion {

/// Unit dual quaternion [r.x r.y r.z r.w d.x d.y d.z d.w] with right perturbation
/// X exp(delta), delta = [v; w] (see the header comment).
class RightDualQuaternionManifold final : public ceres::Manifold {
 public:
  int AmbientSize() const override { return 8; }
  int TangentSize() const override { return 6; }

  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override {
    const dq::DualQuaterniond X =
        dq::DualQuaterniond::fromCoeffs(Eigen::Map<const dq::Vector8<double>>(x));
    const dq::Vector6<double> d = Eigen::Map<const dq::Vector6<double>>(delta);
    Eigen::Map<dq::Vector8<double>>{x_plus_delta} =
        (X * dq::DualQuaterniond::exp(d)).normalized().coeffs();
    return true;
  }

  bool PlusJacobian(const double* x, double* jacobian) const override {
    Eigen::Map<Eigen::Matrix<double, 8, 6, Eigen::RowMajor>>{jacobian} = plusJacobian(x);
    return true;
  }

  bool Minus(const double* y, const double* x, double* y_minus_x) const override {
    const dq::DualQuaterniond X =
        dq::DualQuaterniond::fromCoeffs(Eigen::Map<const dq::Vector8<double>>(x));
    const dq::DualQuaterniond Y =
        dq::DualQuaterniond::fromCoeffs(Eigen::Map<const dq::Vector8<double>>(y));
    Eigen::Map<dq::Vector6<double>>{y_minus_x} = (X.quaternionConjugate() * Y).log();
    return true;
  }

  bool MinusJacobian(const double* x, double* jacobian) const override {
    Eigen::Map<Eigen::Matrix<double, 6, 8, Eigen::RowMajor>>{jacobian} = minusJacobian(x);
    return true;
  }

  /// P (8 x 6) at delta = 0.
  static Eigen::Matrix<double, 8, 6> plusJacobian(const double* x) {
    Eigen::Matrix<double, 8, 6> P;
    P.topLeftCorner<4, 3>().setZero();
    P.topRightCorner<4, 3>() = RightQuaternionManifold::plusJacobian(x);
    P.bottomLeftCorner<4, 3>() = RightQuaternionManifold::plusJacobian(x);
    P.bottomRightCorner<4, 3>() = RightQuaternionManifold::plusJacobian(x + 4);
    return P;
  }

  /// L (6 x 8), the left inverse of P used as the Minus Jacobian.
  static Eigen::Matrix<double, 6, 8> minusJacobian(const double* x) {
    Eigen::Matrix<double, 6, 8> L;
    L.topLeftCorner<3, 4>() = 4.0 * RightQuaternionManifold::plusJacobian(x + 4).transpose();
    L.topRightCorner<3, 4>() = 4.0 * RightQuaternionManifold::plusJacobian(x).transpose();
    L.bottomLeftCorner<3, 4>() = 4.0 * RightQuaternionManifold::plusJacobian(x).transpose();
    L.bottomRightCorner<3, 4>().setZero();
    return L;
  }
};

namespace detail {
/// 4 P(q)^T / 2 for q = [x y z w] (3 x 4), see quaternion_manifold.h.
inline Eigen::Matrix<double, 3, 4> halfMinusBlock(const double* q) {
  const double x = q[0], y = q[1], z = q[2], w = q[3];
  Eigen::Matrix<double, 3, 4> F;
  F << w, z, -y, -x,  //
      -z, w, x, -y,   //
      y, -x, w, -z;
  return F;
}
}  // namespace detail

/// Writes J_a = J_t L (Rows x 8, row-major, Ceres layout) for the tangent Jacobian J_t (Rows x 6,
/// columns [dv; dw]) of the dual-quaternion block x (see the header comment).
template <int Rows>
inline void ambientFromTangentDq(const double* x, const Eigen::Matrix<double, Rows, 6>& J_t,
                                 double* J_a) {
  const Eigen::Matrix<double, 3, 4> Fr = detail::halfMinusBlock(x),
                                    Fd = detail::halfMinusBlock(x + 4);
  Eigen::Map<Eigen::Matrix<double, Rows, 8, Eigen::RowMajor>> out(J_a);
  out.template leftCols<4>().noalias() =
      2.0 * (J_t.template leftCols<3>() * Fd + J_t.template rightCols<3>() * Fr);
  out.template rightCols<4>().noalias() = 2.0 * (J_t.template leftCols<3>() * Fr);
}

/// What a pose-measurement cost of the coupled spline measures.
enum class DqPoseChannel { kRotation, kTranslation };

/// Rotation or translation measurement on the coupled spline: residual 3, parameters K x [8].
template <int K>
class DqPoseCost final : public ceres::CostFunction {
 public:
  DqPoseCost(DqPoseChannel channel, const dq::CumulativeBasis<K>& basis,
             const Eigen::Quaterniond& measured_q, const Eigen::Vector3d& measured_p,
             const double* inv_sigma)
      : channel_(channel),
        basis_(basis),
        measured_inv_(measured_q.conjugate()),
        measured_p_(measured_p),
        inv_sigma_(inv_sigma) {
    set_num_residuals(3);
    for (int i = 0; i < K; ++i) mutable_parameter_block_sizes()->push_back(8);
  }

  void setGate(double gate) { gate_ = gate; }
  double gate() const { return gate_; }
  DqPoseChannel channel() const { return channel_; }

  /// The unwhitened residual: log(q_meas^-1 R(t)) [rad] or p(t) - p_meas [m].
  Eigen::Vector3d rawResidual(double const* const* params) const {
    const dq::Se3Sample<double> s = dq::segmentEvaluate<dq::Se3Group<double>, K>(params, basis_, 0);
    return residualOf(s);
  }

  bool Evaluate(double const* const* params, double* residuals, double** jacobians) const override {
    const double scale = *inv_sigma_ * gate_;
    dq::Se3Jacobians<K, double> J;
    const bool want_jac = jacobians != nullptr;
    const dq::Se3Sample<double> s =
        dq::segmentEvaluate<dq::Se3Group<double>, K>(params, basis_, 0, want_jac ? &J : nullptr);
    const Eigen::Vector3d r = residualOf(s);
    Eigen::Map<Eigen::Vector3d>{residuals} = scale * r;
    if (!want_jac) return true;
    Eigen::Matrix3d A;
    int row0 = 0;
    if (channel_ == DqPoseChannel::kRotation) {
      A = scale * dq::rightJacobianInverse(r);
      row0 = 3;
    } else {
      A = scale * s.pose.rotationMatrix();
    }
    for (int i = 0; i < K; ++i) {
      if (jacobians[i] == nullptr) continue;
      const Eigen::Matrix<double, 3, 6> Jt = A * J.pose[i].template middleRows<3>(row0);
      ambientFromTangentDq<3>(params[i], Jt, jacobians[i]);
    }
    return true;
  }

 private:
  Eigen::Vector3d residualOf(const dq::Se3Sample<double>& s) const {
    if (channel_ == DqPoseChannel::kRotation)
      return dq::quatLog(Eigen::Quaterniond(measured_inv_ * s.pose.rotation()));
    return s.pose.translation() - measured_p_;
  }

  DqPoseChannel channel_;
  dq::CumulativeBasis<K> basis_;
  Eigen::Quaterniond measured_inv_;
  Eigen::Vector3d measured_p_;
  const double* inv_sigma_;
  double gate_ = 1.0;
};

/// Gyro and accelerometer of one IMU sample on the coupled spline, in ONE block (one SE3
/// evaluation for both; neither has a robust loss, so this equals two blocks): residual 6
/// [r_g; r_a]; parameters K x [8], bias.count x [3] gyro bias, E_g [9], bias.count x [3]
/// accel bias, gravity [2], E_a [9], and with a DqImuTiming the calibration blocks rotation
/// [3], lever arm [3], offset [1], drift [1] (imu_calibration.h). 1/sigma, the gravity model
/// and the calibration model are read through pointers.
/// Where a calibrated sample sits: the model, the knots, its segment and prepared time u.
struct DqImuTiming {
  const ImuCalibrationModel* model = nullptr;
  const dq::KnotVector* knots = nullptr;
  int segment = 0;
  double u = 0.0;
};

template <int K>
class DqImuCost final : public ceres::CostFunction {
 public:
  /// A fixed extrinsic (no calibration blocks).
  DqImuCost(const dq::CumulativeBasis<K>& basis, const Eigen::Vector3d& gyro,
            const Eigen::Vector3d& accel, const BiasKnots::Weights& bias,
            const ImuExtrinsic& extrinsic, const GravityModel* gravity,
            const double* inv_sigma_gyro, const double* inv_sigma_accel)
      : DqImuCost(basis, gyro, accel, bias, ImuCalibration::fixed(extrinsic.R_MI, extrinsic.p_MI),
                  gravity, inv_sigma_gyro, inv_sigma_accel) {}
  /// A fixed calibration (no calibration blocks; the fitter's constant-calibration fast path).
  DqImuCost(const dq::CumulativeBasis<K>& basis, const Eigen::Vector3d& gyro,
            const Eigen::Vector3d& accel, const BiasKnots::Weights& bias,
            const ImuCalibration& fixed, const GravityModel* gravity, const double* inv_sigma_gyro,
            const double* inv_sigma_accel)
      : DqImuCost(basis, gyro, accel, bias, gravity, inv_sigma_gyro, inv_sigma_accel,
                  DqImuTiming{}) {
    fixed_ = fixed;
  }
  /// The calibration blocks appended (timing.model and timing.knots set; basis at timing.u).
  DqImuCost(const dq::CumulativeBasis<K>& basis, const Eigen::Vector3d& gyro,
            const Eigen::Vector3d& accel, const BiasKnots::Weights& bias,
            const GravityModel* gravity, const double* inv_sigma_gyro,
            const double* inv_sigma_accel, const DqImuTiming& timing)
      : basis_(basis),
        gyro_(gyro),
        accel_(accel),
        bias_(bias),
        gravity_(gravity),
        inv_gyro_(inv_sigma_gyro),
        inv_accel_(inv_sigma_accel),
        timing_(timing) {
    set_num_residuals(6);
    for (int i = 0; i < K; ++i) mutable_parameter_block_sizes()->push_back(8);
    for (int i = 0; i < bias.count; ++i) mutable_parameter_block_sizes()->push_back(3);
    mutable_parameter_block_sizes()->push_back(9);
    for (int i = 0; i < bias.count; ++i) mutable_parameter_block_sizes()->push_back(3);
    mutable_parameter_block_sizes()->push_back(2);
    mutable_parameter_block_sizes()->push_back(9);
    if (timing_.model != nullptr)
      for (int size : {3, 3, 1, 1}) mutable_parameter_block_sizes()->push_back(size);
  }

  /// Factors on the whitened gyro / accel rows (FitCore's IMU gates: 1 in, 0 gated out).
  void setGates(double gyro_gate, double accel_gate) {
    gyro_gate_ = gyro_gate;
    accel_gate_ = accel_gate;
  }

  /// Unwhitened residuals [gyro rad/s; accel m/s^2].
  dq::Vector6<double> rawResidual(double const* const* params) const {
    dq::Vector6<double> r;
    const ImuCalibration cal = calibration(params);
    evaluateImpl(basisAt(cal), cal, params, &r, nullptr, 1.0, 1.0);
    return r;
  }

  bool Evaluate(double const* const* params, double* residuals, double** jacobians) const override {
    dq::Vector6<double> r;
    const ImuCalibration cal = calibration(params);
    const double sg = *inv_gyro_ * gyro_gate_, sa = *inv_accel_ * accel_gate_;
    const dq::CumulativeBasis<K> basis = basisAt(cal);
    evaluateImpl(basis, cal, params, &r, jacobians, sg, sa);
    Eigen::Map<dq::Vector6<double>>{residuals} = r;
    if (jacobians != nullptr && timing_.model != nullptr) {
      const int c0 = calibrationBlock();
      const ImuCalibrationBlocks idx{c0, c0 + 1, c0 + 2, c0 + 3};
      const JacobianWriter out(jacobians, parameter_block_sizes().data(), 0, false);
      if (wantsTime(out, idx)) {
        const double t = cal.time(timing_.u);
        const dq::Vector6<double> rate = residualTimeRate<K>(
            *timing_.knots, timing_.segment, t, 2, [&](const dq::CumulativeBasis<K>& b) {
              dq::Vector6<double> x;
              evaluateImpl(b, cal, params, &x, nullptr, sg, sa);
              return x;
            });
        writeTimeJacobians<6>(out, idx, cal, t, rate);
      }
    }
    return true;
  }

 private:
  static Eigen::Vector3d biasAt(double const* const* params, int first,
                                const BiasKnots::Weights& w) {
    Eigen::Vector3d b = w.w[0] * Eigen::Map<const Eigen::Vector3d>(params[first]);
    if (w.count == 2) b += w.w[1] * Eigen::Map<const Eigen::Vector3d>(params[first + 1]);
    return b;
  }
  /// The first calibration block (after E_a: K + (b + 1) + (b + 2) blocks before it).
  int calibrationBlock() const { return K + 2 * bias_.count + 3; }
  ImuCalibration calibration(double const* const* params) const {
    if (timing_.model == nullptr) return fixed_;
    const int c0 = calibrationBlock();
    return ImuCalibration::at(*timing_.model, params[c0], params[c0 + 1], params[c0 + 2],
                              params[c0 + 3]);
  }
  dq::CumulativeBasis<K> basisAt(const ImuCalibration& cal) const {
    if (timing_.model == nullptr || !cal.timeShifted()) return basis_;
    return timing_.knots->template basis<K>(timing_.segment, cal.time(timing_.u), 2);
  }

  void evaluateImpl(const dq::CumulativeBasis<K>& basis, const ImuCalibration& cal,
                    double const* const* params, dq::Vector6<double>* r, double** jacobians,
                    double sg, double sa) const {
    const bool want_jac = jacobians != nullptr;
    const int bg0 = K, eg = K + bias_.count, ba0 = eg + 1, gb = ba0 + bias_.count, ea = gb + 1;
    const Eigen::Matrix3d& R_IM = cal.R_IM;
    const Eigen::Vector3d& l = cal.l;
    const bool lever = cal.lever;
    dq::Se3Jacobians<K, double> J;
    const dq::Se3Sample<double> s =
        dq::segmentEvaluate<dq::Se3Group<double>, K>(params, basis, 2, want_jac ? &J : nullptr);
    Eigen::Matrix<double, 3, 2> Jg;
    const Eigen::Vector3d g = gravity_->gravity(params[gb], want_jac ? &Jg : nullptr);
    const Eigen::Matrix3d R = s.pose.rotationMatrix();
    const Eigen::Vector3d v = s.twist.template head<3>(), w = s.twist.template tail<3>();
    const Eigen::Vector3d alpha = s.twist_rate.template tail<3>();
    const Eigen::Vector3d g_M = R.transpose() * g;
    Eigen::Vector3d f = Eigen::Vector3d(s.twist_rate.template head<3>()) + w.cross(v) - g_M;
    if (lever) f += alpha.cross(l) + w.cross(w.cross(l));
    const Eigen::Matrix3d Eg =
        Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(params[eg]);
    const Eigen::Matrix3d Ea =
        Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(params[ea]);
    const Eigen::Vector3d w_I = R_IM * w, f_I = R_IM * f;
    r->template head<3>() = sg * (w_I + Eg * w_I + biasAt(params, bg0, bias_) - gyro_);
    r->template tail<3>() = sa * (f_I + Ea * f_I + biasAt(params, ba0, bias_) - accel_);
    if (!want_jac) return;

    const Eigen::Matrix3d SEg = sg * (Eigen::Matrix3d::Identity() + Eg);
    const Eigen::Matrix3d SEa = sa * (Eigen::Matrix3d::Identity() + Ea);
    const Eigen::Matrix3d Sg = SEg * R_IM;
    const Eigen::Matrix3d S = SEa * R_IM;
    const Eigen::Matrix3d A_w = S * dq::hat(w), A_rot = -S * dq::hat(g_M);
    Eigen::Matrix3d A_alpha = Eigen::Matrix3d::Zero(), A_omega = -S * dq::hat(v);
    if (lever) {
      A_alpha = -S * dq::hat(l);
      A_omega += S * (w.dot(l) * Eigen::Matrix3d::Identity() + w * l.transpose() -
                      2.0 * l * w.transpose());
    }
    for (int i = 0; i < K; ++i) {
      if (jacobians[i] == nullptr) continue;
      Eigen::Matrix<double, 6, 6> Jt;
      Jt.template topRows<3>() = Sg * J.twist[i].template bottomRows<3>();
      Jt.template bottomRows<3>() = S * J.twist_rate[i].template topRows<3>() +
                                    A_w * J.twist[i].template topRows<3>() +
                                    A_omega * J.twist[i].template bottomRows<3>() +
                                    A_rot * J.pose[i].template bottomRows<3>();
      if (lever) Jt.template bottomRows<3>() += A_alpha * J.twist_rate[i].template bottomRows<3>();
      ambientFromTangentDq<6>(params[i], Jt, jacobians[i]);
    }
    for (int k = 0; k < bias_.count; ++k) {
      if (double* Jb = jacobians[bg0 + k]) {
        Eigen::Map<Eigen::Matrix<double, 6, 3, Eigen::RowMajor>> M(Jb);
        M.setZero();
        M.template topRows<3>() = (sg * bias_.w[k]) * Eigen::Matrix3d::Identity();
      }
      if (double* Jb = jacobians[ba0 + k]) {
        Eigen::Map<Eigen::Matrix<double, 6, 3, Eigen::RowMajor>> M(Jb);
        M.setZero();
        M.template bottomRows<3>() = (sa * bias_.w[k]) * Eigen::Matrix3d::Identity();
      }
    }
    if (double* JE = jacobians[eg]) {
      Eigen::Map<Eigen::Matrix<double, 6, 9, Eigen::RowMajor>> M(JE);
      M.setZero();
      intrinsicJacobian(sg * w_I, JE);  // rows 0..2 (row-major: the first 27 entries)
    }
    if (double* JE = jacobians[ea]) {
      Eigen::Map<Eigen::Matrix<double, 6, 9, Eigen::RowMajor>> M(JE);
      M.setZero();
      intrinsicJacobian(sa * f_I, JE + 27);  // rows 3..5
    }
    if (double* Jgd = jacobians[gb]) {
      Eigen::Map<Eigen::Matrix<double, 6, 2, Eigen::RowMajor>> M(Jgd);
      M.template topRows<3>().setZero();
      M.template bottomRows<3>() = -S * R.transpose() * Jg;
    }
    if (timing_.model != nullptr) {  // rotation: gyro and accel rows; lever arm: accel rows only
      const int c0 = ea + 1;
      const ImuCalibrationBlocks idx{c0, c0 + 1, -1, -1};
      const JacobianWriter out(jacobians, parameter_block_sizes().data(), 0, false);
      writeRotationJacobian(out, idx, cal, SEg, w_I, 0);
      writeRotationJacobian(out, idx, cal, SEa, f_I, 3);
      if (out.wants(c0 + 1)) out.euclidean(c0 + 1, Eigen::Matrix3d::Zero(), 0);
      writeLeverJacobian(out, idx, cal, SEa, w, alpha, 3);
    }
  }

  dq::CumulativeBasis<K> basis_;
  Eigen::Vector3d gyro_, accel_;
  BiasKnots::Weights bias_;
  const GravityModel* gravity_;
  const double* inv_gyro_;
  const double* inv_accel_;
  double gyro_gate_ = 1.0, accel_gate_ = 1.0;
  DqImuTiming timing_;
  ImuCalibration fixed_;  // the extrinsic without calibration blocks
};

/// Quadrature points per segment of the coupled smoothness prior: exact for the split spline's
/// |p''|^2 (degree 2K - 6) up to K = 6.
template <int K>
inline constexpr int kDqSmoothnessNodes = K <= 5 ? 3 : 4;

/// Smoothness of one segment of the coupled spline (see the header comment): residual 6 N
/// (3 N linear [q*3 + axis], then 3 N angular), parameters K x [8]. The bases at the N nodes
/// and the scales sqrt(w_q dt) are shared by all segments (owned by the caller, must outlive
/// the cost); sqrt(lambda_p), sqrt(lambda_R) read through pointers.
template <int K>
class DqSmoothnessCost final : public ceres::CostFunction {
 public:
  static constexpr int kNodes = kDqSmoothnessNodes<K>;

  DqSmoothnessCost(const std::vector<dq::CumulativeBasis<K>>* bases,
                   const std::vector<double>* scales, const double* sqrt_lambda_p,
                   const double* sqrt_lambda_r)
      : bases_(bases),
        scales_(scales),
        sqrt_lambda_p_(sqrt_lambda_p),
        sqrt_lambda_r_(sqrt_lambda_r) {
    set_num_residuals(6 * kNodes);
    for (int i = 0; i < K; ++i) mutable_parameter_block_sizes()->push_back(8);
  }

  /// int |p''|^2 [m^2/s^3] and int |alpha|^2 [rad^2/s^3] over the segment (quadrature).
  void integrals(double const* const* params, double* linear, double* angular) const {
    const auto ctrl = dq::controlPointsFromParameters<dq::Se3Group<double>, K>(params);
    const auto d = dq::segmentIncrements<dq::Se3Group<double>, K>(ctrl);
    *linear = *angular = 0.0;
    for (int q = 0; q < kNodes; ++q) {
      const dq::Se3Sample<double> s =
          dq::segmentEvaluate<dq::Se3Group<double>, K>(ctrl[0], d, (*bases_)[q], 2);
      const double c2 = (*scales_)[q] * (*scales_)[q];
      *linear += c2 * s.linearAccelerationBody().squaredNorm();
      *angular += c2 * s.twist_rate.template tail<3>().squaredNorm();
    }
  }

  bool Evaluate(double const* const* params, double* residuals, double** jacobians) const override {
    const double slp = *sqrt_lambda_p_, slr = *sqrt_lambda_r_;
    const auto ctrl = dq::controlPointsFromParameters<dq::Se3Group<double>, K>(params);
    const auto d = dq::segmentIncrements<dq::Se3Group<double>, K>(ctrl);
    const bool want_jac = jacobians != nullptr;
    std::array<Eigen::Matrix<double, 6 * kNodes, 6>, K> Jt;
    for (int q = 0; q < kNodes; ++q) {
      dq::Se3Jacobians<K, double> J;
      const dq::Se3Sample<double> s = dq::segmentEvaluate<dq::Se3Group<double>, K>(
          ctrl[0], d, (*bases_)[q], 2, want_jac ? &J : nullptr);
      const double cp = slp * (*scales_)[q], cr = slr * (*scales_)[q];
      const Eigen::Vector3d v = s.twist.template head<3>(), w = s.twist.template tail<3>();
      const Eigen::Vector3d a = Eigen::Vector3d(s.twist_rate.template head<3>()) + w.cross(v);
      for (int k = 0; k < 3; ++k) {
        residuals[3 * q + k] = cp * a[k];
        residuals[3 * kNodes + 3 * q + k] = cr * s.twist_rate[3 + k];
      }
      if (!want_jac) continue;
      const Eigen::Matrix3d Wx = dq::hat(w), Vx = dq::hat(v);
      for (int i = 0; i < K; ++i) {
        Jt[i].template middleRows<3>(3 * q) =
            cp * (J.twist_rate[i].template topRows<3>() + Wx * J.twist[i].template topRows<3>() -
                  Vx * J.twist[i].template bottomRows<3>());
        Jt[i].template middleRows<3>(3 * kNodes + 3 * q) =
            cr * J.twist_rate[i].template bottomRows<3>();
      }
    }
    if (!want_jac) return true;
    for (int i = 0; i < K; ++i)
      if (jacobians[i] != nullptr) ambientFromTangentDq<6 * kNodes>(params[i], Jt[i], jacobians[i]);
    return true;
  }

 private:
  const std::vector<dq::CumulativeBasis<K>>* bases_;
  const std::vector<double>* scales_;
  const double* sqrt_lambda_p_;
  const double* sqrt_lambda_r_;
};

}  // namespace dqpose::fusion
