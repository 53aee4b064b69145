// The smoothness prior of the continuous-time fitter: lambda_p * integral |p''(t)|^2 dt for
// translation and lambda_R * integral |alpha(t)|^2 dt for rotation (alpha = body angular
// acceleration), one residual block per spline segment (uniform knots, spacing dt).
//
// Units and meaning: the prior is the white-noise-acceleration motion model (the continuous
// Kalman / Gaussian-process prior of Barfoot et al.): with acceleration a white-noise process
// of power spectral density q, -log p(trajectory) = 1/2 integral |a|^2 / q dt, so
// lambda = 1 / q, lambda_p in s^3 / m^2 and lambda_R in s^3 / rad^2, the integrals in m^2/s^3
// and rad^2/s^3; the whitened data residuals are dimensionless, so the sum is one coherent
// negative log posterior.
//
// Translation (exact, linear): on segment s with the K control points c (one coordinate),
//   integral_seg p''^2 dt = c^T G c,  G = integral_0^dt B''(t) B''(t)^T dt  (K x K, rank K-2)
// (the same G for every segment of a uniform knot vector). G = V D V^T; the residual is
//   r = sqrt(lambda_p) sqrt(D) V^T c  for the K-2 non-zero eigenvalues, per coordinate,
// so |r|^2 is exactly the integral (no quadrature error) and the Jacobian is constant.
// Rotation (nonlinear): Gauss-Legendre quadrature with n points per segment,
//   integral_seg |alpha|^2 dt ~= dt sum_q w_q |alpha(t_q)|^2,   r_q = sqrt(lambda_R w_q dt)
//   alpha(t_q),
// with the increments d_j computed once per segment; d alpha / d delta_i from the spline.
#pragma once

#include <ceres/cost_function.h>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <array>
#include <cassert>
#include <vector>

#include "dq/quaternion.h"
#include "dq/spline/basis.h"
#include "dq/spline/segment.h"
#include "fusion/fit/model/quaternion_manifold.h"
#include "fusion/fit/solver/jacobian_writer.h"

namespace dqpose::fusion {

/// Gauss-Legendre nodes on [0, 1] and weights summing to 1, n = 1 .. 5.
struct GaussLegendre {
  std::vector<double> nodes, weights;
  static GaussLegendre onUnitInterval(int n);
};

inline GaussLegendre GaussLegendre::onUnitInterval(int n) {
  // Nodes / weights on [-1, 1] (Abramowitz & Stegun 25.4.29).
  std::vector<double> x, w;
  switch (n) {
    case 1:
      x = {0.0};
      w = {2.0};
      break;
    case 2:
      x = {-0.5773502691896257645, 0.5773502691896257645};
      w = {1.0, 1.0};
      break;
    case 3:
      x = {-0.7745966692414833770, 0.0, 0.7745966692414833770};
      w = {0.5555555555555555556, 0.8888888888888888889, 0.5555555555555555556};
      break;
    case 4:
      x = {-0.8611363115940525752, -0.3399810435848562648, 0.3399810435848562648,
           0.8611363115940525752};
      w = {0.3478548451374538574, 0.6521451548625461426, 0.6521451548625461426,
           0.3478548451374538574};
      break;
    default:
      x = {-0.9061798459386639928, -0.5384693101056830910, 0.0, 0.5384693101056830910,
           0.9061798459386639928};
      w = {0.2369268850561890875, 0.4786286704993664680, 0.5688888888888888889,
           0.4786286704993664680, 0.2369268850561890875};
      break;
  }
  GaussLegendre g;
  for (std::size_t i = 0; i < x.size(); ++i) {
    g.nodes.push_back(0.5 * (x[i] + 1.0));
    g.weights.push_back(0.5 * w[i]);
  }
  return g;
}

/// Factor of the translation smoothness Gram matrix of one uniform segment: rows F
/// ((K-2) x K) with F^T F = G = integral_0^dt B'' B''^T dt.
template <int K>
Eigen::Matrix<double, K - 2, K> positionSmoothnessFactor(double dt) {
  static_assert(K >= 3, "the acceleration prior needs order >= 3");
  const GaussLegendre gl = GaussLegendre::onUnitInterval(std::min(5, K));  // exact: degree 2K-6
  Eigen::Matrix<double, K, K> G = Eigen::Matrix<double, K, K>::Zero();
  for (std::size_t q = 0; q < gl.nodes.size(); ++q) {
    const dq::CumulativeBasis<K> b = dq::uniformCumulativeBasis<K>(gl.nodes[q], 1.0 / dt, 2);
    const std::array<double, K> w = dq::basisFromCumulative<K>(b.d2);
    const Eigen::Map<const Eigen::Matrix<double, K, 1>> v(w.data());
    G += (gl.weights[q] * dt) * v * v.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, K, K>> es(G);
  Eigen::Matrix<double, K - 2, K> F;
  for (int m = 0; m < K - 2; ++m) {  // the K-2 largest eigenvalues (ascending order)
    const int idx = K - 1 - m;
    F.row(m) =
        std::sqrt(std::max(0.0, es.eigenvalues()[idx])) * es.eigenvectors().col(idx).transpose();
  }
  return F;
}

/// The translation smoothness kernel: r = sqrt_lambda F c per axis (row m*3 + axis), block i =
/// control point i [3], d r / d c_i = sqrt_lambda F(:, i) (x) I.
template <int K>
struct PositionSmoothnessKernel {
  static void evaluate(const Eigen::Matrix<double, K - 2, K>& F, double sqrt_lambda,
                       double const* const* params, double* residual, const JacobianWriter* out) {
    for (int m = 0; m < K - 2; ++m) {
      Eigen::Vector3d r = Eigen::Vector3d::Zero();
      for (int i = 0; i < K; ++i) r += F(m, i) * Eigen::Map<const Eigen::Vector3d>(params[i]);
      for (int a = 0; a < 3; ++a) residual[m * 3 + a] = sqrt_lambda * r[a];
    }
    if (out == nullptr) return;
    for (int i = 0; i < K; ++i) {
      if (!out->wants(i)) continue;
      Eigen::Matrix<double, 3 * (K - 2), 3> J = Eigen::Matrix<double, 3 * (K - 2), 3>::Zero();
      for (int m = 0; m < K - 2; ++m)
        for (int a = 0; a < 3; ++a) J(m * 3 + a, a) = sqrt_lambda * F(m, i);
      out->euclidean(i, J);
    }
  }

  /// integral |p''|^2 over the segment [m^2/s^3].
  static double integral(const Eigen::Matrix<double, K - 2, K>& F, double const* const* params) {
    double r[3 * (K - 2)];
    evaluate(F, 1.0, params, r, nullptr);
    double s = 0.0;
    for (double v : r) s += v * v;
    return s;
  }
};

/// Translation smoothness of one segment: residual 3 (K-2) (row m*3 + axis), parameters
/// K x [3]; r = sqrt(lambda_p) F c per axis. lambda_p read through a pointer.
template <int K>
class PositionSmoothnessCost final : public ceres::CostFunction {
 public:
  PositionSmoothnessCost(const Eigen::Matrix<double, K - 2, K>& factor, const double* sqrt_lambda)
      : F_(factor), sqrt_lambda_(sqrt_lambda) {
    set_num_residuals(3 * (K - 2));
    for (int i = 0; i < K; ++i) mutable_parameter_block_sizes()->push_back(3);
  }

  /// integral |p''|^2 over the segment [m^2/s^3].
  double integral(double const* const* params) const {
    return PositionSmoothnessKernel<K>::integral(F_, params);
  }

  bool Evaluate(double const* const* params, double* residuals, double** jacobians) const override {
    const std::array<int, K> strides = filled<K>(3);
    const JacobianWriter out(jacobians, strides.data(), 0, false);
    PositionSmoothnessKernel<K>::evaluate(F_, *sqrt_lambda_, params, residuals,
                                          jacobians ? &out : nullptr);
    return true;
  }

 private:
  Eigen::Matrix<double, K - 2, K> F_;
  const double* sqrt_lambda_;
};

/// Templated rotation smoothness residual (reference for the analytic cost).
template <int K>
struct RotationSmoothnessFunctor {
  std::vector<dq::CumulativeBasis<K>> bases;  // at the quadrature nodes
  std::vector<double> scales;                 // sqrt(w_q dt)
  double sqrt_lambda = 1.0;

  template <typename T>
  bool operator()(T const* const* params, T* residual) const {
    std::array<dq::Quaternion<T>, K> ctrl;
    for (int i = 0; i < K; ++i)
      ctrl[i] =
          dq::quatFromXyzw(params[i][0], params[i][1], params[i][2], params[i][3]).normalized();
    for (std::size_t q = 0; q < bases.size(); ++q) {
      const dq::So3Sample<T> s = dq::segmentEvaluate<dq::So3Group<T>, K>(ctrl, bases[q], 2);
      for (int a = 0; a < 3; ++a)
        residual[3 * q + a] = T(sqrt_lambda * scales[q]) * s.angular_acceleration[a];
    }
    return true;
  }
};

/// The rotation smoothness kernel: r_q = sqrt_lambda scale_q alpha(t_q) (rows 3q .. 3q+2) at
/// the quadrature nodes (bases, scales: up to 5), block i = control point i ([x y z w]).
template <int K>
struct RotationSmoothnessKernel {
  static void evaluate(const std::vector<dq::CumulativeBasis<K>>& bases,
                       const std::vector<double>& scales, double sqrt_lambda,
                       double const* const* params, double* residual, const JacobianWriter* out) {
    const auto ctrl = dq::controlPointsFromParameters<dq::So3Group<double>, K>(params);
    const auto d = dq::segmentIncrements<dq::So3Group<double>, K>(ctrl);
    for (std::size_t q = 0; q < bases.size(); ++q) {
      dq::So3Jacobians<K, double> J;
      const dq::So3Sample<double> s =
          dq::segmentEvaluate<dq::So3Group<double>, K>(ctrl[0], d, bases[q], 2, out ? &J : nullptr);
      const double c = sqrt_lambda * scales[q];
      for (int a = 0; a < 3; ++a) residual[3 * q + a] = c * s.angular_acceleration[a];
      if (out == nullptr) continue;
      for (int i = 0; i < K; ++i)
        if (out->wants(i))
          out->rotation<3>(i, params[i], Eigen::Matrix3d(c * J.angular_acceleration[i]),
                           3 * static_cast<int>(q));
    }
  }

  /// integral |alpha|^2 over the segment [rad^2/s^3] (quadrature).
  static double integral(const std::vector<dq::CumulativeBasis<K>>& bases,
                         const std::vector<double>& scales, double const* const* params) {
    const auto ctrl = dq::controlPointsFromParameters<dq::So3Group<double>, K>(params);
    const auto d = dq::segmentIncrements<dq::So3Group<double>, K>(ctrl);
    double s = 0.0;
    for (std::size_t q = 0; q < bases.size(); ++q) {
      const dq::So3Sample<double> smp =
          dq::segmentEvaluate<dq::So3Group<double>, K>(ctrl[0], d, bases[q], 2);
      s += scales[q] * scales[q] * smp.angular_acceleration.squaredNorm();
    }
    return s;
  }
};

/// Rotation smoothness of one segment by n-point Gauss-Legendre quadrature: residual 3n,
/// parameters K x [x y z w]. The bases / scales are shared by all segments of a uniform knot
/// vector (owned by the caller, must outlive the cost); sqrt(lambda_R) read through a pointer.
template <int K>
class RotationSmoothnessCost final : public ceres::CostFunction {
 public:
  RotationSmoothnessCost(const std::vector<dq::CumulativeBasis<K>>* bases,
                         const std::vector<double>* scales, const double* sqrt_lambda)
      : bases_(bases), scales_(scales), sqrt_lambda_(sqrt_lambda) {
    assert(bases->size() == scales->size() && bases->size() <= 5);
    set_num_residuals(3 * static_cast<int>(bases->size()));
    for (int i = 0; i < K; ++i) mutable_parameter_block_sizes()->push_back(4);
  }

  /// integral |alpha|^2 over the segment [rad^2/s^3] (quadrature).
  double integral(double const* const* params) const {
    return RotationSmoothnessKernel<K>::integral(*bases_, *scales_, params);
  }

  bool Evaluate(double const* const* params, double* residuals, double** jacobians) const override {
    const std::array<int, K> strides = filled<K>(4);
    const JacobianWriter out(jacobians, strides.data(), 0, false);
    RotationSmoothnessKernel<K>::evaluate(*bases_, *scales_, *sqrt_lambda_, params, residuals,
                                          jacobians ? &out : nullptr);
    return true;
  }

 private:
  const std::vector<dq::CumulativeBasis<K>>* bases_;
  const std::vector<double>* scales_;
  const double* sqrt_lambda_;
};

}  // namespace dqpose::fusion
