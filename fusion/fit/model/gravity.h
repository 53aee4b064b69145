// Gravity in the world frame with two degrees of freedom (direction), fixed magnitude.
//
//   g_W(d) = R_ref exp([d_0, d_1, 0]) (0, 0, -G)        d in R^2, G = --gravity [m/s^2]
// R_ref is a fixed rotation with R_ref (0, 0, -1) = the initial direction, so d starts at 0 and
// stays small; between solver rounds the fitter folds d into R_ref (recenter()), so the
// chart never degenerates (exp([d, 0]) covers every direction within |d| < pi of the start).
// Jacobian:  d g_W / d d = -R_ref R(phi) [v]x Jr(phi) [:, 0:2],  phi = (d_0, d_1, 0),
// v = (0, 0, -G)  (exp(phi + e) ~= exp(phi) exp(Jr(phi) e)).
// Initial direction: the accelerometer reads specific force f = R_WI^T (p'' - g), so
// R_WI f averaged over a log (mean p'' ~ 0 over any span with bounded velocity) is ~ -g:
// g_dir = -normalize(sum_k R_WI(t_k) f_k)  (gravityDirectionFromSpecificForce).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "dq/exp_log.h"
#include "dq/quaternion.h"
#include "dq/spline/segment.h"

namespace dqpose::fusion {

/// The 2-DoF gravity model (see the header comment).
struct GravityModel {
  Eigen::Quaterniond world_R_ref = Eigen::Quaterniond::Identity();
  double magnitude = 9.81;

  /// A model whose d = 0 points along `direction` (any non-zero vector).
  static GravityModel fromDirection(const Eigen::Vector3d& direction, double magnitude) {
    GravityModel m;
    m.world_R_ref =
        Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d(0, 0, -1), direction.normalized());
    m.magnitude = magnitude;
    return m;
  }

  /// g_W(d), any scalar type (Jets for automatic differentiation).
  template <typename T>
  dq::Vector3<T> gravity(const T* d) const {
    const dq::Vector3<T> phi(d[0], d[1], T(0));
    const dq::Quaternion<T> e = dq::So3Group<T>::exp(phi);
    const dq::Vector3<T> v(T(0), T(0), T(-magnitude));
    return dq::quatCast<T>(world_R_ref) * (e * v);
  }

  /// g_W(d) and, if J != nullptr, d g_W / d d (3 x 2).
  Eigen::Vector3d gravity(const double* d, Eigen::Matrix<double, 3, 2>* J) const {
    const Eigen::Vector3d phi(d[0], d[1], 0.0);
    const Eigen::Matrix3d R =
        world_R_ref.toRotationMatrix() * dq::So3Group<double>::exp(phi).toRotationMatrix();
    const Eigen::Vector3d v(0.0, 0.0, -magnitude);
    if (J != nullptr) {
      const Eigen::Matrix3d full = -R * dq::hat(v) * dq::rightJacobian(phi);
      *J = full.leftCols<2>();
    }
    return R * v;
  }

  /// Unit direction of g_W(d).
  Eigen::Vector3d direction(const double* d) const { return gravity(d, nullptr).normalized(); }

  /// Folds d into world_R_ref and sets d to 0 (same gravity vector).
  void recenter(double* d) {
    world_R_ref =
        (world_R_ref * dq::So3Group<double>::exp(Eigen::Vector3d(d[0], d[1], 0.0))).normalized();
    d[0] = 0.0;
    d[1] = 0.0;
  }
};

}  // namespace dqpose::fusion
