// Mesh and point-cloud loading: counts, generated normals, node transforms, colours, XYZ text,
// the point-spacing estimate behind the default radius.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <string>

#include "render/errors.h"
#include "render/mesh_loader.h"
#include "render/point_cloud.h"
#include "render_testing.h"

using namespace dqpose;

namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;

std::string base64(const std::string& bytes) {
  static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    const std::uint32_t b0 = static_cast<unsigned char>(bytes[i]);
    const std::uint32_t b1 = i + 1 < bytes.size() ? static_cast<unsigned char>(bytes[i + 1]) : 0;
    const std::uint32_t b2 = i + 2 < bytes.size() ? static_cast<unsigned char>(bytes[i + 2]) : 0;
    const std::uint32_t v = (b0 << 16) | (b1 << 8) | b2;
    out += k[(v >> 18) & 63];
    out += k[(v >> 12) & 63];
    out += i + 1 < bytes.size() ? k[(v >> 6) & 63] : '=';
    out += i + 2 < bytes.size() ? k[v & 63] : '=';
  }
  return out;
}

TEST(MeshLoader, SpotHasItsTrianglesAndUnitNormals) {
  const render::TriangleMesh m = render::loadMesh(test::spotPath());
  EXPECT_EQ(m.triangleCount(), 5856u);
  EXPECT_GE(m.vertexCount(), 2930u);  // UV seams may split vertices
  ASSERT_EQ(m.normals.size(), m.vertexCount());
  for (const auto& n : m.normals) ASSERT_NEAR(n.norm(), 1.0f, 1e-4f);
  Eigen::AlignedBox3f box;
  for (const auto& p : m.positions) box.extend(p);
  // Extent of the file's `v` lines (checked with awk).
  EXPECT_NEAR(box.min().x(), -0.471552f, 1e-6f);
  EXPECT_NEAR(box.max().y(), 0.953646f, 1e-6f);
  EXPECT_NEAR(box.max().z(), 1.049f, 1e-6f);
  EXPECT_TRUE(m.colors.empty());
}

TEST(MeshLoader, ObjWithoutNormalsGetsSmoothNormalsAndQuadsAreTriangulated) {
  test::ScratchDir dir;
  // A unit square (one quad) in z = 0 and a pyramid tip: smooth normals must point "up".
  const std::string path = dir.write("quad.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n");
  const render::TriangleMesh m = render::loadMesh(path);
  EXPECT_EQ(m.triangleCount(), 2u);
  ASSERT_EQ(m.normals.size(), m.vertexCount());
  for (const auto& n : m.normals) EXPECT_NEAR(std::abs(n.z()), 1.0f, 1e-6f);
}

TEST(MeshLoader, GltfNodeTransformsAreApplied) {
  // Triangle (0,0,0) (1,0,0) (0,1,0) in a child node scaled by 2 under a parent translated
  // by (1,2,3): expect (1,2,3) (3,2,3) (1,4,3).
  std::string buffer(44, '\0');
  const std::uint16_t idx[3] = {0, 1, 2};
  const float pos[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  std::memcpy(buffer.data(), idx, sizeof(idx));
  std::memcpy(buffer.data() + 8, pos, sizeof(pos));
  const std::string gltf =
      R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],)"
      R"("nodes":[{"translation":[1,2,3],"children":[1]},{"scale":[2,2,2],"mesh":0}],)"
      R"("meshes":[{"primitives":[{"attributes":{"POSITION":1},"indices":0}]}],)"
      R"("buffers":[{"uri":"data:application/octet-stream;base64,)" +
      base64(buffer) +
      R"(","byteLength":44}],)"
      R"("bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":6,"target":34963},)"
      R"({"buffer":0,"byteOffset":8,"byteLength":36,"target":34962}],)"
      R"("accessors":[{"bufferView":0,"componentType":5123,"count":3,"type":"SCALAR","max":[2],"min":[0]},)"
      R"({"bufferView":1,"componentType":5126,"count":3,"type":"VEC3","max":[1,1,0],"min":[0,0,0]}]})";
  test::ScratchDir dir;
  const render::TriangleMesh m = render::loadMesh(dir.write("tri.gltf", gltf));
  ASSERT_EQ(m.triangleCount(), 1u);
  ASSERT_EQ(m.vertexCount(), 3u);
  std::vector<Eigen::Vector3f> got;
  for (std::uint32_t i : m.triangles[0]) got.push_back(m.positions[i]);
  const std::vector<Eigen::Vector3f> want = {{1, 2, 3}, {3, 2, 3}, {1, 4, 3}};
  for (const auto& w : want) {
    bool found = false;
    for (const auto& g : got) found = found || (g - w).norm() < 1e-6f;
    EXPECT_TRUE(found) << w.transpose();
  }
  // The normal follows the transform: the triangle lies in z = 3, so n = +-z.
  for (const auto& n : m.normals) EXPECT_NEAR(std::abs(n.z()), 1.0f, 1e-6f);
}

TEST(MeshLoader, StanfordBunnyIfInstalled) {
  const std::string bunny = "/usr/share/glmark2/models/bunny.obj";
  if (!std::filesystem::exists(bunny)) GTEST_SKIP() << "glmark2-data not installed";
  const render::TriangleMesh m = render::loadMesh(bunny);
  EXPECT_EQ(m.triangleCount(), 69666u);
}

TEST(PointCloud, VertexOnlyPlyAndObjAreCloudsNotMeshes) {
  test::ScratchDir dir;
  std::string ply =
      "ply\nformat ascii 1.0\nelement vertex 5\nproperty float x\nproperty float y\nproperty float "
      "z\nend_header\n";
  for (int i = 0; i < 5; ++i) ply += std::to_string(0.5 * i) + " 1 2\n";
  const std::string obj = dir.write("v.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n");
  for (const std::string& path : {dir.write("v.ply", ply), obj}) {
    SCOPED_TRACE(path);
    const render::PointCloud cloud = render::loadPointCloud(path);
    EXPECT_EQ(cloud.size(), path == obj ? 3u : 5u);
    EXPECT_EQ(cloud.positions.back(),
              path == obj ? Eigen::Vector3f(0, 1, 0) : Eigen::Vector3f(2, 1, 2));
    try {
      render::loadMesh(path);
      ADD_FAILURE() << "a vertex-only file loaded as a mesh";
    } catch (const render::InputError& e) {
      EXPECT_THAT(e.what(), StartsWith(path + ": "));
      EXPECT_THAT(e.what(), HasSubstr("--points"));
    }
  }
}

TEST(PointCloud, PondPlyHasGarbageVerticesAndIsRefusedClearly) {
  // assimp-testmodels' pond.0.ply (70051 points) holds coordinates like -1.4e19: bad input. It is
  // truncated too, which the point-cloud loader checks first.
  const std::string pond = "/usr/share/assimp/models/PLY/pond.0.ply";
  if (!std::filesystem::exists(pond)) GTEST_SKIP() << "assimp-testmodels not installed";
  for (int as_mesh = 0; as_mesh < 2; ++as_mesh) {
    try {
      if (as_mesh) {
        render::loadMesh(pond);
      } else {
        render::loadPointCloud(pond);
      }
      ADD_FAILURE() << "pond.0.ply was accepted";
    } catch (const render::InputError& e) {
      if (as_mesh) {
        EXPECT_THAT(e.what(), StartsWith(pond + ": mesh 0 vertex "));
        EXPECT_THAT(e.what(), HasSubstr("too large"));
      } else {  // the file is also 69 bytes short of its 70051 rows of 31 bytes
        EXPECT_EQ(std::string(e.what()), pond +
                                             ": truncated PLY file: the header declares 2171581 "
                                             "bytes of rows, the file holds 2171512");
      }
    }
  }
}

TEST(PointCloud, PlyVertexColoursAreReadAndLinearized) {
  const std::string path = "/usr/share/assimp/models/PLY/points.ply";  // red/green/blue uchar
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "assimp-testmodels not installed";
  const render::PointCloud cloud = render::loadPointCloud(path);
  ASSERT_EQ(cloud.size(), 4u);
  ASSERT_EQ(cloud.colors.size(), 4u);
  // Row 2 is "255 0 255": linear 1, 0, 1.
  EXPECT_NEAR(cloud.colors[1].x(), 1.0f, 1e-6f);
  EXPECT_NEAR(cloud.colors[1].y(), 0.0f, 1e-6f);
  EXPECT_NEAR(cloud.colors[1].z(), 1.0f, 1e-6f);
}

TEST(PointCloud, TruncatedPlyIsRefused) {
  test::ScratchDir dir;
  const std::string header =
      "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
      "property float z\nend_header\n";
  const std::string whole = dir.write("whole.ply", header + "0 0 0\n1 0 0\n0 1 0\n0 0 1\n");
  EXPECT_EQ(render::loadPointCloud(whole).size(), 4u);
  const std::string cut = dir.write("cut.ply", header + "0 0 0\n1 0 0\n");
  EXPECT_THAT(
      [&] { render::loadPointCloud(cut); },
      ::testing::ThrowsMessage<render::InputError>(
          cut +
          ":10: truncated PLY file: the header (line 3) declares 4 vertex rows, the file holds 2"));
  const std::string short_row = dir.write("row.ply", header + "0 0 0\n1 0 0\n0 1\n0 0 1\n");
  EXPECT_THAT(
      [&] { render::loadPointCloud(short_row); },
      ::testing::ThrowsMessage<render::InputError>(
          short_row +
          ":10: vertex row 3 has 2 numbers, the header declares 3 properties (truncated row?)"));
  // Binary: 4 rows of 3 floats need 48 bytes after the header.
  const std::string bin_header =
      "ply\nformat binary_little_endian 1.0\nelement vertex 4\nproperty float x\n"
      "property float y\nproperty float z\nend_header\n";
  const std::string cut_bin = dir.write("cut_bin.ply", bin_header + std::string(30, '\0'));
  EXPECT_THAT([&] { render::loadPointCloud(cut_bin); },
              ::testing::ThrowsMessage<render::InputError>(
                  cut_bin +
                  ": truncated PLY file: the header declares 48 bytes of rows, the file holds 30"));
  EXPECT_EQ(render::loadPointCloud(dir.write("bin.ply", bin_header + std::string(48, '\0'))).size(),
            4u);
}

TEST(PointCloud, XyzTextWithCommentsSeparatorsAndCount) {
  test::ScratchDir dir;
  const std::string path = dir.write("c.pts",
                                     "3\n"
                                     "# a comment\n"
                                     "1 2 3 ignored extra columns\n"
                                     "\n"
                                     "4.5,5e-1;-6   // trailing comment\n"
                                     "\t+7\t8\t9\r\n");
  const render::PointCloud cloud = render::loadPointCloud(path);
  ASSERT_EQ(cloud.size(), 3u);
  EXPECT_EQ(cloud.positions[0], Eigen::Vector3f(1, 2, 3));
  EXPECT_EQ(cloud.positions[1], Eigen::Vector3f(4.5f, 0.5f, -6));
  EXPECT_EQ(cloud.positions[2], Eigen::Vector3f(7, 8, 9));
}

TEST(PointCloud, XyzErrorsNameFileAndLine) {
  test::ScratchDir dir;
  auto expectError = [&](const std::string& name, const std::string& text, const std::string& where,
                         const std::string& what) {
    const std::string path = dir.write(name, text);
    try {
      render::loadPointCloud(path);
      ADD_FAILURE() << name << " was accepted";
    } catch (const render::InputError& e) {
      EXPECT_THAT(e.what(), StartsWith(path + where)) << e.what();
      EXPECT_THAT(e.what(), HasSubstr(what)) << e.what();
    }
  };
  expectError("a.xyz", "0 0 0\n1 x 2\n", ":2: ", "not a number");
  expectError("b.xyz", "0 0 0\n1 nan 2\n", ":2: ", "not finite");
  expectError("c.xyz", "0 0 0\n1 2 inf\n", ":2: ", "not finite");
  expectError("d.xyz", "0 0\n", ":1: ", "at least 3");
  expectError("e.xyz", "1 1 1e30\n", ":1: ", "too large");
  expectError("f.xyz", "", ": ", "no points");
  expectError("g.xyz", "# only a comment\n\n", ": ", "no points");
}

TEST(PointCloud, SpacingOfARegularGrid) {
  render::PointCloud grid;
  for (int i = 0; i < 20; ++i) {
    for (int j = 0; j < 15; ++j) grid.positions.emplace_back(0.1f * i, 0.1f * j, 2.0f);
  }
  EXPECT_NEAR(render::estimatePointSpacing(grid), 0.1, 1e-6);
  EXPECT_NEAR(render::defaultPointRadius(grid), 0.05f, 1e-6f);
  // A 3D lattice, spacing 0.25, with duplicated points (ignored).
  render::PointCloud lattice;
  for (int i = 0; i < 8; ++i) {
    for (int j = 0; j < 8; ++j) {
      for (int k = 0; k < 8; ++k) {
        lattice.positions.emplace_back(0.25f * i, 0.25f * j, 0.25f * k);
        if ((i + j + k) % 5 == 0) lattice.positions.emplace_back(0.25f * i, 0.25f * j, 0.25f * k);
      }
    }
  }
  EXPECT_NEAR(render::estimatePointSpacing(lattice), 0.25, 1e-6);
}

TEST(PointCloud, DefaultRadiusWithoutSpacing) {
  render::PointCloud one;
  one.positions.emplace_back(1, 2, 3);
  EXPECT_EQ(render::estimatePointSpacing(one), 0.0);
  EXPECT_EQ(render::defaultPointRadius(one), 0.01f);
  render::PointCloud same = one;
  same.positions.emplace_back(1, 2, 3);
  EXPECT_EQ(render::estimatePointSpacing(same), 0.0);
  EXPECT_EQ(render::defaultPointRadius(same), 0.01f);
}

}  // namespace
