#include "render/instance_pose.h"

#include <cmath>
#include <string>

#include "render/errors.h"
#include "render/mesh_loader.h"

namespace dqpose::render {

Pose checkedPose(const Pose& pose, double t_s) {
  const double norm = pose.rotation.norm();
  if (!std::isfinite(norm) || norm < 1e-6 || !pose.position.allFinite() ||
      pose.position.cwiseAbs().maxCoeff() > kMaxCoordinate) {
    throw InputError("trajectory: the pose at t = " + std::to_string(t_s) + " s is not finite");
  }
  Pose out = pose;
  out.rotation.normalize();
  return out;
}

std::array<float, 12> columnMajor3x4(const Pose& pose) {
  const Eigen::Matrix3d r = pose.rotation.toRotationMatrix();
  std::array<float, 12> m{};
  for (int c = 0; c < 3; ++c) {
    for (int row = 0; row < 3; ++row)
      m[static_cast<std::size_t>(3 * c + row)] = static_cast<float>(r(row, c));
  }
  for (int row = 0; row < 3; ++row)
    m[static_cast<std::size_t>(9 + row)] = static_cast<float>(pose.position[row]);
  return m;
}

Eigen::Matrix3f normalMatrix(const Eigen::Matrix3f& linear) {
  const float det = linear.determinant();
  if (!(std::abs(det) > 1e-30f) || !std::isfinite(det)) return Eigen::Matrix3f::Identity();
  return linear.inverse().transpose();
}

Eigen::Matrix3f normalMatrix(const std::array<float, 12>& column_major_3x4) {
  return normalMatrix(
      Eigen::Map<const Eigen::Matrix<float, 3, 4>>(column_major_3x4.data()).leftCols<3>());
}

}  // namespace dqpose::render
