// Cumulative B-spline on a Lie group, for one segment: value, body-frame velocity and
// acceleration by the O(k) recurrences, and their Jacobians w.r.t. the k control points, for
// any group of dq/lie/ (So3Group: rotations; Se3Group: poses as unit dual quaternions, screw
// motion between control points).
//
// C. Sommer, V. Usenko, D. Schubert, N. Demmel, D. Cremers: "Efficient Derivative Computation
// for Cumulative B-Splines on Lie Groups", CVPR 2020 (arXiv:1911.08860): the O(k) recurrences for
// the body velocity / acceleration and the O(k) analytic Jacobians w.r.t. the control points
// (derived again below for right perturbations and the interface of dq/lie/).
//
// One segment of order K with control points X_0 .. X_{K-1} (the segment's own indexing; the
// spline's control points s .. s+K-1) and cumulative basis lambda_j(t) (dq/spline/basis.h):
//   d_j = log(X_{j-1}^-1 X_j),  A_j = exp(lambda_j d_j),  X(t) = X_0 A_1 A_2 ... A_{K-1}.
// Body-frame velocity w (X^-1 dX/dt = w^) and its derivative a = dw/dt, with w^(1) = a^(1) = 0:
//   w^(j+1) = Ad(A_j^-1) w^(j) + lambda'_j d_j
//   a^(j+1) = Ad(A_j^-1) a^(j) + lambda''_j d_j + lambda'_j [w^(j+1), d_j]
//   w = w^(K),  a = a^(K).
// SO3: Ad(A^-1) = R(A)^T, [x, y] = x cross y; w is the body angular velocity (dq/dt = 1/2 q (0,
// w)), world angular velocity is R w and world angular acceleration is R a. SE3: w = [v_body;
// omega_body] = (X^-1 dX/dt)^vee (dX/dt = 1/2 X (omega + eps v)); world-frame quantities of the
// body origin p = t(X): dp/dt = R v_body, d2p/dt2 = R (dv_body/dt + omega_body x v_body),
// omega_world = R omega_body, d omega_world / dt = R d omega_body / dt. Every factor of the SE3
// product is a screw motion, so translation and rotation are coupled (a control polygon on one
// screw gives motion along that screw), unlike the split R3 x SO3 spline.
//
// Jacobians (all O(K), one backward sweep). Perturbations:
//   control points on the RIGHT:  X_i <- X_i exp(delta_i), delta_i in R^dof;
//   the value on the RIGHT:       X(t) <- X(t) exp(eps)   (eps in the body frame);
//   velocity / acceleration: plain vector derivatives of w, a (body frame).
// Let Q_j = Ad(P_j^-1), P_j = A_{j+1} ... A_{K-1} (Q_{K-1} = I), Jr_j = lambda_j Jr(lambda_j d_j),
// u_j = Ad(A_j^-1) w^(j), v_j = Ad(A_j^-1) a^(j). Then, w.r.t. the increment d_j:
//   d eps / d d_j = Q_j Jr_j
//   d w   / d d_j = Q_j Gw_j,             Gw_j = ad(u_j) Jr_j + lambda'_j I
//   d a   / d d_j = X_j Gw_j + Q_j Ga_j,  Ga_j = ad(v_j) Jr_j + lambda''_j I + lambda'_j
//   ad(w^(j+1))
//                                                 - lambda'_j ad(d_j) Gw_j
// with X_{K-1} = 0, X_{j-1} = (X_j - lambda'_j Q_j ad(d_j)) Ad(A_j^-1), and d eps / d delta_0
// (direct) = Q_0. Chain to control points: d d_i / d delta_i = Jr^-1(d_i), d d_{i+1} / d delta_i =
// -Jl^-1(d_{i+1}). Time and basis are double; control points are Scalar (float, double,
// ceres::Jet).
#pragma once

#include <array>

#include "dq/dual_quaternion.h"
#include "dq/lie/se3.h"
#include "dq/lie/so3.h"
#include "dq/quaternion.h"
#include "dq/spline/basis.h"

namespace dqpose::dq {

/// Value and body-frame first / second time derivative of one segment, named per group (the
/// specializations below); always the three members value, velocity, acceleration in that order.
template <typename Group>
struct SegmentSample;

/// SO3: rotation, body angular velocity [rad/s] and body angular acceleration [rad/s^2].
/// Body frame: dq/dt = 1/2 q (0, angular_velocity); world frame = rotation * (body vector).
template <typename Scalar>
struct SegmentSample<So3Group<Scalar>> {
  Quaternion<Scalar> rotation;
  Vector3<Scalar> angular_velocity;      // body frame
  Vector3<Scalar> angular_acceleration;  // body frame, d/dt of angular_velocity
  /// World-frame angular velocity R w.
  Vector3<Scalar> angularVelocityWorld() const { return rotation * angular_velocity; }
  /// World-frame angular acceleration R a (= d/dt (R w), since R' w = R [w]x w = 0).
  Vector3<Scalar> angularAccelerationWorld() const { return rotation * angular_acceleration; }
};

/// SE3: pose world_T_body, body twist and body twist rate (see the file comment).
///   twist = [v_body; omega_body] = (X^-1 dX/dt)^vee  [m/s; rad/s],
///   twist_rate = d twist / dt  [m/s^2; rad/s^2]   (both BODY frame).
template <typename Scalar>
struct SegmentSample<Se3Group<Scalar>> {
  DualQuaternion<Scalar> pose;  // world_T_body
  Vector6<Scalar> twist;        // body frame [v; omega]
  Vector6<Scalar> twist_rate;   // body frame, d/dt of twist

  /// World-frame angular velocity R omega_body.
  Vector3<Scalar> angularVelocityWorld() const {
    return pose.transformVector(Vector3<Scalar>(twist.template tail<3>()));
  }
  /// World-frame angular acceleration R d omega_body/dt (= d/dt (R omega_body)).
  Vector3<Scalar> angularAccelerationWorld() const {
    return pose.transformVector(Vector3<Scalar>(twist_rate.template tail<3>()));
  }
  /// World-frame velocity of the body origin dp/dt = R v_body.
  Vector3<Scalar> linearVelocityWorld() const {
    return pose.transformVector(Vector3<Scalar>(twist.template head<3>()));
  }
  /// Acceleration of the body origin in body coordinates R^T d2p/dt2 = dv_body/dt + omega_body x
  /// v_body (what an accelerometer at the body origin reads, plus R^T g).
  Vector3<Scalar> linearAccelerationBody() const {
    const Vector3<Scalar> v = twist.template head<3>(), w = twist.template tail<3>();
    return Vector3<Scalar>(twist_rate.template head<3>()) + w.cross(v);
  }
  /// World-frame acceleration of the body origin d2p/dt2 = R (dv_body/dt + omega_body x v_body).
  Vector3<Scalar> linearAccelerationWorld() const {
    return pose.transformVector(linearAccelerationBody());
  }
  /// Spatial twist Ad(X) twist = [dp/dt - omega_w x p; omega_w] ((dX/dt) X^-1)^vee.
  Vector6<Scalar> spatialTwist() const { return pose.adjointTimes(twist); }
};

template <typename Scalar>
using So3Sample = SegmentSample<So3Group<Scalar>>;
template <typename Scalar>
using Se3Sample = SegmentSample<Se3Group<Scalar>>;

/// Jacobians of one segment's value / body velocity / body acceleration w.r.t. its K control
/// points, named per group (always three arrays value, velocity, acceleration in that order):
/// entry i = d output / d delta_i, i = 0 .. K-1 in segment order (spline control point s + i),
/// control points perturbed on the right (X_i <- X_i exp(delta_i)), the value on the right
/// (X(t) <- X(t) exp(eps), body-frame eps), velocity and acceleration body frame.
template <typename Group, int K>
struct SegmentJacobians;

/// SO3: rotation[i] = d eps / d delta_i, angular_velocity[i] = d w / d delta_i,
/// angular_acceleration[i] = d a / d delta_i (w, a body frame).
template <typename Scalar, int K>
struct SegmentJacobians<So3Group<Scalar>, K> {
  std::array<Matrix3<Scalar>, K> rotation;
  std::array<Matrix3<Scalar>, K> angular_velocity;
  std::array<Matrix3<Scalar>, K> angular_acceleration;
};

/// SE3: pose[i] = d eps / d delta_i ([v; w] order), twist[i], twist_rate[i] (body frame); each
/// 6x6 of the dual form [A B; 0 A] (rows [v; w], columns [dv; dw]).
template <typename Scalar, int K>
struct SegmentJacobians<Se3Group<Scalar>, K> {
  std::array<Matrix6<Scalar>, K> pose;
  std::array<Matrix6<Scalar>, K> twist;
  std::array<Matrix6<Scalar>, K> twist_rate;
};

template <int K, typename Scalar>
using So3Jacobians = SegmentJacobians<So3Group<Scalar>, K>;
template <int K, typename Scalar>
using Se3Jacobians = SegmentJacobians<Se3Group<Scalar>, K>;

/// Jacobians of one segment w.r.t. its first control point (direct term) and its increments:
/// value[j-1] = d eps / d d_j etc. for j = 1 .. K-1 (see the file comment).
template <typename Group, int K>
struct IncrementJacobians {
  typename Group::Matrix value_first;  // d eps / d delta_0, direct term only
  std::array<typename Group::Matrix, K - 1> value;
  std::array<typename Group::Matrix, K - 1> velocity;
  std::array<typename Group::Matrix, K - 1> acceleration;
};

namespace detail {

/// What the backward (Jacobian) sweep needs from the forward sweep.
template <typename Group, int K>
struct SegmentIntermediates {
  std::array<typename Group::Tangent, K - 1> phi;     // lambda_j d_j
  std::array<typename Group::Matrix, K - 1> adinv;    // Ad(A_j^-1)
  std::array<typename Group::Tangent, K - 1> u;       // Ad(A_j^-1) w^(j)
  std::array<typename Group::Tangent, K - 1> v;       // Ad(A_j^-1) a^(j)
  std::array<typename Group::Tangent, K - 1> w_next;  // w^(j+1)
};

/// Forward sweep: value, w, a; with kKeep the intermediates of the backward sweep too.
template <typename Group, int K, bool kKeep>
SegmentSample<Group> segmentForward(const typename Group::Element& x0,
                                    const std::array<typename Group::Tangent, K - 1>& d,
                                    const CumulativeBasis<K>& b, int derivatives,
                                    SegmentIntermediates<Group, K>* keep) {
  using Scalar = typename Group::Scalar;
  using Tangent = typename Group::Tangent;
  using Matrix = typename Group::Matrix;
  typename Group::Element value = x0;
  Tangent w = Tangent::Zero();
  Tangent a = Tangent::Zero();
  for (int j = 0; j < K - 1; ++j) {
    const Tangent phi = Scalar(b.value[j + 1]) * d[j];
    const typename Group::Element A = Group::exp(phi);
    value = Group::compose(value, A);
    if constexpr (kKeep) {
      keep->phi[j] = phi;
      keep->adinv[j] = Group::adjointInverse(A);
    }
    if (derivatives < 1) continue;
    if (j == 0) {  // w^(1) = a^(1) = 0
      w = Scalar(b.d1[1]) * d[0];
      if (derivatives >= 2) a = Scalar(b.d2[1]) * d[0];  // [w^(2), d_1] = 0
      if constexpr (kKeep) {
        keep->u[0].setZero();
        keep->v[0].setZero();
        keep->w_next[0] = w;
      }
      continue;
    }
    Matrix adinv;
    if constexpr (kKeep) {
      adinv = keep->adinv[j];
    } else {
      adinv = Group::adjointInverse(A);
    }
    const Tangent uj = Group::apply(adinv, w);
    w = uj + Scalar(b.d1[j + 1]) * d[j];
    if constexpr (kKeep) {
      keep->u[j] = uj;
      keep->w_next[j] = w;
    }
    if (derivatives >= 2) {
      const Tangent vj = Group::apply(adinv, a);
      a = vj + Scalar(b.d2[j + 1]) * d[j] + Scalar(b.d1[j + 1]) * Group::bracket(w, d[j]);
      if constexpr (kKeep) keep->v[j] = vj;
    }
  }
  return {value, w, a};
}

/// Backward sweep: the increment Jacobians of the requested outputs (file comment).
template <typename Group, int K>
void segmentBackward(const std::array<typename Group::Tangent, K - 1>& d,
                     const CumulativeBasis<K>& b, int derivatives,
                     const SegmentIntermediates<Group, K>& im, IncrementJacobians<Group, K>* jac) {
  using Scalar = typename Group::Scalar;
  using Matrix = typename Group::Matrix;
  Matrix Q = Matrix::Identity();
  Matrix X = Matrix::Zero();
  for (int j = K - 2; j >= 0; --j) {
    const Scalar lambda(b.value[j + 1]);
    const Scalar lambda_d(b.d1[j + 1]);
    const Scalar lambda_dd(b.d2[j + 1]);
    const Matrix Jr = lambda * Group::rightJacobian(im.phi[j]);
    jac->value[j] = Group::mul(Q, Jr);
    if (derivatives >= 1) {
      Matrix Gw = Group::mul(Group::ad(im.u[j]), Jr);
      Gw.diagonal().array() += lambda_d;
      jac->velocity[j] = Group::mul(Q, Gw);
      if (derivatives >= 2) {
        const Matrix ad_d = Group::ad(d[j]);
        Matrix Ga = Group::mul(Group::ad(im.v[j]), Jr) + lambda_d * Group::ad(im.w_next[j]) -
                    lambda_d * Group::mul(ad_d, Gw);
        Ga.diagonal().array() += lambda_dd;
        jac->acceleration[j] = Group::mul(X, Gw) + Group::mul(Q, Ga);
        X = Group::mul(Matrix(X - lambda_d * Group::mul(Q, ad_d)), im.adinv[j]);
      } else {
        jac->acceleration[j].setZero();
      }
    } else {
      jac->velocity[j].setZero();
      jac->acceleration[j].setZero();
    }
    Q = Group::mul(Q, im.adinv[j]);
  }
  jac->value_first = Q;
}

}  // namespace detail

/// Increments d_j = log(X_{j-1}^-1 X_j), j = 1 .. K-1 (d[j-1]); principal logs (|rotation| <= pi),
/// so X and -X alike.
template <typename Group, int K>
std::array<typename Group::Tangent, K - 1> segmentIncrements(
    const std::array<typename Group::Element, K>& ctrl) {
  std::array<typename Group::Tangent, K - 1> d;
  for (int j = 0; j < K - 1; ++j) d[j] = Group::log(Group::between(ctrl[j], ctrl[j + 1]));
  return d;
}

/// The K control points stored at K parameter blocks (Group::fromParameters: [x y z w] for SO3,
/// DualQuaternion::coeffs() order for SE3; Ceres parameter blocks).
template <typename Group, int K>
std::array<typename Group::Element, K> controlPointsFromParameters(
    const typename Group::Scalar* const* params) {
  std::array<typename Group::Element, K> ctrl;
  for (int i = 0; i < K; ++i) ctrl[i] = Group::fromParameters(params[i]);
  return ctrl;
}

/// One segment from X_0 and the increments (d[j-1] holds d_j, as segmentEvaluate), and by one
/// O(K) backward sweep the Jacobians of the requested outputs w.r.t. X_0 (direct term) and the
/// increments (what chainToControlPoints turns into control-point Jacobians).
template <typename Group, int K>
SegmentSample<Group> segmentIncrementJacobians(const typename Group::Element& first,
                                               const std::array<typename Group::Tangent, K - 1>& d,
                                               const CumulativeBasis<K>& b, int derivatives,
                                               IncrementJacobians<Group, K>* jac) {
  detail::SegmentIntermediates<Group, K> im;
  const SegmentSample<Group> out =
      detail::segmentForward<Group, K, true>(first, d, b, derivatives, &im);
  detail::segmentBackward<Group, K>(d, b, derivatives, im, jac);
  return out;
}

/// Chains increment Jacobians to control-point Jacobians (right perturbation of each control
/// point): J_i = D_i Jr^-1(d_i) - D_{i+1} Jl^-1(d_{i+1}) (+ the direct term for i = 0), where
/// D_j is the Jacobian w.r.t. d_j and terms with j outside 1 .. K-1 are absent.
template <typename Group, int K>
void chainToControlPoints(const std::array<typename Group::Tangent, K - 1>& d,
                          const IncrementJacobians<Group, K>& jd, int derivatives,
                          SegmentJacobians<Group, K>* jac) {
  using Matrix = typename Group::Matrix;
  auto& [value, velocity, acceleration] = *jac;
  for (int i = 0; i < K; ++i) {
    value[i].setZero();
    velocity[i].setZero();
    acceleration[i].setZero();
  }
  value[0] = jd.value_first;
  for (int j = 0; j < K - 1; ++j) {  // increment d_{j+1} between control points j and j+1
    Matrix jr_inv, jl_inv;
    Group::jacobianInverses(d[j], &jr_inv, &jl_inv);
    value[j + 1] += Group::mul(jd.value[j], jr_inv);
    value[j] -= Group::mul(jd.value[j], jl_inv);
    if (derivatives >= 1) {
      velocity[j + 1] += Group::mul(jd.velocity[j], jr_inv);
      velocity[j] -= Group::mul(jd.velocity[j], jl_inv);
    }
    if (derivatives >= 2) {
      acceleration[j + 1] += Group::mul(jd.acceleration[j], jr_inv);
      acceleration[j] -= Group::mul(jd.acceleration[j], jl_inv);
    }
  }
}

/// One segment from its first control point and the increments d_j = log(X_{j-1}^-1 X_j)
/// (d[j-1] holds d_j; what a spline that caches increments passes):
///   X(t) = X_0 prod_{j=1}^{K-1} exp(lambda_j(t) d_j),
/// with the body velocity (derivatives >= 1) and acceleration (derivatives >= 2); unrequested
/// outputs are zero. O(K) (Sommer et al. 2020). This overload never instantiates the Jacobian code.
template <typename Group, int K>
SegmentSample<Group> segmentEvaluate(const typename Group::Element& first,
                                     const std::array<typename Group::Tangent, K - 1>& d,
                                     const CumulativeBasis<K>& b, int derivatives = 2) {
  return detail::segmentForward<Group, K, false>(first, d, b, derivatives, nullptr);
}

/// Same, and if jac != nullptr the control-point Jacobians of the requested outputs
/// (unrequested ones zero); see SegmentJacobians for the conventions.
template <typename Group, int K>
SegmentSample<Group> segmentEvaluate(const typename Group::Element& first,
                                     const std::array<typename Group::Tangent, K - 1>& d,
                                     const CumulativeBasis<K>& b, int derivatives,
                                     SegmentJacobians<Group, K>* jac) {
  if (jac == nullptr) return segmentEvaluate<Group, K>(first, d, b, derivatives);
  IncrementJacobians<Group, K> jd;
  const SegmentSample<Group> out =
      segmentIncrementJacobians<Group, K>(first, d, b, derivatives, &jd);
  chainToControlPoints<Group, K>(d, jd, derivatives, jac);
  return out;
}

/// One segment from its K control points (any signs). Precondition: consecutive control points
/// less than pi apart in rotation (at exactly pi the increment's sign is arbitrary). The result
/// carries X_0's sign.
template <typename Group, int K>
SegmentSample<Group> segmentEvaluate(const std::array<typename Group::Element, K>& ctrl,
                                     const CumulativeBasis<K>& b, int derivatives = 2) {
  return segmentEvaluate<Group, K>(ctrl[0], segmentIncrements<Group, K>(ctrl), b, derivatives);
}

/// Same, with control-point Jacobians if jac != nullptr.
template <typename Group, int K>
SegmentSample<Group> segmentEvaluate(const std::array<typename Group::Element, K>& ctrl,
                                     const CumulativeBasis<K>& b, int derivatives,
                                     SegmentJacobians<Group, K>* jac) {
  return segmentEvaluate<Group, K>(ctrl[0], segmentIncrements<Group, K>(ctrl), b, derivatives, jac);
}

/// Same, with the control points as K parameter blocks (controlPointsFromParameters).
template <typename Group, int K>
SegmentSample<Group> segmentEvaluate(const typename Group::Scalar* const* params,
                                     const CumulativeBasis<K>& b, int derivatives = 2) {
  return segmentEvaluate<Group, K>(controlPointsFromParameters<Group, K>(params), b, derivatives);
}
template <typename Group, int K>
SegmentSample<Group> segmentEvaluate(const typename Group::Scalar* const* params,
                                     const CumulativeBasis<K>& b, int derivatives,
                                     SegmentJacobians<Group, K>* jac) {
  return segmentEvaluate<Group, K>(controlPointsFromParameters<Group, K>(params), b, derivatives,
                                   jac);
}

/// Converts an SO3 segment's body-frame Jacobians to world frame: with R = sample.rotation,
///   rotation[i]             <- R J_rot_i                      (value perturbed on the LEFT: R <-
///   exp(e) R) angular_velocity[i]     <- R (J_w_i - [w]x J_rot_i)       (d (R w) / d delta_i)
///   angular_acceleration[i] <- R (J_a_i - [a]x J_rot_i)       (d (R a) / d delta_i)
/// Control points stay perturbed on the right.
template <int K, typename Scalar>
So3Jacobians<K, Scalar> so3JacobiansToWorld(const So3Sample<Scalar>& sample,
                                            const So3Jacobians<K, Scalar>& body) {
  const Matrix3<Scalar> R = sample.rotation.toRotationMatrix();
  const Matrix3<Scalar> W = hat(sample.angular_velocity);
  const Matrix3<Scalar> A = hat(sample.angular_acceleration);
  So3Jacobians<K, Scalar> world;
  for (int i = 0; i < K; ++i) {
    world.rotation[i] = R * body.rotation[i];
    world.angular_velocity[i] = R * (body.angular_velocity[i] - W * body.rotation[i]);
    world.angular_acceleration[i] = R * (body.angular_acceleration[i] - A * body.rotation[i]);
  }
  return world;
}

}  // namespace dqpose::dq
