// Pose-measurement residuals of the continuous-time fitter (split R3 x SO3 spline).
//
// A pose stream measures world_T_body at time t (spline seconds) as (q_meas, p_meas). Rotation
// and translation are separate residual blocks (each with its own robust loss and noise), so a
// corrupted translation does not discard a good rotation and each block touches only its half
// of the control points (a 4x cheaper normal matrix than one 6-vector over both halves):
//   rotation     r_R = log(q_meas^-1 R(t)) / sigma_R         in R^3, rad / rad
//   translation  r_p = (p(t) - p_meas) / sigma_p             in R^3, m / m
// R(t), p(t) the cumulative B-spline on segment s with the K control points s .. s+K-1 (basis
// precomputed, so the measurement time is fixed). log is the principal logarithm of
// dq/exp_log.h, which gives the same vector for q and -q: the residual is sign-invariant, so
// measured quaternions that flip sign between rows never pull the curve through a full turn.
// Jacobians (analytic): with the spline's right-perturbation Jacobians J_i = d eps / d delta_i
// (dq/spline/segment.h) and r = log(E), E = q_meas^-1 R(t):  d r / d delta_i = Jr^-1(r) J_i /
// sigma_R; d r_p / d p_i = B_i(t) I / sigma_p. Rotation Jacobians are returned in ambient [x y z w]
// coordinates for RightQuaternionManifold (quaternion_manifold.h).
//
// Each cost reads its stream's 1/sigma through a pointer (the fitter re-estimates noise between
// solver rounds without rebuilding the problem) and has a gate (1 = active, 0 = rejected
// outlier: zero residual and Jacobian).
#pragma once

#include <ceres/cost_function.h>

#include <Eigen/Core>
#include <array>

#include "dq/exp_log.h"
#include "dq/quaternion.h"
#include "dq/spline/basis.h"
#include "dq/spline/r3_segment.h"
#include "dq/spline/segment.h"
#include "fusion/fit/model/quaternion_manifold.h"
#include "fusion/fit/solver/jacobian_writer.h"

namespace dqpose::fusion {

/// Templated rotation-measurement residual (the reference for the analytic cost, and the
/// functor of the automatic / numeric differentiation variants). Parameters: K blocks of 4
/// ([x y z w], normalized here so ambient-coordinate finite differences are well defined).
template <int K>
struct RotationMeasurementFunctor {
  dq::CumulativeBasis<K> basis;
  Eigen::Quaterniond measured;
  double inv_sigma = 1.0;

  template <typename T>
  bool operator()(T const* const* params, T* residual) const {
    std::array<dq::Quaternion<T>, K> ctrl;
    for (int i = 0; i < K; ++i)
      ctrl[i] =
          dq::quatFromXyzw(params[i][0], params[i][1], params[i][2], params[i][3]).normalized();
    const dq::So3Sample<T> s = dq::segmentEvaluate<dq::So3Group<T>, K>(ctrl, basis, 0);
    const dq::Quaternion<T> e = dq::quatCast<T>(measured).conjugate() * s.rotation;
    const dq::Vector3<T> r = dq::quatLog(e);
    for (int k = 0; k < 3; ++k) residual[k] = r[k] * T(inv_sigma);
    return true;
  }
};

/// Templated translation-measurement residual. Parameters: K blocks of 3.
template <int K>
struct PositionMeasurementFunctor {
  dq::CumulativeBasis<K> basis;
  Eigen::Vector3d measured;
  double inv_sigma = 1.0;

  template <typename T>
  bool operator()(T const* const* params, T* residual) const {
    const dq::R3Sample<T> s = dq::r3SegmentEvaluate<K, T>(params, basis, 0);
    for (int k = 0; k < 3; ++k) residual[k] = (s.position[k] - T(measured[k])) * T(inv_sigma);
    return true;
  }
};

/// The analytic rotation-measurement kernel: r = scale log(measured_inv R(t)) [3], block i =
/// control point i ([x y z w]); the Jacobians (see the header comment) into out (null: none).
template <int K>
struct RotationMeasurementKernel {
  static void evaluate(const dq::CumulativeBasis<K>& basis, const Eigen::Quaterniond& measured_inv,
                       double scale, double const* const* rot, double* residual,
                       const JacobianWriter* out) {
    dq::So3Jacobians<K, double> J;
    const dq::So3Sample<double> s =
        dq::segmentEvaluate<dq::So3Group<double>, K>(rot, basis, 0, out ? &J : nullptr);
    const Eigen::Vector3d r = dq::quatLog(Eigen::Quaterniond(measured_inv * s.rotation));
    Eigen::Map<Eigen::Vector3d>{residual} = scale * r;
    if (out == nullptr) return;
    const Eigen::Matrix3d Jr_inv = scale * dq::rightJacobianInverse(r);
    for (int i = 0; i < K; ++i)
      if (out->wants(i)) out->rotation<3>(i, rot[i], Jr_inv * J.rotation[i]);
  }
};

/// The analytic translation-measurement kernel: r = scale (sum_i B_i p_i - measured) [3], block
/// i = control point i [3], d r / d p_i = scale B_i I.
template <int K>
struct PositionMeasurementKernel {
  static void evaluate(const std::array<double, K>& weights, const Eigen::Vector3d& measured,
                       double scale, double const* const* pos, double* residual,
                       const JacobianWriter* out) {
    Eigen::Vector3d p = -measured;
    for (int i = 0; i < K; ++i) p += weights[i] * Eigen::Map<const Eigen::Vector3d>(pos[i]);
    Eigen::Map<Eigen::Vector3d>{residual} = scale * p;
    if (out == nullptr) return;
    for (int i = 0; i < K; ++i) out->scaledIdentity(i, scale * weights[i]);
  }
};

/// Analytic rotation-measurement cost: residual 3, parameters K x [x y z w].
template <int K>
class RotationMeasurementCost final : public ceres::CostFunction {
 public:
  RotationMeasurementCost(const dq::CumulativeBasis<K>& basis, const Eigen::Quaterniond& measured,
                          const double* inv_sigma)
      : basis_(basis), measured_inv_(measured.conjugate()), inv_sigma_(inv_sigma) {
    set_num_residuals(3);
    for (int i = 0; i < K; ++i) mutable_parameter_block_sizes()->push_back(4);
  }

  void setGate(double gate) { gate_ = gate; }
  double gate() const { return gate_; }

  /// The unwhitened residual log(q_meas^-1 R(t)) [rad] at the given control points.
  Eigen::Vector3d rawResidual(double const* const* params) const {
    Eigen::Vector3d r;
    RotationMeasurementKernel<K>::evaluate(basis_, measured_inv_, 1.0, params, r.data(), nullptr);
    return r;
  }

  bool Evaluate(double const* const* params, double* residuals, double** jacobians) const override {
    const std::array<int, K> strides = filled<K>(4);
    const JacobianWriter out(jacobians, strides.data(), 0, false);
    RotationMeasurementKernel<K>::evaluate(basis_, measured_inv_, *inv_sigma_ * gate_, params,
                                           residuals, jacobians ? &out : nullptr);
    return true;
  }

 private:
  dq::CumulativeBasis<K> basis_;
  Eigen::Quaterniond measured_inv_;
  const double* inv_sigma_;
  double gate_ = 1.0;
};

/// Analytic translation-measurement cost: residual 3, parameters K x [x y z].
template <int K>
class PositionMeasurementCost final : public ceres::CostFunction {
 public:
  PositionMeasurementCost(const dq::CumulativeBasis<K>& basis, const Eigen::Vector3d& measured,
                          const double* inv_sigma)
      : weights_(dq::basisFromCumulative<K>(basis.value)),
        measured_(measured),
        inv_sigma_(inv_sigma) {
    set_num_residuals(3);
    for (int i = 0; i < K; ++i) mutable_parameter_block_sizes()->push_back(3);
  }

  void setGate(double gate) { gate_ = gate; }
  double gate() const { return gate_; }

  /// p(t) - p_meas [m].
  Eigen::Vector3d rawResidual(double const* const* params) const {
    Eigen::Vector3d r;
    PositionMeasurementKernel<K>::evaluate(weights_, measured_, 1.0, params, r.data(), nullptr);
    return r;
  }

  bool Evaluate(double const* const* params, double* residuals, double** jacobians) const override {
    const std::array<int, K> strides = filled<K>(3);
    const JacobianWriter out(jacobians, strides.data(), 0, false);
    PositionMeasurementKernel<K>::evaluate(weights_, measured_, *inv_sigma_ * gate_, params,
                                           residuals, jacobians ? &out : nullptr);
    return true;
  }

 private:
  std::array<double, K> weights_;  // non-cumulative basis B_i(t)
  Eigen::Vector3d measured_;
  const double* inv_sigma_;
  double gate_ = 1.0;
};

}  // namespace dqpose::fusion
