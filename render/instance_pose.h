// Poses as Embree instances take them: a checked, normalized world_T_body, its 3x4 column-major
// matrix for rtcSetGeometryTransform, and the matrix that carries normals through it.
#pragma once

#include <Eigen/Core>
#include <array>

#include "render/timeline.h"

namespace dqpose::render {

/// `pose` with its rotation normalized; InputError "trajectory: the pose at t = T s is not
/// finite" when it is not finite, its quaternion is (near) zero or it lies beyond kMaxCoordinate.
Pose checkedPose(const Pose& pose, double t_s);

/// 3x4 column-major world_T_body for rtcSetGeometryTransform.
std::array<float, 12> columnMajor3x4(const Pose& pose);

/// Normals transform with the inverse transpose of the linear part (rigid: the rotation itself);
/// identity for a singular or non-finite matrix.
Eigen::Matrix3f normalMatrix(const Eigen::Matrix3f& linear);

/// normalMatrix of the linear part of a columnMajor3x4 matrix.
Eigen::Matrix3f normalMatrix(const std::array<float, 12>& column_major_3x4);

}  // namespace dqpose::render
