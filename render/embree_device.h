// RAII wrappers for Embree 3 devices, scenes and geometries, and the per-thread floating-point
// mode Embree wants (flush-to-zero, denormals-are-zero).
//
// The device's error callback only records messages (it never throws: it runs inside Embree);
// callers ask check() after an Embree call and get a RenderError with every recorded message.
#pragma once

#include <embree3/rtcore.h>

#include <mutex>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace dqpose::render {

/// Device configuration used by default: at most AVX2, so that AVX2 and AVX-512 machines
/// produce the same pixels (API-NOTES: SSE vs AVX differ in a few edge pixels).
inline constexpr const char* kDefaultDeviceConfig = "max_isa=avx2,verbose=0";

/// An Embree device with an error callback that records messages. Not copyable or movable
/// (Embree keeps a pointer to it for the callback).
class EmbreeDevice {
 public:
  /// Creates the device; throws RenderError when Embree refuses the configuration.
  explicit EmbreeDevice(const std::string& config = kDefaultDeviceConfig);
  ~EmbreeDevice();
  EmbreeDevice(const EmbreeDevice&) = delete;
  EmbreeDevice& operator=(const EmbreeDevice&) = delete;

  RTCDevice get() const { return device_; }

  /// Messages recorded since the last call, oldest first; clears them.
  std::vector<std::string> takeErrors();

  /// Throws RenderError("embree: <what>: <messages>") if the callback recorded anything
  /// (or rtcGetDeviceError reports an error); clears the record.
  void check(std::string_view what);

 private:
  static void onError(void* user, RTCError code, const char* message) noexcept;

  RTCDevice device_ = nullptr;
  std::mutex mutex_;
  std::vector<std::string> errors_;
};

/// Shared-ownership handle to an Embree object: copy retains, destruction releases.
template <typename Handle, void (*Retain)(Handle), void (*Release)(Handle)>
class EmbreeHandle {
 public:
  EmbreeHandle() = default;
  /// Adopts `handle` (takes over the reference returned by rtcNew...).
  explicit EmbreeHandle(Handle handle) : handle_(handle) {}
  ~EmbreeHandle() { reset(); }
  EmbreeHandle(const EmbreeHandle& other) : handle_(other.handle_) {
    if (handle_) Retain(handle_);
  }
  EmbreeHandle& operator=(const EmbreeHandle& other) {
    if (this != &other) {
      if (other.handle_) Retain(other.handle_);
      reset();
      handle_ = other.handle_;
    }
    return *this;
  }
  EmbreeHandle(EmbreeHandle&& other) noexcept : handle_(std::exchange(other.handle_, nullptr)) {}
  EmbreeHandle& operator=(EmbreeHandle&& other) noexcept {
    if (this != &other) {
      reset();
      handle_ = std::exchange(other.handle_, nullptr);
    }
    return *this;
  }

  Handle get() const { return handle_; }
  explicit operator bool() const { return handle_ != nullptr; }
  void reset() {
    if (handle_) Release(std::exchange(handle_, nullptr));
  }

 private:
  Handle handle_ = nullptr;
};

using EmbreeScene = EmbreeHandle<RTCScene, rtcRetainScene, rtcReleaseScene>;
using EmbreeGeometry = EmbreeHandle<RTCGeometry, rtcRetainGeometry, rtcReleaseGeometry>;

/// rtcNewScene, checked (throws RenderError).
EmbreeScene newScene(EmbreeDevice& device);
/// rtcNewGeometry, checked (throws RenderError).
EmbreeGeometry newGeometry(EmbreeDevice& device, RTCGeometryType type);

/// Sets flush-to-zero and denormals-are-zero on this thread for its lifetime and restores the
/// previous mode afterwards. Cheap (one MXCSR read and write); put one in every render task.
class ScopedFlushDenormals {
 public:
  ScopedFlushDenormals();
  ~ScopedFlushDenormals();
  ScopedFlushDenormals(const ScopedFlushDenormals&) = delete;
  ScopedFlushDenormals& operator=(const ScopedFlushDenormals&) = delete;

 private:
  unsigned int saved_ = 0;
};

}  // namespace dqpose::render
