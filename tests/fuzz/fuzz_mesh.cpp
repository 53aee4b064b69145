// Fuzzes mesh loading through our wrapper (render::loadMesh: assimp, then our checks). The first
// byte picks the file extension (the format assimp is asked to read), the rest is the file,
// written to a scratch folder. InputError, or a mesh that keeps loadMesh's promises: triangles
// index existing vertices, vertices finite and within kMaxCoordinate, one unit (or zero) normal
// per vertex, colours empty or one per vertex.
#include <cmath>

#include "fuzz_support.h"
#include "render/errors.h"
#include "render/mesh_loader.h"

using namespace dqpose;

using dqpose::fuzz::check;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  static const char* const kExtensions[] = {".obj",  ".ply", ".stl", ".off",
                                            ".gltf", ".glb", ".dae"};
  const std::string name = std::string("mesh") + kExtensions[data[0] % 7];
  const std::string path =
      dqpose::fuzz::writeScratch(name, dqpose::fuzz::asText(data + 1, size - 1));
  render::TriangleMesh mesh;
  try {
    mesh = render::loadMesh(path);
  } catch (const render::InputError&) {
    return 0;
  }
  check(mesh.triangleCount() > 0, "a mesh without triangles was accepted");
  check(mesh.normals.size() == mesh.vertexCount(), "not one normal per vertex");
  check(mesh.colors.empty() || mesh.colors.size() == mesh.vertexCount(),
        "not one colour per vertex");
  for (const auto& t : mesh.triangles)
    for (std::uint32_t v : t) check(v < mesh.vertexCount(), "triangle index out of range");
  for (std::size_t i = 0; i < mesh.vertexCount(); ++i) {
    check(mesh.positions[i].allFinite() &&
              mesh.positions[i].cwiseAbs().maxCoeff() <= render::kMaxCoordinate,
          "vertex not finite or huge");
    const float n = mesh.normals[i].norm();
    check(n == 0.0f || std::abs(n - 1.0f) < 1e-4f, "normal neither unit nor zero");
  }
  return 0;
}
