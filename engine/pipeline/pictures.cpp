// Step pictures through one offscreen renderer (see pictures.h).
#include "engine/pipeline/pictures.h"

#include "engine/core/log.h"
#include "engine/gpu/context.h"
#include "render/step_pictures.h"

namespace rescan::pipeline {

struct StepPictureWriter::Impl {
  std::unique_ptr<gpu::Context> own;
  std::unique_ptr<render::OffscreenRenderer> renderer;
  render::StepPicturesParams params;
  std::vector<render::StepPictures> rows;
};

StepPictureWriter::StepPictureWriter(gpu::Context* ctx, int width, int height, std::string what)
    : impl_(std::make_unique<Impl>()) {
  if (!ctx) {
    impl_->own = gpu::openContext(gpu::DeviceKind::kAuto);
    ctx = impl_->own.get();
  }
  if (!ctx) {
    log::warn(what, ": no Vulkan device, so no pictures");
    return;
  }
  impl_->renderer = std::make_unique<render::OffscreenRenderer>(*ctx);
  impl_->params.render.width = width;
  impl_->params.render.height = height;
}

StepPictureWriter::~StepPictureWriter() = default;

bool StepPictureWriter::available() const { return impl_->renderer != nullptr; }

std::vector<std::filesystem::path> StepPictureWriter::write(const StepPictureSpec& spec, const std::filesystem::path& dir,
                                                            const std::string& prefix) {
  if (!available()) return {};
  render::StepInput in;
  in.step = spec.step;
  in.prediction = spec.prediction;
  in.ground_truth = spec.ground_truth;
  in.model = spec.model;
  in.caption = spec.caption;
  impl_->rows.push_back(render::renderStepPictures(*impl_->renderer, in, impl_->params));
  return render::writeStepPictures(impl_->rows.back(), dir, prefix);
}

bool StepPictureWriter::writeSheet(const std::filesystem::path& file, const std::string& title) {
  if (impl_->rows.empty()) return false;
  render::writeSceneContactSheet(impl_->rows, file, title);
  return true;
}

}  // namespace rescan::pipeline
