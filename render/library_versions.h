// The versions of the libraries the renderer runs with (`dqpose --version`).
#pragma once

#include <string>
#include <vector>

namespace dqpose::render {

struct LibraryVersion {
  std::string name;     ///< "Embree", "assimp", "OpenImageIO"
  std::string version;  ///< "3.13.5", or why it is not known
};

/// Embree and assimp as reported by the loaded shared libraries (rtcGetDeviceProperty with
/// RTC_DEVICE_PROPERTY_VERSION on a throw-away device, aiGetVersionMajor/Minor/Patch), and
/// OpenImageIO as reported by the image writer plugin, which this loads (imageWriterInfo():
/// ~0.3 s, which is why no other query does it); its version is then followed by the plugin's
/// path, or replaced by why the plugin could not be loaded.
std::vector<LibraryVersion> renderLibraryVersions();

}  // namespace dqpose::render
