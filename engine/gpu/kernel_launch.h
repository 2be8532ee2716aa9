#pragma once
// The launch sequence of a compute kernel whose inputs and outputs change from call to call: grow the
// scratch buffers, upload the inputs, create the pipeline (first launch only), bind, dispatch, wait and
// read the outputs back. A kernel's host wrapper fills in a KernelSpec and a list of KernelBindings at the
// binding numbers of its shaders/shared/<kernel>_layout.h and calls KernelLauncher::launch.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <span>
#include <vector>

#include "engine/gpu/buffer.h"
#include "engine/gpu/compute_pipeline.h"
#include "engine/gpu/context.h"

namespace rescan::gpu {

// What a kernel is: its embedded SPIR-V (shaders/<name>.comp.spv.h), the number of storage-buffer
// bindings it declares (0..bindings-1), its push-constant block size in bytes, and a name for errors.
struct KernelSpec {
  std::span<const std::uint32_t> spirv;
  std::uint32_t bindings = 0;
  std::uint32_t push_bytes = 0;
  const char* name = "";
  // Empty: every binding is a storage buffer. Else one per binding: VK_FORMAT_UNDEFINED for a storage
  // buffer, or the format of a uniform texel buffer (a resident buffer must carry that view,
  // Buffer::makeTexelView; the launcher gives its scratch buffers one).
  std::span<const VkFormat> texel_formats = {};
};

// One buffer of a launch at `binding`: a resident buffer bound as it is, host data uploaded into a
// scratch buffer before the dispatch, or host memory that receives the first `bytes` of a scratch buffer
// the kernel wrote.
struct KernelBinding {
  enum class Kind { kResident, kInput, kOutput };
  std::uint32_t binding = 0;
  Kind kind = Kind::kResident;
  const Buffer* resident = nullptr;  // kResident
  const void* input = nullptr;       // kInput
  void* output = nullptr;            // kOutput
  std::size_t bytes = 0;             // kInput, kOutput

  static KernelBinding bound(std::uint32_t binding, const Buffer& buffer) {
    return {.binding = binding, .kind = Kind::kResident, .resident = &buffer};
  }
  template <typename T>
  static KernelBinding in(std::uint32_t binding, std::span<const T> data) {
    return {.binding = binding, .kind = Kind::kInput, .input = data.data(), .bytes = data.size_bytes()};
  }
  template <typename T>
  static KernelBinding out(std::uint32_t binding, std::span<T> data) {
    return {.binding = binding, .kind = Kind::kOutput, .output = data.data(), .bytes = data.size_bytes()};
  }
};

// One kernel's pipeline and its scratch buffers, kept for the next launch. Scratch buffers are
// host-visible and grow-only (4 KiB, then doubling until the data fits), one per input or output
// binding. Thread-safe: launches through one launcher run one at a time.
class KernelLauncher {
 public:
  KernelLauncher() = default;
  KernelLauncher(const KernelLauncher&) = delete;
  KernelLauncher& operator=(const KernelLauncher&) = delete;

  // Runs `spec` once over `bindings` (each of 0..spec.bindings-1 exactly once) with push constants
  // `push` (spec.push_bytes of them) and (groups_x, groups_y, groups_z) workgroups, and returns when the
  // outputs have been copied back. Every launch through one launcher must pass the same spec (the
  // pipeline is created from the first). Throws InvalidArgument for a binding list that does not match
  // the spec, GpuError from Vulkan.
  void launch(Context& ctx, const KernelSpec& spec, std::span<const KernelBinding> bindings, const void* push,
              std::uint32_t groups_x, std::uint32_t groups_y = 1, std::uint32_t groups_z = 1);

 private:
  std::mutex mutex_;
  std::unique_ptr<ComputePipeline> pipeline_;
  std::vector<Buffer> scratch_;  // by binding; empty where the binding is resident
};

}  // namespace rescan::gpu
