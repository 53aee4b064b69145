// Gyroscope and accelerometer residuals of the continuous-time fitter (split R3 x SO3 spline of
// world_T_M, M = the body frame of the first pose stream, e.g. the mocap marker).
//
// The IMU frame I is rigidly attached: M_T_I = (R_MI, l = p_MI) (--extrinsic, marker_T_imu), so
// with the spline's R = R_WM(t), p = p_WM(t), body angular velocity w and acceleration alpha (M
// frame, dq/spline/segment.h) and world acceleration a_W = p''(t):
//   omega_I = R_MI^T w
//   p_I     = p + R l  =>  p_I'' = a_W + R (alpha x l + w x (w x l))
//   f_I     = R_WI^T (p_I'' - g_W) = R_MI^T [ R^T (a_W - g_W) + alpha x l + w x (w x l) ]
// Residuals (Kalibr / basalt measurement models, biases b(t) from bias_model.h, g_W from gravity.h,
// optional scale-misalignment intrinsics (Kalibr's "scale-misalignment" IMU model) M = I + E):
//   gyro   r_g = ((I + E_g) R_MI^T w + b_g(t) - omega_meas) / sigma_g
//   accel  r_a = ((I + E_a) f_I + b_a(t) - a_meas) / sigma_a
// with sigma the DISCRETE white-noise std (sigma_c / sqrt(dt) for a continuous density).
// Analytic Jacobians, J_i = spline Jacobians w.r.t. control point i (right perturbation):
//   d r_g / d delta_i = R_MI^T Jw_i / sigma_g
//   d r_a / d delta_i = R_MI^T ( [R^T (a_W - g_W)]x Jrot_i - [l]x Jalpha_i
//                               + ((w . l) I + w l^T - 2 l w^T) Jw_i ) / sigma_a
//   d r_a / d p_i     = R_MI^T R^T B''_i(t) / sigma_a
//   d r_a / d d       = -R_MI^T R^T (d g_W / d d) / sigma_a
//   d r / d b_k       = w_k I / sigma           (bias knot weights)
//   d r / d E_(r,c)   = x_c e_r / sigma         (x = R_MI^T w or f_I; E row-major, 9 parameters)
// (with intrinsics, every Jacobian above except the bias and E ones is left-multiplied by I + E).
// ((R exp(e))^T v ~= R^T v + [R^T v]x e; d (w x (w x l)) / d w = (w . l) I + w l^T - 2 l w^T.)
// Parameter blocks, in order:
//   gyro:  K rotations [x y z w], then 1 or 2 gyro-bias knots [3], E_g [9]
//   accel: K rotations, K positions [3], 1 or 2 accel-bias knots [3], gravity d [2], E_a [9]
// (the fitter holds E constant at 0 unless the intrinsics are estimated).
#pragma once

#include <ceres/cost_function.h>

#include <Eigen/Core>
#include <array>
#include <memory>
#include <vector>

#include "dq/quaternion.h"
#include "dq/spline/basis.h"
#include "dq/spline/r3_segment.h"
#include "dq/spline/segment.h"
#include "fusion/fit/model/bias_model.h"
#include "fusion/fit/model/gravity.h"
#include "fusion/fit/model/imu_calibration.h"
#include "fusion/fit/model/quaternion_manifold.h"
#include "fusion/fit/solver/jacobian_writer.h"

namespace dqpose::fusion {

/// The IMU-to-body extrinsic used by the IMU residuals: M_T_I.
struct ImuExtrinsic {
  Eigen::Matrix3d R_MI = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p_MI = Eigen::Vector3d::Zero();
  bool hasLeverArm() const { return p_MI.squaredNorm() > 0.0; }
};

/// d (E x) / d E for E row-major (3 x 9, row-major): row r has x in columns 3r .. 3r+2.
inline void intrinsicJacobian(const Eigen::Vector3d& x, double* J) {
  Eigen::Map<Eigen::Matrix<double, 3, 9, Eigen::RowMajor>> M(J);
  M.setZero();
  for (int r = 0; r < 3; ++r) M.block<1, 3>(r, 3 * r) = x.transpose();
}

namespace detail {
template <int K, typename T>
std::array<dq::Quaternion<T>, K> normalizedQuaternions(T const* const* params) {
  std::array<dq::Quaternion<T>, K> ctrl;
  for (int i = 0; i < K; ++i)
    ctrl[i] = dq::quatFromXyzw(params[i][0], params[i][1], params[i][2], params[i][3]).normalized();
  return ctrl;
}
}  // namespace detail

/// Templated gyro residual (reference / automatic and numeric differentiation).
template <int K>
struct GyroFunctor {
  dq::CumulativeBasis<K> basis;
  Eigen::Vector3d measured;
  BiasKnots::Weights bias;
  ImuExtrinsic extrinsic;
  double inv_sigma = 1.0;

  template <typename T>
  bool operator()(T const* const* params, T* residual) const {
    const dq::So3Sample<T> s = dq::segmentEvaluate<dq::So3Group<T>, K>(
        detail::normalizedQuaternions<K, T>(params), basis, 1);
    const dq::Vector3<T> w_I = extrinsic.R_MI.transpose().cast<T>() * s.angular_velocity;
    const T* E = params[K + bias.count];
    for (int k = 0; k < 3; ++k) {
      T b = T(bias.w[0]) * params[K][k];
      if (bias.count == 2) b += T(bias.w[1]) * params[K + 1][k];
      const T scaled = w_I[k] + E[3 * k] * w_I[0] + E[3 * k + 1] * w_I[1] + E[3 * k + 2] * w_I[2];
      residual[k] = (scaled + b - T(measured[k])) * T(inv_sigma);
    }
    return true;
  }
};

/// Templated accelerometer residual (reference / automatic and numeric differentiation).
template <int K>
struct AccelFunctor {
  dq::CumulativeBasis<K> basis;
  Eigen::Vector3d measured;
  BiasKnots::Weights bias;
  ImuExtrinsic extrinsic;
  GravityModel gravity;
  double inv_sigma = 1.0;

  template <typename T>
  bool operator()(T const* const* params, T* residual) const {
    const dq::So3Sample<T> s = dq::segmentEvaluate<dq::So3Group<T>, K>(
        detail::normalizedQuaternions<K, T>(params), basis, 2);
    const dq::R3Sample<T> p = dq::r3SegmentEvaluate<K, T>(params + K, basis, 2);
    const int g_block = 2 * K + bias.count;
    const dq::Vector3<T> g = gravity.gravity<T>(params[g_block]);
    const dq::Vector3<T> l = extrinsic.p_MI.cast<T>();
    const dq::Vector3<T> w = s.angular_velocity;
    const dq::Vector3<T> f_M = s.rotation.conjugate() * dq::Vector3<T>(p.acceleration - g) +
                               s.angular_acceleration.cross(l) + w.cross(w.cross(l));
    const dq::Vector3<T> f_I = extrinsic.R_MI.transpose().cast<T>() * f_M;
    const T* E = params[g_block + 1];
    for (int k = 0; k < 3; ++k) {
      T b = T(bias.w[0]) * params[2 * K][k];
      if (bias.count == 2) b += T(bias.w[1]) * params[2 * K + 1][k];
      const T scaled = f_I[k] + E[3 * k] * f_I[0] + E[3 * k + 1] * f_I[1] + E[3 * k + 2] * f_I[2];
      residual[k] = (scaled + b - T(measured[k])) * T(inv_sigma);
    }
    return true;
  }
};

/// The analytic gyro kernel (see the header comment): r = scale ((I + E) R_IM w + b(t) -
/// measured) [3]; blocks: K rotations [x y z w], bias.count knots [3], E [9], then the
/// calibration blocks idx names (imu_calibration.h; the time columns are the caller's).
template <int K>
struct GyroKernel {
  static void evaluate(const dq::CumulativeBasis<K>& basis, const Eigen::Vector3d& measured,
                       const BiasKnots::Weights& bias, const ImuCalibration& cal, double scale,
                       double const* const* params, double* residual, const JacobianWriter* out,
                       const ImuCalibrationBlocks& idx = {}) {
    dq::So3Jacobians<K, double> J;
    const dq::So3Sample<double> s =
        dq::segmentEvaluate<dq::So3Group<double>, K>(params, basis, 1, out ? &J : nullptr);
    const Eigen::Vector3d x = cal.R_IM * s.angular_velocity;
    const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> E(params[K + bias.count]);
    Eigen::Vector3d b = bias.w[0] * Eigen::Map<const Eigen::Vector3d>(params[K]);
    if (bias.count == 2) b += bias.w[1] * Eigen::Map<const Eigen::Vector3d>(params[K + 1]);
    Eigen::Map<Eigen::Vector3d>{residual} = scale * (x + E * x + b - measured);
    if (out == nullptr) return;
    const Eigen::Matrix3d SE = scale * (Eigen::Matrix3d::Identity() + E);
    const Eigen::Matrix3d S = SE * cal.R_IM;
    for (int i = 0; i < K; ++i)
      if (out->wants(i)) out->rotation<3>(i, params[i], S * J.angular_velocity[i]);
    for (int k = 0; k < bias.count; ++k) out->scaledIdentity(K + k, scale * bias.w[k]);
    if (out->wants(K + bias.count)) {
      Eigen::Matrix<double, 3, 9, Eigen::RowMajor> JE;
      intrinsicJacobian(scale * x, JE.data());
      out->euclidean(K + bias.count, JE);
    }
    writeRotationJacobian(*out, idx, cal, SE, x);
  }
};

/// The analytic accelerometer kernel (see the header comment): r = scale ((I + E) f_I + b(t) -
/// measured) [3]; blocks: K rotations [x y z w], K positions [3], bias.count knots [3], gravity
/// d [2], E [9], then the calibration blocks idx names (imu_calibration.h; the time columns are
/// the caller's).
template <int K>
struct AccelKernel {
  static void evaluate(const dq::CumulativeBasis<K>& basis, const Eigen::Vector3d& measured,
                       const BiasKnots::Weights& bias, const ImuCalibration& cal,
                       const GravityModel& gravity, double scale, double const* const* params,
                       double* residual, const JacobianWriter* out,
                       const ImuCalibrationBlocks& idx = {}) {
    const bool want_jac = out != nullptr;
    const bool lever = cal.lever;
    const Eigen::Vector3d& l = cal.l;
    const Eigen::Matrix3d& R_IM = cal.R_IM;
    const std::array<double, K> acc_weights = dq::basisFromCumulative<K>(basis.d2);  // B_i''(t)
    dq::So3Jacobians<K, double> J;
    const dq::So3Sample<double> s =
        dq::segmentEvaluate<dq::So3Group<double>, K>(params, basis, 2, want_jac ? &J : nullptr);
    Eigen::Vector3d a_W = Eigen::Vector3d::Zero();
    for (int i = 0; i < K; ++i)
      a_W += acc_weights[i] * Eigen::Map<const Eigen::Vector3d>(params[K + i]);
    const int b0 = 2 * K;
    const int g_block = b0 + bias.count;
    Eigen::Matrix<double, 3, 2> Jg;
    const Eigen::Vector3d g = gravity.gravity(params[g_block], want_jac ? &Jg : nullptr);
    const Eigen::Matrix3d R = s.rotation.toRotationMatrix();
    const Eigen::Vector3d body = R.transpose() * (a_W - g);
    const Eigen::Vector3d& w = s.angular_velocity;
    Eigen::Vector3d f = body;
    if (lever) f += s.angular_acceleration.cross(l) + w.cross(w.cross(l));
    Eigen::Vector3d b = bias.w[0] * Eigen::Map<const Eigen::Vector3d>(params[b0]);
    if (bias.count == 2) b += bias.w[1] * Eigen::Map<const Eigen::Vector3d>(params[b0 + 1]);
    const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> E(params[g_block + 1]);
    const Eigen::Vector3d f_I = R_IM * f;
    Eigen::Map<Eigen::Vector3d>{residual} = scale * (f_I + E * f_I + b - measured);
    if (!want_jac) return;

    const Eigen::Matrix3d SE = scale * (Eigen::Matrix3d::Identity() + E);
    const Eigen::Matrix3d S = SE * R_IM;
    const Eigen::Matrix3d A_rot = S * dq::hat(body);
    Eigen::Matrix3d A_alpha = Eigen::Matrix3d::Zero(), A_omega = Eigen::Matrix3d::Zero();
    if (lever) {
      A_alpha = -S * dq::hat(l);
      A_omega = S * (w.dot(l) * Eigen::Matrix3d::Identity() + w * l.transpose() -
                     2.0 * l * w.transpose());
    }
    for (int i = 0; i < K; ++i) {
      if (!out->wants(i)) continue;
      Eigen::Matrix3d Jt = A_rot * J.rotation[i];
      if (lever) Jt += A_alpha * J.angular_acceleration[i] + A_omega * J.angular_velocity[i];
      out->rotation<3>(i, params[i], Jt);
    }
    const Eigen::Matrix3d SRt = S * R.transpose();
    for (int i = 0; i < K; ++i)
      if (out->wants(K + i)) out->euclidean(K + i, acc_weights[i] * SRt);
    for (int k = 0; k < bias.count; ++k) out->scaledIdentity(b0 + k, scale * bias.w[k]);
    if (out->wants(g_block)) out->euclidean(g_block, -SRt * Jg);
    if (out->wants(g_block + 1)) {
      Eigen::Matrix<double, 3, 9, Eigen::RowMajor> JE;
      intrinsicJacobian(scale * f_I, JE.data());
      out->euclidean(g_block + 1, JE);
    }
    writeRotationJacobian(*out, idx, cal, SE, f_I);
    writeLeverJacobian(*out, idx, cal, SE, w, s.angular_acceleration);
  }
};

/// What the analytic gyro and accelerometer costs share: one IMU sample (its basis, measurement
/// and bias-knot weights) at a fixed calibration, its weight 1 / sigma read through a pointer, and
/// the evaluation; the derived cost names its kernel (GyroKernel, AccelKernel) and its blocks.
template <int K>
class ImuSampleCost : public ceres::CostFunction {
 public:
  /// Unwhitened residual [rad/s] (gyro) or [m/s^2] (accelerometer).
  Eigen::Vector3d rawResidual(double const* const* params) const {
    Eigen::Vector3d r;
    kernel(1.0, params, r.data(), nullptr);
    return r;
  }

  bool Evaluate(double const* const* params, double* residuals, double** jacobians) const override {
    const JacobianWriter out(jacobians, parameter_block_sizes().data(), 0, false);
    kernel(*inv_sigma_, params, residuals, jacobians ? &out : nullptr);
    return true;
  }

 protected:
  ImuSampleCost(const dq::CumulativeBasis<K>& basis, const Eigen::Vector3d& measured,
                const BiasKnots::Weights& bias, const ImuCalibration& cal, const double* inv_sigma)
      : basis_(basis), measured_(measured), bias_(bias), cal_(cal), inv_sigma_(inv_sigma) {
    set_num_residuals(3);
  }
  /// The kernel's residual scale * r [3] and Jacobians (out may be null).
  virtual void kernel(double scale, double const* const* params, double* residual,
                      const JacobianWriter* out) const = 0;

  dq::CumulativeBasis<K> basis_;
  Eigen::Vector3d measured_;
  BiasKnots::Weights bias_;
  ImuCalibration cal_;
  const double* inv_sigma_;
};

/// Analytic gyro cost: residual 3; parameters K x [x y z w], bias.count x [3], E [9].
template <int K>
class GyroCost final : public ImuSampleCost<K> {
 public:
  GyroCost(const dq::CumulativeBasis<K>& basis, const Eigen::Vector3d& measured,
           const BiasKnots::Weights& bias, const Eigen::Matrix3d& R_MI, const double* inv_sigma)
      : ImuSampleCost<K>(basis, measured, bias,
                         ImuCalibration::fixed(R_MI, Eigen::Vector3d::Zero()), inv_sigma) {
    for (int i = 0; i < K; ++i) this->mutable_parameter_block_sizes()->push_back(4);
    for (int i = 0; i < bias.count; ++i) this->mutable_parameter_block_sizes()->push_back(3);
    this->mutable_parameter_block_sizes()->push_back(9);
  }

 private:
  void kernel(double scale, double const* const* params, double* residual,
              const JacobianWriter* out) const override {
    GyroKernel<K>::evaluate(this->basis_, this->measured_, this->bias_, this->cal_, scale, params,
                            residual, out);
  }
};

/// Analytic accelerometer cost: residual 3; parameters K x [x y z w], K x [3],
/// bias.count x [3], gravity [2], E [9]. The gravity model is read through a pointer (recentred
/// between rounds).
template <int K>
class AccelCost final : public ImuSampleCost<K> {
 public:
  AccelCost(const dq::CumulativeBasis<K>& basis, const Eigen::Vector3d& measured,
            const BiasKnots::Weights& bias, const ImuExtrinsic& extrinsic,
            const GravityModel* gravity, const double* inv_sigma)
      : ImuSampleCost<K>(basis, measured, bias,
                         ImuCalibration::fixed(extrinsic.R_MI, extrinsic.p_MI), inv_sigma),
        gravity_(gravity) {
    for (int i = 0; i < K; ++i) this->mutable_parameter_block_sizes()->push_back(4);
    for (int i = 0; i < K; ++i) this->mutable_parameter_block_sizes()->push_back(3);
    for (int i = 0; i < bias.count; ++i) this->mutable_parameter_block_sizes()->push_back(3);
    this->mutable_parameter_block_sizes()->push_back(2);
    this->mutable_parameter_block_sizes()->push_back(9);
  }

 private:
  void kernel(double scale, double const* const* params, double* residual,
              const JacobianWriter* out) const override {
    AccelKernel<K>::evaluate(this->basis_, this->measured_, this->bias_, this->cal_, *gravity_,
                             scale, params, residual, out);
  }

  const GravityModel* gravity_;
};

/// Zero-mean prior on scale-misalignment intrinsics E (9, row-major): r = E / sigma_E, so an
/// unexcited axis stays at the nominal M = I instead of drifting.
class IntrinsicPriorCost final : public ceres::SizedCostFunction<9, 9> {
 public:
  explicit IntrinsicPriorCost(double sigma) : inv_sigma_(1.0 / sigma) {}
  bool Evaluate(double const* const* params, double* residuals, double** jacobians) const override {
    for (int k = 0; k < 9; ++k) residuals[k] = inv_sigma_ * params[0][k];
    if (jacobians != nullptr && jacobians[0] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, 9, 9, Eigen::RowMajor>> J(jacobians[0]);
      J = inv_sigma_ * Eigen::Matrix<double, 9, 9>::Identity();
    }
    return true;
  }

 private:
  double inv_sigma_;
};

}  // namespace dqpose::fusion
