#include "render/embree_device.h"

#if defined(__SSE__) || defined(__x86_64__) || defined(_M_X64)
#include <xmmintrin.h>
#define DQPOSE_RENDER_HAS_MXCSR 1
#endif

#include "render/errors.h"

namespace dqpose::render {
namespace {

const char* errorName(RTCError code) {
  switch (code) {
    case RTC_ERROR_NONE:
      return "no error";
    case RTC_ERROR_UNKNOWN:
      return "unknown error";
    case RTC_ERROR_INVALID_ARGUMENT:
      return "invalid argument";
    case RTC_ERROR_INVALID_OPERATION:
      return "invalid operation";
    case RTC_ERROR_OUT_OF_MEMORY:
      return "out of memory";
    case RTC_ERROR_UNSUPPORTED_CPU:
      return "unsupported CPU";
    case RTC_ERROR_CANCELLED:
      return "cancelled";
  }
  return "error";
}

}  // namespace

EmbreeDevice::EmbreeDevice(const std::string& config) {
  device_ = rtcNewDevice(config.c_str());
  if (!device_) {
    throw RenderError(std::string("embree: cannot create a device with config '") + config +
                      "': " + errorName(rtcGetDeviceError(nullptr)));
  }
  rtcSetDeviceErrorFunction(device_, &EmbreeDevice::onError, this);
}

EmbreeDevice::~EmbreeDevice() {
  if (device_) rtcReleaseDevice(device_);
}

void EmbreeDevice::onError(void* user, RTCError code, const char* message) noexcept {
  // Runs inside Embree: record, never throw.
  try {
    auto* self = static_cast<EmbreeDevice*>(user);
    std::lock_guard<std::mutex> lock(self->mutex_);
    self->errors_.push_back(std::string(errorName(code)) +
                            (message ? std::string(": ") + message : ""));
  } catch (...) {
  }
}

std::vector<std::string> EmbreeDevice::takeErrors() {
  std::lock_guard<std::mutex> lock(mutex_);
  return std::exchange(errors_, {});
}

void EmbreeDevice::check(std::string_view what) {
  const RTCError code = rtcGetDeviceError(device_);
  std::vector<std::string> errors = takeErrors();
  if (code == RTC_ERROR_NONE && errors.empty()) return;
  std::string message = "embree: " + std::string(what) + ": ";
  if (errors.empty()) {
    message += errorName(code);
  } else {
    for (std::size_t i = 0; i < errors.size(); ++i) message += (i ? "; " : "") + errors[i];
  }
  throw RenderError(message);
}

EmbreeScene newScene(EmbreeDevice& device) {
  RTCScene scene = rtcNewScene(device.get());
  if (!scene) device.check("rtcNewScene");
  if (!scene) throw RenderError("embree: rtcNewScene failed");
  return EmbreeScene(scene);
}

EmbreeGeometry newGeometry(EmbreeDevice& device, RTCGeometryType type) {
  RTCGeometry geometry = rtcNewGeometry(device.get(), type);
  if (!geometry) device.check("rtcNewGeometry");
  if (!geometry) throw RenderError("embree: rtcNewGeometry failed");
  return EmbreeGeometry(geometry);
}

ScopedFlushDenormals::ScopedFlushDenormals() {
#ifdef DQPOSE_RENDER_HAS_MXCSR
  saved_ = _mm_getcsr();
  // FTZ (bit 15) and DAZ (bit 6).
  _mm_setcsr(saved_ | 0x8040u);
#endif
}

ScopedFlushDenormals::~ScopedFlushDenormals() {
#ifdef DQPOSE_RENDER_HAS_MXCSR
  _mm_setcsr(saved_);
#endif
}

}  // namespace dqpose::render
