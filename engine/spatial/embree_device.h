#pragma once
// Internal to engine/spatial/*.cpp (the only place Embree headers are included): one Embree device with
// an error callback that keeps the first message, a check that turns any pending device error into an
// Error naming the owner and the call, and the building of a one-geometry scene. Not copyable or movable (the callback holds its address); keep it
// in the owner's heap-allocated Impl and release scenes before it is destroyed.
#include <embree3/rtcore.h>

#include <mutex>
#include <string>

#include "engine/core/error.h"

namespace rescan::spatial::detail {

class EmbreeDevice {
 public:
  explicit EmbreeDevice(std::string owner) : owner_(std::move(owner)) {
    device_ = rtcNewDevice(nullptr);
    if (!device_)
      throw Error(owner_ + ": rtcNewDevice failed (Embree error " +
                  std::to_string(static_cast<int>(rtcGetDeviceError(nullptr))) + ")");
    rtcSetDeviceErrorFunction(device_, &EmbreeDevice::onError, this);
  }
  ~EmbreeDevice() { rtcReleaseDevice(device_); }
  EmbreeDevice(const EmbreeDevice&) = delete;
  EmbreeDevice& operator=(const EmbreeDevice&) = delete;

  RTCDevice get() const { return device_; }

  // Throws Error("<owner>: <what> failed (<first error>)") when the device reported an error.
  void check(const char* what) {
    std::string e;
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      e = first_error_;
    }
    const RTCError code = rtcGetDeviceError(device_);
    if (e.empty() && code != RTC_ERROR_NONE) e = "Embree error " + std::to_string(static_cast<int>(code));
    if (!e.empty()) throw Error(owner_ + ": " + what + " failed (" + e + ")");
  }

 private:
  static void onError(void* user, RTCError code, const char* str) {
    auto* self = static_cast<EmbreeDevice*>(user);
    const std::lock_guard<std::mutex> lock(self->mutex_);
    if (self->first_error_.empty())
      self->first_error_ = "Embree error " + std::to_string(static_cast<int>(code)) + (str ? std::string(": ") + str : "");
  }

  std::string owner_;
  RTCDevice device_ = nullptr;
  std::mutex mutex_;
  std::string first_error_;
};

// Builds `scene` (the owner's member, so the owner releases it even when this throws) as a scene of one
// geometry of `type`, geometry id 0, at build quality `quality`, and commits it. `fill(geom)` sets the new
// geometry up (buffers, callbacks, user data); it is called only when `has_geometry` (an empty input gives
// an empty committed scene). Every Embree call is checked: Error("<owner>: <call> failed (...)").
template <class Fill>
void commitSingleGeometryScene(EmbreeDevice& device, RTCScene& scene, RTCBuildQuality quality, RTCGeometryType type,
                               bool has_geometry, Fill&& fill) {
  scene = rtcNewScene(device.get());
  device.check("rtcNewScene");
  rtcSetSceneBuildQuality(scene, quality);
  if (has_geometry) {
    RTCGeometry geom = rtcNewGeometry(device.get(), type);
    device.check("rtcNewGeometry");
    try {
      fill(geom);
    } catch (...) {
      rtcReleaseGeometry(geom);
      throw;
    }
    rtcCommitGeometry(geom);
    rtcAttachGeometryByID(scene, geom, 0);
    rtcReleaseGeometry(geom);  // the scene holds it now
    device.check("geometry setup");
  }
  rtcCommitScene(scene);
  device.check("rtcCommitScene");
}

}  // namespace rescan::spatial::detail
