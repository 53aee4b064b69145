// Helpers for the render tests: analytic bodies (box, sphere), trajectories as samplers, a
// small camera, and a scratch folder.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "render/mesh_loader.h"
#include "render/renderer.h"
#include "render/scene.h"
#include "render/timeline.h"
#include "support/run_binary.h"
#include "support/test_paths.h"

namespace dqpose::test {

inline std::string dataDir() { return test::testDataDir(); }
inline std::string spotPath() { return dataDir() + "/meshes/spot.obj"; }

/// Axis-aligned box [-h, h] (12 triangles, outward winding), body frame.
inline render::TriangleMesh boxMesh(const Eigen::Vector3f& half) {
  render::TriangleMesh m;
  m.source = "box";
  for (int i = 0; i < 8; ++i) {
    m.positions.emplace_back((i & 1) ? half.x() : -half.x(), (i & 2) ? half.y() : -half.y(),
                             (i & 4) ? half.z() : -half.z());
  }
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    m.triangles.push_back({static_cast<std::uint32_t>(q[0]), static_cast<std::uint32_t>(q[1]),
                           static_cast<std::uint32_t>(q[2])});
    m.triangles.push_back({static_cast<std::uint32_t>(q[0]), static_cast<std::uint32_t>(q[2]),
                           static_cast<std::uint32_t>(q[3])});
  }
  m.normals = render::computeVertexNormals(m.positions, m.triangles);
  return m;
}

/// One sphere of radius r at `centre` (body frame).
inline render::PointBody sphereBody(float r,
                                    const Eigen::Vector3f& centre = Eigen::Vector3f::Zero()) {
  render::PointBody b;
  b.cloud.source = "sphere";
  b.cloud.positions.push_back(centre);
  b.radius = r;
  return b;
}

inline render::PoseSampler constantPose(const render::Pose& pose) {
  return [pose](double) { return pose; };
}

inline render::Pose makePose(const Eigen::Quaterniond& q, const Eigen::Vector3d& p) {
  render::Pose pose;
  pose.rotation = q;
  pose.position = p;
  return pose;
}

/// Body origin on a circle of radius `r` in the camera's x-y plane at depth z, turning about
/// the world z axis at `omega` rad/s, spinning about its own z axis at `spin` rad/s.
inline render::PoseSampler circlePath(double r, double z, double omega, double spin) {
  return [=](double t) {
    render::Pose pose;
    pose.position = Eigen::Vector3d(r * std::cos(omega * t), r * std::sin(omega * t), z);
    pose.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(spin * t, Eigen::Vector3d::UnitZ()));
    return pose;
  };
}

/// Camera at the world origin looking down +z (identity world_T_camera).
inline render::PinholeCamera camera(int w, int h, double f) {
  render::PinholeCamera c;
  c.width = w;
  c.height = h;
  c.fx = c.fy = f;
  c.cx = 0.5 * w;
  c.cy = 0.5 * h;
  return c;
}

inline render::Timeline timeline(double start, double end, double fps) {
  render::Timeline t;
  t.start_s = start;
  t.end_s = end;
  t.fps = fps;
  return t;
}

inline std::string readBytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

}  // namespace dqpose::test
