// Small-matrix kernels of the Lie-group code: 3x3 products written out (GCC often leaves
// Eigen's small products out of line inside large functions), the SO3 matrix functions
// I + a [v]x + b [v]x^2 entry-wise, and products of 6x6 matrices of the "dual" block form
// [A B; 0 A] that every SE3 Jacobian of the spline recurrences has.
#pragma once

#include "dq/matrix_types.h"

namespace dqpose::dq::detail {

/// a b for 3x3 matrices, written out and always inlined.
template <typename Scalar>
EIGEN_ALWAYS_INLINE Matrix3<Scalar> mul3(const Matrix3<Scalar>& a, const Matrix3<Scalar>& b) {
  Matrix3<Scalar> c;
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 3; ++i) c(i, j) = a(i, 0) * b(0, j) + a(i, 1) * b(1, j) + a(i, 2) * b(2, j);
  return c;
}

/// m v for a 3x3 matrix, written out.
template <typename Scalar>
EIGEN_ALWAYS_INLINE Vector3<Scalar> apply3(const Matrix3<Scalar>& m, const Vector3<Scalar>& v) {
  return Vector3<Scalar>(m(0, 0) * v[0] + m(0, 1) * v[1] + m(0, 2) * v[2],
                         m(1, 0) * v[0] + m(1, 1) * v[1] + m(1, 2) * v[2],
                         m(2, 0) * v[0] + m(2, 1) * v[1] + m(2, 2) * v[2]);
}

/// I + a [v]x + b [v]x^2 for |v|^2 = t2, entry-wise with [v]x^2 = v v^T - t2 I.
template <typename Scalar>
Matrix3<Scalar> so3Matrix(const Scalar& a, const Scalar& b, const Vector3<Scalar>& v,
                          const Scalar& t2) {
  const Scalar diag = Scalar(1) - b * t2;
  const Scalar bxy = b * v[0] * v[1], bxz = b * v[0] * v[2], byz = b * v[1] * v[2];
  const Scalar ax = a * v[0], ay = a * v[1], az = a * v[2];
  Matrix3<Scalar> m;
  m << diag + b * v[0] * v[0], bxy - az, bxz + ay,  //
      bxy + az, diag + b * v[1] * v[1], byz - ax,   //
      bxz - ay, byz + ax, diag + b * v[2] * v[2];
  return m;
}

/// a b for dual-form matrices: [A1 A2, A1 B2 + B1 A2; 0, A1 A2], written out (reads the top
/// blocks only, returns the dual form).
template <typename Scalar>
EIGEN_ALWAYS_INLINE Matrix6<Scalar> mulDualForm(const Matrix6<Scalar>& a,
                                                const Matrix6<Scalar>& b) {
  Matrix6<Scalar> c;
  for (int j = 0; j < 3; ++j) {
    for (int i = 0; i < 3; ++i) {
      const Scalar aa = a(i, 0) * b(0, j) + a(i, 1) * b(1, j) + a(i, 2) * b(2, j);
      c(i, j) = aa;
      c(i + 3, j + 3) = aa;
      c(i + 3, j) = Scalar(0);
      c(i, j + 3) = a(i, 0) * b(0, j + 3) + a(i, 1) * b(1, j + 3) + a(i, 2) * b(2, j + 3) +
                    a(i, 3) * b(0, j) + a(i, 4) * b(1, j) + a(i, 5) * b(2, j);
    }
  }
  return c;
}

/// m x for a dual-form m = [A B; 0 A]: [A x_v + B x_w; A x_w], written out.
template <typename Scalar>
EIGEN_ALWAYS_INLINE Vector6<Scalar> applyDualForm(const Matrix6<Scalar>& m,
                                                  const Vector6<Scalar>& x) {
  Vector6<Scalar> out;
  for (int i = 0; i < 3; ++i) {
    out[i] = m(i, 0) * x[0] + m(i, 1) * x[1] + m(i, 2) * x[2] + m(i, 3) * x[3] + m(i, 4) * x[4] +
             m(i, 5) * x[5];
    out[i + 3] = m(i, 0) * x[3] + m(i, 1) * x[4] + m(i, 2) * x[5];
  }
  return out;
}

/// m = [d 0; 0 d] in the diagonal and lower-left blocks (the upper-right one untouched).
template <typename Scalar>
void setDualFormDiagonal(Matrix6<Scalar>& m, const Matrix3<Scalar>& d) {
  for (int j = 0; j < 3; ++j) {
    for (int i = 0; i < 3; ++i) {
      m(i, j) = m(i + 3, j + 3) = d(i, j);
      m(i + 3, j) = Scalar(0);
    }
  }
}

}  // namespace dqpose::dq::detail
