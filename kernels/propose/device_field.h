#pragma once
// DeviceField: a scan's NearestField made ready for the kernels once per scan and reused by every call
// (score_poses, icp_step). With a gpu::Context the arrays are uploaded to device memory and the
// pipelines are created on first use; with nullptr the kernels run their CPU reference on the borrowed
// field. The pipeline sees gpu::Context only as a forward-declared type.
#include <memory>
#include <string>

#include "engine/core/nearest_field.h"

namespace rescan::gpu {
class Context;
}

namespace rescan::kernels {

struct DeviceFieldGpu;  // Vulkan state (kernels/propose/device_field_gpu.h), internal to kernels/

// "cpu" for nullptr, else the Vulkan device name (for logs and benchmark labels).
std::string deviceName(const gpu::Context* ctx);

class DeviceField {
 public:
  // Borrows `field` (it must outlive this object) and `ctx` (nullptr: CPU reference). Validates the
  // field (InvalidArgument); uploading throws GpuError.
  DeviceField(gpu::Context* ctx, const NearestField& field);
  ~DeviceField();
  DeviceField(DeviceField&&) noexcept;
  DeviceField& operator=(DeviceField&&) noexcept;
  DeviceField(const DeviceField&) = delete;
  DeviceField& operator=(const DeviceField&) = delete;

  const NearestField& field() const { return *field_; }
  gpu::Context* context() const { return ctx_; }
  DeviceFieldGpu* gpuState() const { return gpu_.get(); }

 private:
  gpu::Context* ctx_ = nullptr;
  const NearestField* field_ = nullptr;
  std::unique_ptr<DeviceFieldGpu> gpu_;
};

}  // namespace rescan::kernels
