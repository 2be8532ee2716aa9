#pragma once
// Writing the pictures of inductive steps (render/step_pictures.h) for `rescan step`, `run` and `batch`:
// one offscreen renderer on the kernels' Vulkan context, or on a device opened for rendering when the
// kernels run on the CPU; without any Vulkan device, no pictures (available() is false, a warning is
// logged once) and the pipeline's results are unaffected.
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "engine/core/model.h"
#include "engine/core/point_cloud.h"

namespace rescan::gpu {
class Context;
}

namespace rescan::pipeline {

struct StepPictureSpec {
  int step = 0;
  const PointCloud* prediction = nullptr;    // required: the segmented scan (model uids as instances)
  const PointCloud* ground_truth = nullptr;  // optional: the same points with GT labels (errors picture)
  const TemporalModel* model = nullptr;      // optional: model-completion and changes pictures
  std::string caption;                       // the contact-sheet row's text
};

class StepPictureWriter {
 public:
  // `ctx` may be null (a Vulkan device is then opened for rendering). `what` names the output in warnings.
  StepPictureWriter(gpu::Context* ctx, int width, int height, std::string what);
  ~StepPictureWriter();
  StepPictureWriter(const StepPictureWriter&) = delete;
  StepPictureWriter& operator=(const StepPictureWriter&) = delete;

  bool available() const;
  // Renders one step and writes `<dir>/<prefix>step<k>_<name>.png` per picture (atomic), keeping the row
  // for writeSheet. Returns the paths written (none when !available()). Throws IoError naming a path,
  // InvalidArgument for a bad spec, GpuError from Vulkan.
  std::vector<std::filesystem::path> write(const StepPictureSpec& spec, const std::filesystem::path& dir,
                                           const std::string& prefix);
  // The contact sheet of every row written so far; false (nothing written) when there are none.
  bool writeSheet(const std::filesystem::path& file, const std::string& title);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rescan::pipeline
