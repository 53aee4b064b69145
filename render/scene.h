// The body as Embree geometry, built once in its own committed scene so that frames only move
// an instance of it (no BVH rebuild per frame): a triangle mesh, or a point cloud with one
// RTC_GEOMETRY_TYPE_SPHERE_POINT sphere per point.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <variant>
#include <vector>

#include "render/embree_device.h"
#include "render/mesh_loader.h"
#include "render/point_cloud.h"

namespace dqpose::render {

/// A point cloud drawn as spheres of one radius.
struct PointBody {
  PointCloud cloud;
  float radius = 0.0f;  ///< > 0
};

/// What moves along the trajectory.
using BodyModel = std::variant<TriangleMesh, PointBody>;

/// Radius of the smallest origin-centred sphere holding the body (plus the point radius).
double bodyRadius(const BodyModel& body);

class BodyScene {
 public:
  /// Validates the body (non-empty, finite, indices in range, radius > 0 and finite: InputError)
  /// and builds its committed Embree scene (RenderError on Embree failures).
  BodyScene(EmbreeDevice& device, BodyModel body);

  RTCScene scene() const { return scene_.get(); }
  bool isPoints() const { return points_; }
  double radius() const { return radius_; }
  /// Axis-aligned box of the body in its own frame (points grown by their radius).
  const Eigen::AlignedBox3f& bounds() const { return bounds_; }
  std::size_t primitiveCount() const { return primitives_; }

  /// Body-frame smooth normal at barycentric (u, v) of triangle `prim` (Embree's convention:
  /// p = (1-u-v) p0 + u p1 + v p2), unnormalized; zero for points or unusable normals.
  Eigen::Vector3f smoothNormal(unsigned prim, float u, float v) const {
    if (points_) return Eigen::Vector3f::Zero();
    const auto& t = triangles_[prim];
    return (1.0f - u - v) * normals_[t[0]] + u * normals_[t[1]] + v * normals_[t[2]];
  }

  /// Albedo (linear) at a hit: vertex / point colours when the model has them, else `fallback`.
  Eigen::Vector3f albedo(unsigned prim, float u, float v, const Eigen::Vector3f& fallback) const {
    return colors_.empty() ? fallback : colorAt(prim, u, v, fallback);
  }

 private:
  Eigen::Vector3f colorAt(unsigned prim, float u, float v, const Eigen::Vector3f& fallback) const;

  EmbreeScene scene_;
  bool points_ = false;
  double radius_ = 0.0;
  Eigen::AlignedBox3f bounds_;
  std::size_t primitives_ = 0;
  std::vector<std::array<std::uint32_t, 3>> triangles_;
  std::vector<Eigen::Vector3f> normals_;
  std::vector<Eigen::Vector3f> colors_;  ///< per vertex (mesh) or per point; empty: none
};

}  // namespace dqpose::render
