// Triangle meshes through assimp (OBJ, PLY, STL, glTF2/GLB, FBX, Collada and whatever else
// assimp 5.2 reads), in the model file's own coordinates: scene-graph node transforms are
// applied by us, no axis or unit conversion. Smooth vertex normals are generated when the file
// has none.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "render/point_cloud.h"

namespace dqpose::render {

/// Indexed triangle mesh in the body frame.
struct TriangleMesh {
  std::string source;                      ///< file it was read from (for messages)
  std::vector<Eigen::Vector3f> positions;  ///< vertices, body frame
  std::vector<Eigen::Vector3f> normals;    ///< one per vertex, unit length, or zero when unusable
  std::vector<Eigen::Vector3f> colors;     ///< empty, or one linear RGB per vertex (red < 0: none)
  std::vector<std::array<std::uint32_t, 3>> triangles;

  std::size_t vertexCount() const { return positions.size(); }
  std::size_t triangleCount() const { return triangles.size(); }
};

/// Largest coordinate magnitude accepted in a model or point file (beyond it Embree's float
/// arithmetic overflows).
inline constexpr double kMaxCoordinate = 1e12;

/// Loads a triangle mesh. Points and lines in the file are ignored; polygons are triangulated.
/// Throws InputError "FILE: ..." on a missing, empty, corrupt or unsupported file, a file with
/// no triangles (a point cloud: use loadPointCloud), non-finite or huge vertices, or indices
/// out of range.
TriangleMesh loadMesh(const std::string& path);

/// Every vertex of a model file (assimp), node transforms applied, with vertex colours when
/// present; faces ignored. Used by loadPointCloud for non-text files. Throws InputError.
PointCloud loadModelVertices(const std::string& path);

/// Smooth per-vertex normals: area-weighted sums of the face normals, normalized (zero for
/// vertices of degenerate faces only).
std::vector<Eigen::Vector3f> computeVertexNormals(
    const std::vector<Eigen::Vector3f>& positions,
    const std::vector<std::array<std::uint32_t, 3>>& triangles);

}  // namespace dqpose::render
