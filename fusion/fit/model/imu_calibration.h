// The IMU calibration refined inside the fit (issue 10): extrinsic rotation, lever arm, time
// offset and clock drift, written ONCE for both trajectory models (the split kernels of
// imu_residual.h and the coupled DqImuCost of fit_dq_residual.h use these pieces).
//
// Parameter blocks (the fit's dense border, next to gravity and the IMU intrinsics; a block not
// in --estimate is a constant block at its start value):
//   rotation  phi [3]    R_MI = R_ref exp(phi)   (R_ref folded in between rounds, recenter(),
//                        as gravity.h; phi is a right perturbation of R_MI)
//   lever arm l   [3]    p_MI [m]
//   offset    d   [1]    the change of the time offset from its start value o0 [s]
//   drift     c   [1]    the change of the clock drift from its start value c0 [s/s]
// Time model: t_imu = t_pose + offset + drift (t_pose - t0), t0 = the first pose of stream 0
// (spline time 0). An IMU sample prepared at spline time u under the start values
// (u = (t_imu - o0 - t0) / (1 + c0), fit_init.cpp) is at spline time
//   t(u) = (u - d) / (1 + c),
// so offset = o0 + (1 + c0) d and 1 + drift = (1 + c0)(1 + c) (FitResult).
// Its segment and bias-knot weights stay the ones at u for the whole fit (Kontiki / basalt
// style): the segment polynomial extrapolates for the small shift (C^(K-2) continuity makes the
// difference to the neighbouring segment O((shift / knot spacing)^(K-1))); the fitter re-runs
// with the refined start when a shift exceeds kMaxShiftKnots of the knot spacing.
// Jacobians of an IMU residual r = S x + b - m, x = R_IM y the IMU-frame quantity (y the body-frame
// one, S = scale (I + E)), all analytic but the time column:
//   dr/dphi = S [x]x Jr(phi)                       ((R exp(phi + e))^T y ~= R_IM y + [x]x Jr e)
//   dr/dl   = S R_IM ([alpha]x + [w]x [w]x)        (accelerometer: f_M = ... + alpha x l + w x (w x
//   l)) dr/dd   = -(dr/dt) / (1 + c),  dr/dc = -t (dr/dt) / (1 + c)
// with dr/dt the central difference of the residual over the spline time, step kTimeStep knot
// spacings (the residual is a smooth function of t within the fixed segment; the error of the
// difference is ~1e-10 relative, test ImuCalibration.*).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "dq/exp_log.h"
#include "dq/quaternion.h"
#include "dq/spline/basis.h"
#include "dq/spline/segment.h"
#include "fusion/fit/solver/jacobian_writer.h"

namespace dqpose::fusion {

/// Shift (in knot spacings) beyond which the fixed segment association is redone (fit_problem.cpp).
constexpr double kMaxShiftKnots = 0.25;
/// Central-difference step of dr/dt, in knot spacings.
constexpr double kTimeStep = 1e-3;

/// The fixed part of the calibration blocks: the reference rotation (see the header comment).
struct ImuCalibrationModel {
  Eigen::Quaterniond marker_R_ref = Eigen::Quaterniond::Identity();
  bool lever_free = false;  ///< the lever-arm terms are evaluated even at l = 0

  /// Folds phi into marker_R_ref and sets phi to 0 (same R_MI).
  void recenter(double* phi) {
    marker_R_ref =
        (marker_R_ref * dq::So3Group<double>::exp(Eigen::Vector3d(phi[0], phi[1], phi[2])))
            .normalized();
    phi[0] = phi[1] = phi[2] = 0.0;
  }
  /// R_MI at phi.
  Eigen::Quaterniond rotation(const double* phi) const {
    return (marker_R_ref * dq::So3Group<double>::exp(Eigen::Vector3d(phi[0], phi[1], phi[2])))
        .normalized();
  }
};

/// The calibration at the current values of its blocks (one per residual evaluation).
struct ImuCalibration {
  Eigen::Matrix3d R_IM = Eigen::Matrix3d::Identity();  ///< R_MI^T
  Eigen::Matrix3d Jr = Eigen::Matrix3d::Identity();    ///< right Jacobian at phi
  Eigen::Vector3d l = Eigen::Vector3d::Zero();         ///< p_MI
  double offset = 0.0, drift = 0.0;                    ///< d [s], c [s/s]
  bool lever = false;                                  ///< evaluate the lever-arm terms

  /// A fixed calibration (R_MI, l), no time change (the residual tests' reference functors).
  static ImuCalibration fixed(const Eigen::Matrix3d& R_MI, const Eigen::Vector3d& l) {
    ImuCalibration c;
    c.R_IM = R_MI.transpose();
    c.l = l;
    c.lever = l.squaredNorm() > 0.0;
    return c;
  }
  /// From the blocks phi [3], l [3], d [1], c [1].
  static ImuCalibration at(const ImuCalibrationModel& model, const double* phi, const double* l,
                           const double* d, const double* c) {
    ImuCalibration k;
    const Eigen::Vector3d v(phi[0], phi[1], phi[2]);
    // At phi = 0 exactly R_ref (bit for bit the fixed-calibration residuals).
    const Eigen::Matrix3d R_ref = model.marker_R_ref.normalized().toRotationMatrix();
    if (v.squaredNorm() > 0.0) {
      k.R_IM = (R_ref * dq::So3Group<double>::exp(v).toRotationMatrix()).transpose();
    } else {
      k.R_IM = R_ref.transpose();
    }
    k.Jr = dq::rightJacobian(v);
    k.l = Eigen::Vector3d(l[0], l[1], l[2]);
    k.lever = model.lever_free || k.l.squaredNorm() > 0.0;
    k.offset = d[0];
    k.drift = c[0];
    return k;
  }
  bool timeShifted() const { return offset != 0.0 || drift != 0.0; }
  /// The spline time of a sample prepared at u.
  double time(double u) const { return timeShifted() ? (u - offset) / (1.0 + drift) : u; }
};

/// Indices of the calibration blocks in a kernel's JacobianWriter (-1: the kernel has none).
struct ImuCalibrationBlocks {
  int rotation = -1, lever = -1, offset = -1, drift = -1;
};

/// dr/dphi = S [x]x Jr into block `rotation`, `row` rows below the writer's first row.
inline void writeRotationJacobian(const JacobianWriter& out, const ImuCalibrationBlocks& idx,
                                  const ImuCalibration& c, const Eigen::Matrix3d& S,
                                  const Eigen::Vector3d& x, int row = 0) {
  if (idx.rotation >= 0 && out.wants(idx.rotation))
    out.euclidean(idx.rotation, S * dq::hat(x) * c.Jr, row);
}

/// dr/dl = S R_IM ([alpha]x + [w]x [w]x) into block `lever`.
inline void writeLeverJacobian(const JacobianWriter& out, const ImuCalibrationBlocks& idx,
                               const ImuCalibration& c, const Eigen::Matrix3d& S,
                               const Eigen::Vector3d& w, const Eigen::Vector3d& alpha,
                               int row = 0) {
  if (idx.lever < 0 || !out.wants(idx.lever)) return;
  const Eigen::Matrix3d W = dq::hat(w);
  out.euclidean(idx.lever, S * c.R_IM * (dq::hat(alpha) + W * W), row);
}

/// Whether the time columns are wanted.
inline bool wantsTime(const JacobianWriter& out, const ImuCalibrationBlocks& idx) {
  return (idx.offset >= 0 && out.wants(idx.offset)) || (idx.drift >= 0 && out.wants(idx.drift));
}

/// dr/dd and dr/dc from rate = dr/dt at spline time t (R rows).
template <int R>
void writeTimeJacobians(const JacobianWriter& out, const ImuCalibrationBlocks& idx,
                        const ImuCalibration& c, double t, const Eigen::Matrix<double, R, 1>& rate,
                        int row = 0) {
  const double inv = 1.0 / (1.0 + c.drift);
  if (idx.offset >= 0 && out.wants(idx.offset)) out.euclidean(idx.offset, -inv * rate, row);
  if (idx.drift >= 0 && out.wants(idx.drift)) out.euclidean(idx.drift, (-t * inv) * rate, row);
}

/// dr/dt at spline time t of segment s: the central difference of residual(basis) (returns an
/// Eigen vector) over t +- kTimeStep knot spacings, the segment held.
template <int K, class F>
auto residualTimeRate(const dq::KnotVector& knots, int s, double t, int derivatives, F&& residual) {
  const double h = kTimeStep * knots.uniformSpacing();
  const auto plus = residual(knots.template basis<K>(s, t + h, derivatives));
  const auto minus = residual(knots.template basis<K>(s, t - h, derivatives));
  return ((plus - minus) / (2.0 * h)).eval();
}

}  // namespace dqpose::fusion
