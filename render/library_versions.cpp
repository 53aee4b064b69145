#include "render/library_versions.h"

#include <assimp/version.h>
#include <embree3/rtcore.h>

#include "render/image_output.h"

namespace dqpose::render {
namespace {

/// 31305 -> "3.13.5" (Embree's and OpenImageIO's 10000 major + 100 minor + patch).
std::string dottedVersion(long v) {
  return std::to_string(v / 10000) + "." + std::to_string(v / 100 % 100) + "." +
         std::to_string(v % 100);
}

std::string embreeVersion() {
  RTCDevice device = rtcNewDevice("verbose=0");
  if (!device)
    return "unknown (no Embree device: " +
           std::to_string(static_cast<int>(rtcGetDeviceError(nullptr))) + ")";
  const long v = static_cast<long>(rtcGetDeviceProperty(device, RTC_DEVICE_PROPERTY_VERSION));
  rtcReleaseDevice(device);
  return dottedVersion(v);
}

}  // namespace

std::vector<LibraryVersion> renderLibraryVersions() {
  std::vector<LibraryVersion> out;
  out.push_back({"Embree", embreeVersion()});
  out.push_back({"assimp", std::to_string(aiGetVersionMajor()) + "." +
                               std::to_string(aiGetVersionMinor()) + "." +
                               std::to_string(aiGetVersionPatch())});
  const ImageWriterInfo writer = imageWriterInfo();
  std::string oiio;
  if (!writer.error.empty()) {
    oiio = "not loaded: " + writer.error;
  } else {
    oiio = (writer.library_version > 0 ? dottedVersion(writer.library_version)
                                       : std::string("unknown")) +
           " (image writer " + writer.path + ")";
  }
  out.push_back({"OpenImageIO", oiio});
  return out;
}

}  // namespace dqpose::render
