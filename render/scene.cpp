#include "render/scene.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "render/curve_geometry.h"
#include "render/errors.h"

namespace dqpose::render {
namespace {

void checkPositions(const std::vector<Eigen::Vector3f>& positions, const std::string& source,
                    const char* what) {
  for (std::size_t i = 0; i < positions.size(); ++i) {
    const Eigen::Vector3f& p = positions[i];
    if (!p.allFinite() || p.cwiseAbs().maxCoeff() > kMaxCoordinate) {
      throw InputError(source + ": " + what + " " + std::to_string(i) +
                       " is not finite or too large");
    }
  }
}

}  // namespace

double bodyRadius(const BodyModel& body) {
  double r2 = 0.0;
  if (const auto* mesh = std::get_if<TriangleMesh>(&body)) {
    for (const auto& p : mesh->positions) r2 = std::max(r2, p.cast<double>().squaredNorm());
    return std::sqrt(r2);
  }
  const auto& points = std::get<PointBody>(body);
  for (const auto& p : points.cloud.positions) r2 = std::max(r2, p.cast<double>().squaredNorm());
  return std::sqrt(r2) + points.radius;
}

BodyScene::BodyScene(EmbreeDevice& device, BodyModel body) : scene_(newScene(device)) {
  radius_ = bodyRadius(body);
  if (auto* mesh = std::get_if<TriangleMesh>(&body)) {
    const std::string& src = mesh->source.empty() ? std::string("mesh") : mesh->source;
    if (mesh->triangles.empty() || mesh->positions.empty())
      throw InputError(src + ": the mesh has no triangles");
    checkPositions(mesh->positions, src, "vertex");
    for (const auto& p : mesh->positions) bounds_.extend(p);
    const std::size_t nv = mesh->positions.size();
    for (std::size_t f = 0; f < mesh->triangles.size(); ++f) {
      for (std::uint32_t i : mesh->triangles[f]) {
        if (i >= nv)
          throw InputError(src + ": triangle " + std::to_string(f) +
                           " has a vertex index out of range");
      }
    }
    if (mesh->normals.size() != nv)
      mesh->normals = computeVertexNormals(mesh->positions, mesh->triangles);
    for (auto& n : mesh->normals) {
      if (!n.allFinite()) n.setZero();
    }
    if (!mesh->colors.empty() && mesh->colors.size() != nv) mesh->colors.clear();

    EmbreeGeometry geometry = newGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(
        geometry.get(), RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), nv));
    auto* indices = static_cast<unsigned*>(
        rtcSetNewGeometryBuffer(geometry.get(), RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                3 * sizeof(unsigned), mesh->triangles.size()));
    if (!vertices || !indices) device.check("mesh buffers");
    if (!vertices || !indices) throw RenderError("embree: cannot allocate the mesh buffers");
    for (std::size_t i = 0; i < nv; ++i) {
      for (int k = 0; k < 3; ++k)
        vertices[3 * i + static_cast<std::size_t>(k)] = mesh->positions[i][k];
    }
    for (std::size_t f = 0; f < mesh->triangles.size(); ++f) {
      for (int k = 0; k < 3; ++k)
        indices[3 * f + static_cast<std::size_t>(k)] =
            mesh->triangles[f][static_cast<std::size_t>(k)];
    }
    rtcCommitGeometry(geometry.get());
    rtcAttachGeometry(scene_.get(), geometry.get());
    primitives_ = mesh->triangles.size();
    triangles_ = std::move(mesh->triangles);
    normals_ = std::move(mesh->normals);
    colors_ = std::move(mesh->colors);
  } else {
    auto& points = std::get<PointBody>(body);
    const std::string& src =
        points.cloud.source.empty() ? std::string("point cloud") : points.cloud.source;
    if (points.cloud.positions.empty()) throw InputError(src + ": the point cloud is empty");
    if (!(std::isfinite(points.radius) && points.radius > 0)) {
      throw InputError(src + ": point radius must be positive and finite");
    }
    checkPositions(points.cloud.positions, src, "point");
    for (const auto& p : points.cloud.positions) {
      bounds_.extend(p - Eigen::Vector3f::Constant(points.radius));
      bounds_.extend(p + Eigen::Vector3f::Constant(points.radius));
    }
    const std::size_t n = points.cloud.positions.size();
    if (!points.cloud.colors.empty() && points.cloud.colors.size() != n)
      points.cloud.colors.clear();
    points_ = true;
    std::vector<Eigen::Vector4f> spheres(n);
    for (std::size_t i = 0; i < n; ++i) spheres[i] << points.cloud.positions[i], points.radius;
    attachSpheres(device, scene_.get(), spheres);
    primitives_ = n;
    colors_ = std::move(points.cloud.colors);
  }
  rtcCommitScene(scene_.get());
  device.check("building the body");
}

Eigen::Vector3f BodyScene::colorAt(unsigned prim, float u, float v,
                                   const Eigen::Vector3f& fallback) const {
  Eigen::Vector3f c;
  if (points_) {
    c = colors_[prim];
  } else {
    const auto& t = triangles_[prim];
    const Eigen::Vector3f& c0 = colors_[t[0]];
    const Eigen::Vector3f& c1 = colors_[t[1]];
    const Eigen::Vector3f& c2 = colors_[t[2]];
    if (c0.x() < 0 || c1.x() < 0 || c2.x() < 0) return fallback;
    c = (1.0f - u - v) * c0 + u * c1 + v * c2;
  }
  return c.x() < 0 ? fallback : c;
}

}  // namespace dqpose::render
