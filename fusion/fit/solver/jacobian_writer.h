// Where the analytic residual kernels of the fitter write their Jacobian blocks.
//
// Ceres' layout: for parameter block k of a residual block, a row-major array of
// (residual rows) x (block size). A kernel computes the rows of ONE measurement (e.g. the 3 rows
// of a gyro sample) and writes, per parameter block it uses, a rows x n block at its row offset
// of the whole residual block (several measurements of one spline segment share one residual
// block, fusion/fit/model/fit_split_fitter.h). Rotation control points ([x y z w],
// RightQuaternionManifold) are written either in AMBIENT coordinates (Ceres' Evaluate: J_a = J_t 4
// P^T, so that Ceres' J_a PlusJacobian = J_t, quaternion_manifold.h) or in TANGENT coordinates (the
// banded solver's TangentJacobianCost::EvaluateTangent: J_t itself); the kernels always compute
// J_t.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>

#include "fusion/fit/model/quaternion_manifold.h"

namespace dqpose::fusion {

/// N copies of v (strides of N equal blocks).
template <int N>
constexpr std::array<int, N> filled(int v) {
  std::array<int, N> a{};
  a.fill(v);
  return a;
}

class JacobianWriter {
 public:
  /// jacobians[k]: the array of the kernel's block k (null: not wanted), strides[k] its row
  /// length (the block's ambient size, or 3 for a rotation block in tangent mode); row: the
  /// kernel's first row in those arrays.
  JacobianWriter(double* const* jacobians, const int* strides, int row, bool tangent)
      : jac_(jacobians), strides_(strides), row_(row), tangent_(tangent) {}

  bool wants(int k) const { return jac_[k] != nullptr; }
  bool tangent() const { return tangent_; }

  /// Rotation block k (quaternion q = [x y z w]) from its tangent Jacobian (R x 3), at `row`
  /// rows below the kernel's first row.
  template <int R>
  void rotation(int k, const double* q, const Eigen::Matrix<double, R, 3>& J_t, int row = 0) const {
    double* out = jac_[k];
    if (out == nullptr) return;
    out += static_cast<std::ptrdiff_t>(row_ + row) * strides_[k];
    if (tangent_) {
      Eigen::Map<Eigen::Matrix<double, R, 3, Eigen::RowMajor>, 0, Eigen::OuterStride<>> m(
          out, R, 3, Eigen::OuterStride<>(strides_[k]));
      m = J_t;
    } else {
      double tmp[R * 4];
      ambientFromTangent<R>(q, J_t, tmp);
      for (int r = 0; r < R; ++r)
        for (int c = 0; c < 4; ++c)
          out[static_cast<std::ptrdiff_t>(r) * strides_[k] + c] = tmp[r * 4 + c];
    }
  }

  /// Euclidean block k (R x C, C = the block's size), at `row` rows below the first row.
  template <typename Derived>
  void euclidean(int k, const Eigen::MatrixBase<Derived>& J, int row = 0) const {
    double* out = jac_[k];
    if (out == nullptr) return;
    out += static_cast<std::ptrdiff_t>(row_ + row) * strides_[k];
    for (int r = 0; r < J.rows(); ++r)
      for (int c = 0; c < J.cols(); ++c)
        out[static_cast<std::ptrdiff_t>(r) * strides_[k] + c] = J(r, c);
  }

  /// Euclidean 3-vector block k: s I (3 x 3).
  void scaledIdentity(int k, double s) const {
    double* out = jac_[k];
    if (out == nullptr) return;
    out += static_cast<std::ptrdiff_t>(row_) * strides_[k];
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c)
        out[static_cast<std::ptrdiff_t>(r) * strides_[k] + c] = r == c ? s : 0.0;
  }

 private:
  double* const* jac_;
  const int* strides_;
  int row_;
  bool tangent_;
};

}  // namespace dqpose::fusion
