// `dqpose --version`: the build (project version, git commit at configure time) and the
// versions of the libraries it was built with (Eigen, Ceres: header-only or static, so the
// compile-time version is the one that runs) and runs with (Embree, assimp, OpenImageIO: asked
// from the loaded libraries, render/library_versions.h). Only --version loads OpenImageIO's
// plugin; no other command pays for that.
#include <ceres/version.h>

#include <Eigen/Core>
#include <string>

#include "dqpose_build_info.h"
#include "render/library_versions.h"
#include "tools/commands.h"

namespace dqpose::tools {

std::string versionText() {
  std::string out = "dqpose " DQPOSE_VERSION_STRING "\n";
  auto row = [&out](const std::string& name, const std::string& value) {
    out += "  " + name + std::string(name.size() < 12 ? 12 - name.size() : 1, ' ') + value + "\n";
  };
  row("git", DQPOSE_GIT_HASH_STRING " (at configure time)");
  row("Eigen", std::to_string(EIGEN_WORLD_VERSION) + "." + std::to_string(EIGEN_MAJOR_VERSION) +
                   "." + std::to_string(EIGEN_MINOR_VERSION));
  row("Ceres", CERES_VERSION_STRING);
  for (const render::LibraryVersion& v : render::renderLibraryVersions()) row(v.name, v.version);
  return out;
}

}  // namespace dqpose::tools
