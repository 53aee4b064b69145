#include "render/mesh_loader.h"

#include <assimp/config.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <assimp/Importer.hpp>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "fusion/io/text_scan.h"
#include "render/color.h"
#include "render/errors.h"

namespace dqpose::render {
namespace {

/// Throws InputError unless `path` names a readable regular file.
void requireRegularFile(const std::string& path) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(status)) throw InputError(path + ": no such file");
  if (std::filesystem::is_directory(status))
    throw InputError(path + ": is a directory, not a file");
  if (!std::filesystem::is_regular_file(status)) throw InputError(path + ": not a regular file");
  if (std::filesystem::file_size(path, ec) == 0 && !ec) throw InputError(path + ": file is empty");
}

/// assimp 5.2's OFF reader crashes (SIGSEGV, found by fuzz_mesh) on a body that does not match
/// its header, e.g. a face line ":" or a file that ends early. So an OFF file must be exactly
/// what the format says before assimp sees it: the keyword, the counts "V F [E]", V vertex lines
/// of at least three finite numbers, then F face lines "n i_1 .. i_n" with n >= 3 and every
/// index in [0, V) (more fields after the indices, a colour, are allowed). Blank lines are
/// skipped; '#' comments only before the counts (assimp takes a later one for a face line).
/// Called after the counts were checked against the file size.
void checkOffBody(const std::string& path) {
  namespace text = fusion::text;
  const text::FileBuffer file = text::readFile(path);
  text::LineReader lines(file.view());
  std::string_view line;
  auto fail = [&](const std::string& what) {
    throw InputError(path, lines.number(), what + " (corrupt OFF file?)");
  };
  bool in_body = false;  // comments are fine in the header only: assimp reads them as data later
  auto nextData = [&](std::string_view& data) {
    while (lines.next(line)) {
      data = text::dataPart(line);
      if (!data.empty()) return true;
      if (in_body && !text::trim(line).empty())
        fail("a '#' comment inside the vertex or face list");
    }
    return false;
  };
  constexpr std::size_t kMaxFields = 64;
  std::string_view fields[kMaxFields];
  std::string_view data;
  // The keyword line; the counts may follow on it ("OFF 8 6 0") or come on the next data line.
  if (!nextData(data)) fail("no OFF keyword");
  std::size_t n = text::splitBlanks(data, fields, kMaxFields);
  std::size_t first = 1;
  if (n == 1) {
    if (!nextData(data)) fail("no vertex and face counts after the OFF keyword");
    n = text::splitBlanks(data, fields, kMaxFields);
    first = 0;
  }
  std::int64_t counts[2] = {0, 0};
  if (n < first + 2) fail("expected the counts \"vertices faces [edges]\"");
  for (int k = 0; k < 2; ++k) {
    if (text::parseInt64(fields[first + k], counts[k]) != text::NumberStatus::kOk ||
        counts[k] < 0) {
      fail("the " + std::string(k == 0 ? "vertex" : "face") + " count '" +
           std::string(fields[first + k]) + "' is not a non-negative integer");
    }
  }
  in_body = true;
  for (std::int64_t v = 0; v < counts[0]; ++v) {
    if (!nextData(data))
      fail("the file ends after " + std::to_string(v) + " of " + std::to_string(counts[0]) +
           " vertices");
    n = text::splitBlanks(data, fields, kMaxFields);
    double x = 0.0;
    if (n < 3) fail("a vertex line needs three coordinates");
    for (int c = 0; c < 3; ++c) {
      const text::NumberStatus status = text::parseDouble(fields[c], x);
      if (status != text::NumberStatus::kOk)
        fail("vertex coordinate '" + std::string(fields[c]) + "' is " + text::describe(status));
    }
  }
  for (std::int64_t f = 0; f < counts[1]; ++f) {
    if (!nextData(data))
      fail("the file ends after " + std::to_string(f) + " of " + std::to_string(counts[1]) +
           " faces");
    n = text::splitBlanks(data, fields, kMaxFields);
    std::int64_t corners = 0;
    if (text::parseInt64(fields[0], corners) != text::NumberStatus::kOk || corners < 3) {
      fail("a face line must start with its number of corners (3 or more), not '" +
           std::string(fields[0]) + "'");
    }
    if (static_cast<std::int64_t>(n) < corners + 1)
      fail("the face lists fewer corners than it declares");
    if (corners + 1 > static_cast<std::int64_t>(kMaxFields))
      fail("a face with more than 63 corners");
    for (std::int64_t c = 1; c <= corners; ++c) {
      std::int64_t index = -1;
      if (text::parseInt64(fields[c], index) != text::NumberStatus::kOk || index < 0 ||
          index >= counts[0]) {
        fail("vertex index '" + std::string(fields[c]) + "' is not in [0, " +
             std::to_string(counts[0]) + ")");
      }
    }
  }
}

/// Some assimp readers allocate (and zero) every element a header declares before reading any:
/// an OFF or PLY header claiming a billion vertices makes them touch tens of gigabytes. Refuse
/// declared counts above the file size (every element takes at least one byte) first, and PLY
/// headers without end_header (assimp 5.2 never returns on those).
void checkDeclaredCounts(const std::string& path) {
  std::error_code ec;
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) return;
  std::ifstream in(path, std::ios::binary);
  std::string head(65536, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<std::size_t>(in.gcount()));
  std::istringstream text(head);
  std::string word;
  auto refuse = [&](const std::string& what, const std::string& count) {
    throw InputError(path + ": the header declares " + count + " " + what + ", more than a " +
                     std::to_string(size) + "-byte file can hold (corrupt file?)");
  };
  auto checkCount = [&](const std::string& what, const std::string& token) {
    std::uint64_t n = 0;
    const auto r = std::from_chars(token.data(), token.data() + token.size(), n);
    if (r.ec == std::errc::result_out_of_range || (r.ec == std::errc() && n > size))
      refuse(what, token);
  };
  // assimp 5.2 takes any file starting with the three letters ply (any case) for a PLY file.
  const bool ply = head.size() >= 3 && std::tolower(static_cast<unsigned char>(head[0])) == 'p' &&
                   std::tolower(static_cast<unsigned char>(head[1])) == 'l' &&
                   std::tolower(static_cast<unsigned char>(head[2])) == 'y';
  if (!(text >> word)) return;
  if (ply) {
    // assimp 5.2 loops forever on a PLY header that never ends: require end_header, as a whole
    // word ("end_headerX" loops too: found by fuzz_mesh / fuzz_point_cloud).
    std::string line;
    std::getline(text, line);
    bool ended = false;
    while (std::getline(text, line)) {
      if (line.rfind("end_header", 0) == 0 &&
          (line.size() == 10 || fusion::text::isBlank(line[10]))) {
        ended = true;
        break;
      }
      std::istringstream fields(line);
      std::string keyword, name, count;
      if (fields >> keyword >> name >> count && keyword == "element")
        checkCount(name + " elements", count);
    }
    if (!ended)
      throw InputError(path +
                       ": the PLY header has no end_header line (truncated or corrupt file)");
  } else if (word.size() >= 3 && word.compare(word.size() - 3, 3, "OFF") == 0) {
    // OFF: the first numbers after the keyword (comments aside) are "vertices faces edges".
    std::string token;
    int found = 0;
    while (found < 2 && text >> token) {
      if (token[0] == '#') {
        std::getline(text, token);
        continue;
      }
      checkCount(found == 0 ? "vertices" : "faces", token);
      ++found;
    }
    checkOffBody(path);
  }
}

/// Reads the scene without post-processing (so that nothing is merged before we check it).
const aiScene* readRaw(Assimp::Importer& importer, const std::string& path) {
  checkDeclaredCounts(path);
  // Keep the file's coordinates: no Collada up-axis rotation.
  importer.SetPropertyBool(AI_CONFIG_IMPORT_COLLADA_IGNORE_UP_DIRECTION, true);
  const aiScene* scene = nullptr;
  try {
    scene = importer.ReadFile(path, 0u);
  } catch (const std::exception& e) {
    throw InputError(path + ": cannot read the model: " + e.what());
  }
  if (!scene) {
    std::string why = importer.GetErrorString();
    if (why.empty()) why = "unknown reason";
    throw InputError(path + ": cannot read the model: " + why);
  }
  return scene;
}

bool finiteAndBounded(const aiVector3D& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z) &&
         std::abs(v.x) <= kMaxCoordinate && std::abs(v.y) <= kMaxCoordinate &&
         std::abs(v.z) <= kMaxCoordinate;
}

/// Refuses vertex counts the file cannot hold (a corrupt header makes some readers allocate
/// gigabytes of empty vertices), then non-finite or huge vertices, before any post-processing
/// can hide them. Even compressed formats store more than one byte per 16 vertices.
void checkVertices(const aiScene* scene, const std::string& path) {
  std::error_code ec;
  const auto file_bytes = static_cast<double>(std::filesystem::file_size(path, ec));
  const double max_vertices = std::max(1e6, 16.0 * (ec ? 0.0 : file_bytes));
  double total = 0;
  double total_faces = 0;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* mesh = scene->mMeshes[m];
    if (!mesh || (mesh->mNumVertices > 0 && !mesh->mVertices)) {
      throw InputError(path + ": mesh " + std::to_string(m) + " has no vertex data");
    }
    total += mesh->mNumVertices;
    if (total > max_vertices) {
      throw InputError(path + ": the file declares " + std::to_string(mesh->mNumVertices) +
                       " vertices, more than it can hold (corrupt header?)");
    }
    total_faces += mesh->mNumFaces;
    if (total_faces > max_vertices) {
      throw InputError(path + ": the file declares " + std::to_string(mesh->mNumFaces) +
                       " faces, more than it can hold (corrupt header?)");
    }
  }
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* mesh = scene->mMeshes[m];
    for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
      const aiVector3D& p = mesh->mVertices[v];
      if (!finiteAndBounded(p)) {
        throw InputError(
            path + ": mesh " + std::to_string(m) + " vertex " + std::to_string(v) + " is " +
            (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z) ? "too large"
                                                                            : "not finite") +
            " (" + std::to_string(p.x) + " " + std::to_string(p.y) + " " + std::to_string(p.z) +
            ")");
      }
    }
  }
}

/// One placement of a mesh: mesh index and the node's accumulated transform (root frame).
struct MeshPlacement {
  unsigned mesh;
  Eigen::Matrix4d root_T_mesh;
};

Eigen::Matrix4d toEigen(const aiMatrix4x4& m) {
  Eigen::Matrix4d out;
  out << m.a1, m.a2, m.a3, m.a4, m.b1, m.b2, m.b3, m.b4, m.c1, m.c2, m.c3, m.c4, m.d1, m.d2, m.d3,
      m.d4;
  return out;
}

/// Walks the node graph iteratively (no recursion: files may nest deeply), listing every mesh
/// reference with its transform. Meshes that no node references are placed at the root.
std::vector<MeshPlacement> placements(const aiScene* scene, const std::string& path) {
  std::vector<MeshPlacement> out;
  std::vector<bool> referenced(scene->mNumMeshes, false);
  if (scene->mRootNode) {
    std::vector<std::pair<const aiNode*, Eigen::Matrix4d>> stack;
    stack.emplace_back(scene->mRootNode, toEigen(scene->mRootNode->mTransformation));
    std::size_t visited = 0;
    while (!stack.empty()) {
      auto [node, root_T_node] = stack.back();
      stack.pop_back();
      if (++visited > 10'000'000) throw InputError(path + ": scene graph too large or cyclic");
      if (!root_T_node.allFinite()) throw InputError(path + ": a node transform is not finite");
      for (unsigned i = 0; i < node->mNumMeshes; ++i) {
        const unsigned m = node->mMeshes[i];
        if (m >= scene->mNumMeshes) throw InputError(path + ": a node references a missing mesh");
        referenced[m] = true;
        out.push_back({m, root_T_node});
      }
      for (unsigned c = 0; c < node->mNumChildren; ++c) {
        const aiNode* child = node->mChildren[c];
        if (child) stack.emplace_back(child, root_T_node * toEigen(child->mTransformation));
      }
    }
  }
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    if (!referenced[m]) out.push_back({m, Eigen::Matrix4d::Identity()});
  }
  return out;
}

Eigen::Vector3f linearColor(const aiColor4D& c) {
  auto lin = [](float x) {
    if (!std::isfinite(x)) return 0.0f;
    return static_cast<float>(srgbToLinear(std::clamp(static_cast<double>(x), 0.0, 1.0)));
  };
  return {lin(c.r), lin(c.g), lin(c.b)};
}

/// Appends the transformed vertices (and colours) of one placed mesh; returns the first index.
std::uint32_t appendVertices(const aiMesh* mesh, const Eigen::Matrix4d& root_T_mesh,
                             bool with_normals, const std::string& path,
                             std::vector<Eigen::Vector3f>& positions,
                             std::vector<Eigen::Vector3f>* normals,
                             std::vector<Eigen::Vector3f>& colors, bool& any_color) {
  if (positions.size() + mesh->mNumVertices > 0xFFFFFFF0u)
    throw InputError(path + ": too many vertices");
  const auto first = static_cast<std::uint32_t>(positions.size());
  const Eigen::Matrix3d linear = root_T_mesh.topLeftCorner<3, 3>();
  const Eigen::Vector3d offset = root_T_mesh.topRightCorner<3, 1>();
  Eigen::Matrix3d normal_matrix = Eigen::Matrix3d::Identity();
  if (with_normals) {
    const double det = linear.determinant();
    normal_matrix = std::abs(det) > 0 && std::isfinite(det)
                        ? Eigen::Matrix3d(linear.inverse().transpose())
                        : Eigen::Matrix3d::Zero();
  }
  const bool has_color = mesh->HasVertexColors(0);
  for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
    const aiVector3D& p = mesh->mVertices[v];
    const Eigen::Vector3d q = linear * Eigen::Vector3d(p.x, p.y, p.z) + offset;
    if (!q.allFinite() || q.cwiseAbs().maxCoeff() > kMaxCoordinate) {
      throw InputError(path + ": a vertex placed by the scene graph is not finite or too large");
    }
    positions.push_back(q.cast<float>());
    if (normals) {
      Eigen::Vector3f n = Eigen::Vector3f::Zero();
      if (mesh->mNormals) {
        const aiVector3D& a = mesh->mNormals[v];
        const Eigen::Vector3d nd = normal_matrix * Eigen::Vector3d(a.x, a.y, a.z);
        const double len = nd.norm();
        if (std::isfinite(len) && len > 1e-30) n = (nd / len).cast<float>();
      }
      normals->push_back(n);
    }
    colors.push_back(has_color ? linearColor(mesh->mColors[0][v])
                               : Eigen::Vector3f(-1.0f, -1.0f, -1.0f));
  }
  any_color = any_color || has_color;
  return first;
}

}  // namespace

std::vector<Eigen::Vector3f> computeVertexNormals(
    const std::vector<Eigen::Vector3f>& positions,
    const std::vector<std::array<std::uint32_t, 3>>& triangles) {
  std::vector<Eigen::Vector3d> sum(positions.size(), Eigen::Vector3d::Zero());
  for (const auto& t : triangles) {
    const Eigen::Vector3d a = positions[t[0]].cast<double>();
    const Eigen::Vector3d b = positions[t[1]].cast<double>();
    const Eigen::Vector3d c = positions[t[2]].cast<double>();
    const Eigen::Vector3d n = (b - a).cross(c - a);  // |n| = 2 * area
    for (std::uint32_t i : t) sum[i] += n;
  }
  std::vector<Eigen::Vector3f> out(positions.size(), Eigen::Vector3f::Zero());
  for (std::size_t i = 0; i < sum.size(); ++i) {
    const double len = sum[i].norm();
    if (len > 0 && std::isfinite(len)) out[i] = (sum[i] / len).cast<float>();
  }
  return out;
}

TriangleMesh loadMesh(const std::string& path) {
  requireRegularFile(path);
  Assimp::Importer importer;
  const aiScene* raw = readRaw(importer, path);
  checkVertices(raw, path);
  std::size_t faces = 0;
  for (unsigned m = 0; m < raw->mNumMeshes; ++m) {
    const aiMesh* mesh = raw->mMeshes[m];
    if (!mesh->mFaces) continue;
    for (unsigned f = 0; f < mesh->mNumFaces; ++f)
      faces += mesh->mFaces[f].mNumIndices >= 3 ? 1 : 0;
  }
  if (faces == 0) {
    throw InputError(
        path + ": the model has no triangles or polygons (a point cloud? render it with --points)");
  }
  const unsigned flags = aiProcess_Triangulate | aiProcess_JoinIdenticalVertices |
                         aiProcess_GenSmoothNormals | aiProcess_SortByPType |
                         aiProcess_ValidateDataStructure;
  const aiScene* scene = nullptr;
  try {
    scene = importer.ApplyPostProcessing(flags);
  } catch (const std::exception& e) {
    throw InputError(path + ": invalid model: " + e.what());
  }
  if (!scene) throw InputError(path + ": invalid model: " + std::string(importer.GetErrorString()));

  TriangleMesh out;
  out.source = path;
  bool any_color = false;
  bool missing_normals = false;
  for (const MeshPlacement& placement : placements(scene, path)) {
    const aiMesh* mesh = scene->mMeshes[placement.mesh];
    if (!(mesh->mPrimitiveTypes & aiPrimitiveType_TRIANGLE) || mesh->mNumFaces == 0 ||
        !mesh->mFaces)
      continue;
    missing_normals = missing_normals || !mesh->mNormals;
    const std::uint32_t first = appendVertices(mesh, placement.root_T_mesh, true, path,
                                               out.positions, &out.normals, out.colors, any_color);
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices != 3 || !face.mIndices) continue;
      std::array<std::uint32_t, 3> tri{};
      for (int k = 0; k < 3; ++k) {
        if (face.mIndices[k] >= mesh->mNumVertices) {
          throw InputError(path + ": face " + std::to_string(f) +
                           " has a vertex index out of range");
        }
        tri[static_cast<std::size_t>(k)] = first + face.mIndices[k];
      }
      out.triangles.push_back(tri);
    }
  }
  if (out.triangles.empty()) throw InputError(path + ": the model has no triangles");
  if (!any_color) out.colors.clear();
  if (missing_normals) {
    // assimp could not make normals for some part (should not happen): fill the holes ourselves.
    const std::vector<Eigen::Vector3f> smooth = computeVertexNormals(out.positions, out.triangles);
    for (std::size_t i = 0; i < out.normals.size(); ++i) {
      if (out.normals[i].isZero()) out.normals[i] = smooth[i];
    }
  }
  return out;
}

PointCloud loadModelVertices(const std::string& path) {
  requireRegularFile(path);
  Assimp::Importer importer;
  // No post-processing at all: assimp's validation refuses meshes without faces, and
  // pre-transforming refuses point clouds ("all meshes are orphaned").
  const aiScene* scene = readRaw(importer, path);
  checkVertices(scene, path);
  PointCloud out;
  out.source = path;
  bool any_color = false;
  for (const MeshPlacement& placement : placements(scene, path)) {
    appendVertices(scene->mMeshes[placement.mesh], placement.root_T_mesh, false, path,
                   out.positions, nullptr, out.colors, any_color);
  }
  if (!any_color) out.colors.clear();
  if (out.positions.empty()) throw InputError(path + ": the file has no points");
  return out;
}

}  // namespace dqpose::render
