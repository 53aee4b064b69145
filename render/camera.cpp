#include "render/camera.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "fusion/io/text_scan.h"
#include "render/errors.h"
#include "render/mesh_loader.h"

namespace dqpose::render {

std::optional<Eigen::Vector2d> PinholeCamera::project(const Eigen::Vector3d& world_p) const {
  const Eigen::Vector3d p_c = world_R_camera.conjugate() * (world_p - world_p_camera);
  if (!(p_c.z() > 0)) return std::nullopt;
  return Eigen::Vector2d(fx * p_c.x() / p_c.z() + cx, fy * p_c.y() / p_c.z() + cy);
}

void PinholeCamera::validate() {
  constexpr int kMaxSide = 16384;
  if (width < 1 || height < 1 || width > kMaxSide || height > kMaxSide) {
    throw InputError("image size " + std::to_string(width) + "x" + std::to_string(height) +
                     " out of range (1..16384 per side)");
  }
  if (!(std::isfinite(fx) && std::isfinite(fy) && fx > 0 && fy > 0)) {
    throw InputError("intrinsics: fx and fy must be positive and finite");
  }
  if (!(std::isfinite(cx) && std::isfinite(cy)))
    throw InputError("intrinsics: cx and cy must be finite");
  if (!world_p_camera.allFinite()) throw InputError("camera: position is not finite");
  // Embree takes ray origins and directions below ~1.8e19 in float: keep the camera where the
  // scene may be (kMaxCoordinate) and every pixel's direction inside a ~90 deg half-angle cone
  // (|x/z|, |y/z| <= kMaxRaySlope) so that no float overflows.
  if (world_p_camera.cwiseAbs().maxCoeff() > kMaxCoordinate) {
    throw InputError("camera: position " +
                     fusion::text::messageNumber(world_p_camera.cwiseAbs().maxCoeff()) +
                     " m from the origin along an axis, more than 1e12 m");
  }
  const double slope_x = std::max(std::abs(0 - cx), std::abs(width - cx)) / fx;
  const double slope_y = std::max(std::abs(0 - cy), std::abs(height - cy)) / fy;
  if (!(slope_x <= kMaxRaySlope && slope_y <= kMaxRaySlope)) {
    throw InputError(
        "intrinsics: fx,fy,cx,cy give rays more than 89.99 deg off the optical axis "
        "(|u - cx| / fx and |v - cy| / fy must stay <= " +
        std::to_string(static_cast<int>(kMaxRaySlope)) + " over the image)");
  }
  const double norm = world_R_camera.norm();
  if (!std::isfinite(norm) || norm < 0.9 || norm > 1.1) {
    throw InputError("camera: quaternion norm " + std::to_string(norm) + " is not close to 1");
  }
  world_R_camera.normalize();
}

Eigen::Quaterniond lookAtRotation(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
                                  const Eigen::Vector3d& up) {
  if (!eye.allFinite() || !target.allFinite() || !up.allFinite())
    throw InputError("look-at: values must be finite");
  const Eigen::Vector3d forward = target - eye;
  if (!(forward.norm() > 0)) throw InputError("look-at: eye and target are the same point");
  const Eigen::Vector3d z = forward.normalized();
  const Eigen::Vector3d x_raw = z.cross(up);
  if (!(x_raw.norm() > 1e-9 * up.norm()) || !(up.norm() > 0)) {
    throw InputError("look-at: the up vector is zero or parallel to the viewing direction");
  }
  const Eigen::Vector3d x = x_raw.normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d world_R_camera;
  world_R_camera.col(0) = x;
  world_R_camera.col(1) = y;
  world_R_camera.col(2) = z;
  return Eigen::Quaterniond(world_R_camera).normalized();
}

void setVerticalFieldOfView(PinholeCamera& camera, double fov_y_deg) {
  if (!(std::isfinite(fov_y_deg) && fov_y_deg > 0 && fov_y_deg < 180)) {
    throw InputError("fov must be between 0 and 180 degrees");
  }
  constexpr double kPi = 3.14159265358979323846;
  const double f = 0.5 * camera.height / std::tan(0.5 * fov_y_deg * kPi / 180.0);
  camera.fx = camera.fy = f;
  camera.cx = 0.5 * camera.width;
  camera.cy = 0.5 * camera.height;
}

}  // namespace dqpose::render
