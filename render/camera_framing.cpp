#include "render/camera_framing.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

namespace dqpose::render {

Eigen::Quaterniond autoViewRotation(const std::vector<Eigen::Vector3d>& points) {
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& p : points) mean += p.head<2>();
  if (!points.empty()) mean /= static_cast<double>(points.size());
  Eigen::Matrix2d spread = Eigen::Matrix2d::Zero();
  for (const auto& p : points) {
    const Eigen::Vector2d d = p.head<2>() - mean;
    spread += d * d.transpose();
  }
  Eigen::Vector2d axis(1.0, 0.0);  // no spread: look along +y
  if (spread.trace() > 0) {
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(spread);
    axis = eig.eigenvectors().col(1);  // largest eigenvalue last
  }
  Eigen::Vector2d side(-axis.y(), axis.x());
  if (side.y() < 0 || (side.y() == 0 && side.x() < 0)) side = -side;
  constexpr double kElevation = 30.0 * 3.14159265358979323846 / 180.0;
  const Eigen::Vector3d forward(std::cos(kElevation) * side.x(), std::cos(kElevation) * side.y(),
                                -std::sin(kElevation));
  return lookAtRotation(Eigen::Vector3d::Zero(), forward, Eigen::Vector3d::UnitZ());
}

void placeToSeeAll(PinholeCamera& camera, const std::vector<Eigen::Vector3d>& points,
                   double margin) {
  Eigen::AlignedBox3d box;
  for (const auto& p : points) box.extend(p);
  if (box.isEmpty()) box.extend(Eigen::Vector3d::Zero());
  const Eigen::Vector3d centre = box.center();
  const Eigen::Matrix3d r = camera.world_R_camera.toRotationMatrix();
  // Slopes of the image's narrower half-sides around the principal point, 8 % to spare.
  const double tx = 0.92 * std::min(camera.cx, camera.width - camera.cx) / camera.fx;
  const double ty = 0.92 * std::min(camera.cy, camera.height - camera.cy) / camera.fy;
  // Point p (camera axes relative to the centre: x, y, z) is inside when
  // |x| + m <= tx (d + z - m), i.e. d >= (|x| + m) / tx - z + m; the same for y.
  double d = 2.0 * margin;
  for (const auto& p : points) {
    const Eigen::Vector3d c = r.transpose() * (p - centre);
    if (tx > 0) d = std::max(d, (std::abs(c.x()) + margin) / tx - c.z() + margin);
    if (ty > 0) d = std::max(d, (std::abs(c.y()) + margin) / ty - c.z() + margin);
  }
  camera.world_p_camera = centre - d * r.col(2);
}

Eigen::Vector3d followPosition(const PinholeCamera& camera, const Eigen::Vector3d& target,
                               double distance) {
  return target - distance * (camera.world_R_camera * Eigen::Vector3d::UnitZ());
}

}  // namespace dqpose::render
