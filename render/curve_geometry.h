// Embree geometry for drawn lines and dots: polylines as linear curves (FLOAT4 x y z radius
// vertices, one UINT start index per segment) and sets of spheres (RTC_GEOMETRY_TYPE_SPHERE_POINT,
// FLOAT4 x y z radius). Shared by the trajectory overlay, the sphere view and point-cloud bodies.
#pragma once

#include <Eigen/Core>
#include <span>
#include <vector>

#include "render/embree_device.h"

namespace dqpose::render {

/// Vertices and segments of linear curves; segment s joins vertices segments[s] and segments[s]
/// + 1.
struct CurveBuffers {
  std::vector<Eigen::Vector4f> vertices;  ///< x, y, z, radius
  std::vector<unsigned> segments;

  /// Appends a polyline through `points` (at least 2; fewer add nothing) with one radius.
  void addPolyline(std::span<const Eigen::Vector3d> points, float radius);
  /// Appends one segment from a (radius ra) to b (radius rb): a cone for the arrowhead of a line.
  void addSegment(const Eigen::Vector3d& a, float ra, const Eigen::Vector3d& b, float rb);
  bool empty() const { return segments.empty(); }
};

/// Median distance between consecutive points (0 for fewer than two): how densely a polyline's
/// points, e.g. keyframes, lie (to leave out marks that would merge into one another).
double medianStep(std::span<const Eigen::Vector3d> points);

/// Attaches `curves` to `scene` as one geometry of `type` (a linear curve type, e.g.
/// RTC_GEOMETRY_TYPE_ROUND_LINEAR_CURVE) and commits the geometry (not the scene). Returns its
/// geometry id. Throws RenderError on Embree failures; precondition: !curves.empty().
unsigned attachCurves(EmbreeDevice& device, RTCScene scene, RTCGeometryType type,
                      const CurveBuffers& curves);

/// Attaches spheres (x, y, z, radius) as one RTC_GEOMETRY_TYPE_SPHERE_POINT geometry and commits
/// it; returns its geometry id. Throws RenderError on Embree failures; precondition: not empty.
unsigned attachSpheres(EmbreeDevice& device, RTCScene scene,
                       std::span<const Eigen::Vector4f> spheres);

}  // namespace dqpose::render
