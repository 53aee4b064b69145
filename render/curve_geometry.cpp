#include "render/curve_geometry.h"

#include <algorithm>
#include <cstring>

#include "render/errors.h"

namespace dqpose::render {

void CurveBuffers::addPolyline(std::span<const Eigen::Vector3d> points, float radius) {
  if (points.size() < 2) return;
  const auto first = static_cast<unsigned>(vertices.size());
  for (const Eigen::Vector3d& p : points) {
    vertices.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()),
                          static_cast<float>(p.z()), radius);
  }
  for (std::size_t i = 0; i + 1 < points.size(); ++i)
    segments.push_back(first + static_cast<unsigned>(i));
}

void CurveBuffers::addSegment(const Eigen::Vector3d& a, float ra, const Eigen::Vector3d& b,
                              float rb) {
  const auto first = static_cast<unsigned>(vertices.size());
  vertices.emplace_back(static_cast<float>(a.x()), static_cast<float>(a.y()),
                        static_cast<float>(a.z()), ra);
  vertices.emplace_back(static_cast<float>(b.x()), static_cast<float>(b.y()),
                        static_cast<float>(b.z()), rb);
  segments.push_back(first);
}

double medianStep(std::span<const Eigen::Vector3d> points) {
  if (points.size() < 2) return 0.0;
  std::vector<double> steps;
  steps.reserve(points.size() - 1);
  for (std::size_t i = 1; i < points.size(); ++i)
    steps.push_back((points[i] - points[i - 1]).norm());
  const auto mid = steps.begin() + static_cast<std::ptrdiff_t>(steps.size() / 2);
  std::nth_element(steps.begin(), mid, steps.end());
  return *mid;
}

unsigned attachCurves(EmbreeDevice& device, RTCScene scene, RTCGeometryType type,
                      const CurveBuffers& curves) {
  const std::size_t n = curves.vertices.size();
  EmbreeGeometry curve = newGeometry(device, type);
  auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(
      curve.get(), RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT4, 4 * sizeof(float), n));
  auto* indices = static_cast<unsigned*>(
      rtcSetNewGeometryBuffer(curve.get(), RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT,
                              sizeof(unsigned), curves.segments.size()));
  if (!vertices || !indices) device.check("curve buffers");
  if (!vertices || !indices) throw RenderError("embree: cannot allocate the curve buffers");
  std::memcpy(vertices, curves.vertices.data(), n * 4 * sizeof(float));
  std::memcpy(indices, curves.segments.data(), curves.segments.size() * sizeof(unsigned));
  rtcCommitGeometry(curve.get());
  const unsigned id = rtcAttachGeometry(scene, curve.get());
  device.check("attaching curves");
  return id;
}

unsigned attachSpheres(EmbreeDevice& device, RTCScene scene,
                       std::span<const Eigen::Vector4f> spheres) {
  EmbreeGeometry geometry = newGeometry(device, RTC_GEOMETRY_TYPE_SPHERE_POINT);
  auto* vertices = static_cast<float*>(
      rtcSetNewGeometryBuffer(geometry.get(), RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT4,
                              4 * sizeof(float), spheres.size()));
  if (!vertices) device.check("sphere buffer");
  if (!vertices) throw RenderError("embree: cannot allocate the sphere buffer");
  std::memcpy(vertices, spheres.data(), spheres.size() * 4 * sizeof(float));
  rtcCommitGeometry(geometry.get());
  const unsigned id = rtcAttachGeometry(scene, geometry.get());
  device.check("attaching spheres");
  return id;
}

}  // namespace dqpose::render
