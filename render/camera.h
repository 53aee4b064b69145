// Pinhole camera with OpenCV axes (x right, y down, z forward), DESIGN.md "Camera":
//   pixel (i, j) covers [i, i+1) x [j, j+1), its centre is (i + 0.5, j + 0.5);
//   image point (u, v) sees the camera-frame direction ((u - cx) / fx, (v - cy) / fy, 1);
//   a camera-frame point p_c projects to (fx p_c.x / p_c.z + cx, fy p_c.y / p_c.z + cy).
// The pose is world_T_camera: p_world = world_R_camera p_camera + world_p_camera.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>

namespace dqpose::render {

/// World-frame ray directions for many pixels in float: the direction through image point
/// (u, v) is du * u + dv * v + d0 (unnormalized), from `origin`.
struct CameraRayBasis {
  Eigen::Vector3f du, dv, d0, origin;

  Eigen::Vector3f direction(float u, float v) const { return du * u + dv * v + d0; }
};

/// Largest |x / z| and |y / z| of a pixel's camera-frame direction (89.99 deg off the axis).
inline constexpr double kMaxRaySlope = 1e4;

struct PinholeCamera {
  int width = 0;                          ///< pixels
  int height = 0;                         ///< pixels
  double fx = 0, fy = 0, cx = 0, cy = 0;  ///< pixels
  Eigen::Quaterniond world_R_camera = Eigen::Quaterniond::Identity();
  Eigen::Vector3d world_p_camera = Eigen::Vector3d::Zero();

  /// Unnormalized camera-frame direction through image point (u, v) (pixels): ((u-cx)/fx,
  /// (v-cy)/fy, 1).
  Eigen::Vector3d directionCamera(double u, double v) const {
    return {(u - cx) / fx, (v - cy) / fy, 1.0};
  }

  /// Unit world-frame direction through image point (u, v).
  Eigen::Vector3d directionWorld(double u, double v) const {
    return (world_R_camera * directionCamera(u, v)).normalized();
  }

  /// world_R_camera ((u - cx) / fx, (v - cy) / fy, 1) as du u + dv v + d0 (computed in double).
  CameraRayBasis rayBasis() const {
    const Eigen::Matrix3d r = world_R_camera.toRotationMatrix();
    CameraRayBasis b;
    b.du = (r.col(0) / fx).cast<float>();
    b.dv = (r.col(1) / fy).cast<float>();
    b.d0 = (r.col(2) - r.col(0) * (cx / fx) - r.col(1) * (cy / fy)).cast<float>();
    b.origin = world_p_camera.cast<float>();
    return b;
  }

  /// Image point of a world point, when it is in front of the camera (z_camera > 0).
  std::optional<Eigen::Vector2d> project(const Eigen::Vector3d& world_p) const;

  /// Throws InputError unless the size is 1..16384 per side, fx, fy > 0, everything is
  /// finite, the position within kMaxCoordinate of the origin and every pixel's direction
  /// within kMaxRaySlope of the axis (what Embree's float rays can take); renormalizes
  /// world_R_camera (refusing norms outside [0.9, 1.1]).
  void validate();
};

/// world_R_camera of a camera at `eye` looking at `target` with `up` pointing up in the image:
///   z = normalize(target - eye), x = normalize(z x up), y = z x x   (OpenCV: y points down).
/// Throws InputError when eye == target or up is parallel to the viewing direction.
Eigen::Quaterniond lookAtRotation(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
                                  const Eigen::Vector3d& up);

/// Sets fx = fy = (height / 2) / tan(fov_y / 2), cx = width / 2, cy = height / 2 from a vertical
/// field of view in degrees (0 < fov < 180, else InputError).
void setVerticalFieldOfView(PinholeCamera& camera, double fov_y_deg);

}  // namespace dqpose::render
