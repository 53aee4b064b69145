// The fixed-size Eigen types of dq, templated on the Scalar (the dual quaternion's own
// Vector8 and Matrix4 are in dq/dual_quaternion.h).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace dqpose::dq {

template <typename Scalar>
using Quaternion = Eigen::Quaternion<Scalar>;

/// Column vectors of N entries, and the sizes dq uses.
template <typename Scalar, int N>
using VectorN = Eigen::Matrix<Scalar, N, 1>;
template <typename Scalar>
using Vector3 = VectorN<Scalar, 3>;
template <typename Scalar>
using Vector4 = VectorN<Scalar, 4>;
template <typename Scalar>
using Vector6 = VectorN<Scalar, 6>;

/// N x N matrices, and the sizes dq uses.
template <typename Scalar, int N>
using MatrixN = Eigen::Matrix<Scalar, N, N>;
template <typename Scalar>
using Matrix3 = MatrixN<Scalar, 3>;
template <typename Scalar>
using Matrix6 = MatrixN<Scalar, 6>;

}  // namespace dqpose::dq
