// The Ceres manifold of the rotation control points, and the ambient-Jacobian helper the
// analytic residuals use.
//
// Control point rotations are Ceres parameter blocks of 4 doubles [x y z w] (the file order;
// Eigen::Quaternion::coeffs()). The manifold perturbs them on the RIGHT, the side the spline
// Jacobians of dq/spline/segment.h use:
//   Plus(q, delta)  = q (x) exp(delta)             delta in R^3 (body frame of q)
//   Minus(y, q)     = log(q^-1 (x) y)
//   PlusJacobian(q) = P = 1/2 [ w I + [v]x ; -v^T ]   (4 x 3, q = (v, w), at delta = 0)
//   MinusJacobian   = 4 P^T                          (3 x 4, at y = q)
// For a unit q the columns of P are orthogonal with norm 1/2, so P^T P = I/4. A residual
// whose Jacobian w.r.t. the tangent is J_t (m x 3) reports the ambient Jacobian
//   J_a = J_t 4 P^T  (m x 4),  so that  J_a P = J_t,
// which is what Ceres multiplies by PlusJacobian (ambientFromTangent below).
#pragma once

#include <ceres/manifold.h>

#include <Eigen/Core>

#include "dq/exp_log.h"
#include "dq/quaternion.h"
#include "dq/spline/segment.h"

namespace dqpose::fusion {

/// Unit quaternion [x y z w] with right perturbation q exp(delta) (see the header comment).
class RightQuaternionManifold final : public ceres::Manifold {
 public:
  int AmbientSize() const override { return 4; }
  int TangentSize() const override { return 3; }

  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override {
    const Eigen::Quaterniond q = dq::quatFromXyzw(x[0], x[1], x[2], x[3]);
    const Eigen::Quaterniond e =
        dq::So3Group<double>::exp(Eigen::Vector3d(delta[0], delta[1], delta[2]));
    const Eigen::Quaterniond r = dq::So3Group<double>::compose(q, e);
    x_plus_delta[0] = r.x();
    x_plus_delta[1] = r.y();
    x_plus_delta[2] = r.z();
    x_plus_delta[3] = r.w();
    return true;
  }

  bool PlusJacobian(const double* x, double* jacobian) const override {
    Eigen::Map<Eigen::Matrix<double, 4, 3, Eigen::RowMajor>> P(jacobian);
    P = plusJacobian(x);
    return true;
  }

  bool Minus(const double* y, const double* x, double* y_minus_x) const override {
    const Eigen::Quaterniond qx = dq::quatFromXyzw(x[0], x[1], x[2], x[3]);
    const Eigen::Quaterniond qy = dq::quatFromXyzw(y[0], y[1], y[2], y[3]);
    const Eigen::Vector3d d = dq::quatLog(Eigen::Quaterniond(qx.conjugate() * qy));
    y_minus_x[0] = d[0];
    y_minus_x[1] = d[1];
    y_minus_x[2] = d[2];
    return true;
  }

  bool MinusJacobian(const double* x, double* jacobian) const override {
    Eigen::Map<Eigen::Matrix<double, 3, 4, Eigen::RowMajor>> M(jacobian);
    M = 4.0 * plusJacobian(x).transpose();
    return true;
  }

  /// P = d (q exp(delta)) / d delta at delta = 0, in [x y z w] coordinates.
  static Eigen::Matrix<double, 4, 3> plusJacobian(const double* q) {
    const double x = q[0], y = q[1], z = q[2], w = q[3];
    Eigen::Matrix<double, 4, 3> P;
    P << w, -z, y,  //
        z, w, -x,   //
        -y, x, w,   //
        -x, -y, -z;
    return 0.5 * P;
  }
};

/// Writes J_a = J_t 4 P^T (rows x 4, row-major, Ceres layout) for the tangent Jacobian J_t
/// (rows x 3) of the quaternion block q = [x y z w] (see the header comment).
template <int Rows>
inline void ambientFromTangent(const double* q, const Eigen::Matrix<double, Rows, 3>& J_t,
                               double* J_a) {
  const double x = q[0], y = q[1], z = q[2], w = q[3];
  // 4 P^T = 2 [ w I - [v]x , -v ]  (3 x 4)
  Eigen::Matrix<double, 3, 4> F;
  F << w, z, -y, -x,  //
      -z, w, x, -y,   //
      y, -x, w, -z;
  Eigen::Map<Eigen::Matrix<double, Rows, 4, Eigen::RowMajor>> out(J_a);
  out.noalias() = 2.0 * (J_t * F);
}

}  // namespace dqpose::fusion
