// Fuzzes point-cloud loading through our wrapper (render::loadPointCloud: our text reader for
// .xyz/.pts/.csv, assimp for .ply/.obj) and the spacing estimate the default radius comes from.
// The first byte picks the extension. InputError, or a non-empty cloud of finite points within
// kMaxCoordinate with a finite, non-negative spacing and a positive radius.
#include <cmath>

#include "fuzz_support.h"
#include "render/errors.h"
#include "render/mesh_loader.h"
#include "render/point_cloud.h"

using namespace dqpose;

using dqpose::fuzz::check;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  static const char* const kExtensions[] = {".xyz", ".pts", ".csv", ".ply", ".obj"};
  const std::string name = std::string("cloud") + kExtensions[data[0] % 5];
  const std::string path =
      dqpose::fuzz::writeScratch(name, dqpose::fuzz::asText(data + 1, size - 1));
  render::PointCloud cloud;
  try {
    cloud = render::loadPointCloud(path);
  } catch (const render::InputError&) {
    return 0;
  }
  check(cloud.size() > 0, "an empty cloud was accepted");
  check(cloud.colors.empty() || cloud.colors.size() == cloud.size(), "not one colour per point");
  for (const auto& p : cloud.positions)
    check(p.allFinite() && p.cwiseAbs().maxCoeff() <= render::kMaxCoordinate,
          "point not finite or huge");
  const double spacing = render::estimatePointSpacing(cloud, 64);
  check(std::isfinite(spacing) && spacing >= 0.0, "spacing not finite");
  const float radius = render::defaultPointRadius(cloud);
  check(std::isfinite(radius) && radius > 0.0f, "default radius not finite and positive");
  return 0;
}
