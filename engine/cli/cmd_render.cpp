// rescan render <ply or model store> --mode <mode> --view <view> --out x.png [--size WxH]: one picture
// (docs/render.md), rendered offscreen with Vulkan. A PLY: modes rgb, instance, semantic, error (with --truth).
// A model store: the model completion of one arrangement (each object's geometry at its pose), modes
// rgb, instance, semantic, changes.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "engine/cli/commands.h"
#include "engine/cli/scan_input.h"
#include "engine/core/error.h"
#include "engine/gpu/context.h"
#include "engine/store/model_store.h"
#include "render/camera.h"
#include "render/colors.h"
#include "render/png.h"
#include "render/renderer.h"
#include "render/step_pictures.h"

namespace rescan::cli {
namespace {

struct RenderOptions {
  std::string input, mode = "rgb", view = "top", out, size = "1280x960", truth;
  ScanOptions scan;
  int step = -1;
  int supersample = 2;
  float point_scale = 1.f;
  bool no_text = false;
};

std::pair<int, int> parseSize(const std::string& s) {
  const auto x = s.find_first_of("xX");
  try {
    if (x == std::string::npos) throw std::invalid_argument(s);
    std::size_t a = 0, b = 0;
    const int w = std::stoi(s.substr(0, x), &a), h = std::stoi(s.substr(x + 1), &b);
    if (a != x || b != s.size() - x - 1 || w < 1 || h < 1 || w > 16384 || h > 16384) throw std::invalid_argument(s);
    return {w, h};
  } catch (const std::exception&) {
    throw InvalidArgument("--size must be WxH with 1..16384 pixels each, got '" + s + "'");
  }
}

void runRender(const RenderOptions& o) {
  const render::ColorMode mode = render::parseColorMode(o.mode);
  render::RenderParams rp;
  std::tie(rp.width, rp.height) = parseSize(o.size);
  rp.view = render::parseView(o.view);
  rp.mode = mode;
  rp.supersample = o.supersample;
  rp.point_size_scale = o.point_scale;
  render::validate(rp);

  PointCloud cloud;
  std::vector<Rgb> colors;
  std::vector<render::LegendEntry> legend;
  std::vector<render::MoveArrow> arrows;  // --mode changes
  std::string title = std::filesystem::path(o.input).filename().string();
  if (title.empty()) title = o.input;
  const bool is_store = std::filesystem::is_directory(o.input);
  if (is_store) {
    if (mode == render::ColorMode::kError)
      throw InvalidArgument("rescan render: --mode error needs a PLY scan (and --truth), not a model store");
    const TemporalModel model = store::loadModel(o.input);
    if (model.arrangements.empty()) throw IoError(o.input + ": the model has no arrangement to render");
    const Arrangement* arr = &model.arrangements.back();
    if (o.step >= 0) {
      arr = nullptr;
      for (const Arrangement& a : model.arrangements)
        if (a.step == o.step) arr = &a;
      if (arr == nullptr) throw InvalidArgument("rescan render: the model has no arrangement for --step " + std::to_string(o.step));
    }
    cloud = render::placedModel(model, *arr);
    if (cloud.empty()) throw IoError(o.input + ": arrangement of step " + std::to_string(arr->step) + " places no geometry");
    title += " step " + std::to_string(arr->step);
    switch (mode) {
      case render::ColorMode::kRgb: colors = render::rgbColors(cloud); break;
      case render::ColorMode::kInstance: colors = render::instanceColors(cloud, &model.static_classes); break;
      case render::ColorMode::kSemantic:
        colors = render::semanticColors(cloud, model.classes);
        legend = render::semanticLegend(cloud, model.classes);
        break;
      case render::ColorMode::kChanges: {  // as the run's changes picture: ghosts and arrows of moves
        render::ChangesScene scene = render::changesScene(model, *arr);
        cloud = std::move(scene.cloud);
        colors = std::move(scene.colors);
        arrows = std::move(scene.arrows);
        legend = render::changesLegend();
        break;
      }
      case render::ColorMode::kError: break;
    }
  } else {
    if (mode == render::ColorMode::kChanges)
      throw InvalidArgument("rescan render: --mode changes needs a model store folder, not a PLY");
    cloud = loadScan(o.input, o.scan, 10000.0, /*check_room=*/false).cloud;
    if (cloud.empty()) throw IoError(o.input + ": no points to render");
    const ClassTable classes = ClassTable::nyu40();
    switch (mode) {
      case render::ColorMode::kRgb: colors = render::rgbColors(cloud); break;
      case render::ColorMode::kInstance: {
        const StaticClassSet st = defaultStaticClasses();
        colors = render::instanceColors(cloud, &st);
        break;
      }
      case render::ColorMode::kSemantic:
        colors = render::semanticColors(cloud, classes);
        legend = render::semanticLegend(cloud, classes);
        break;
      case render::ColorMode::kError: {
        if (o.truth.empty()) throw InvalidArgument("rescan render: --mode error needs --truth <ground-truth ply>");
        const PointCloud gt = loadScan(o.truth, o.scan, 10000.0, /*check_room=*/false).cloud;
        const auto kinds = render::errorKinds(cloud, gt);
        colors = render::errorColors(kinds);
        legend = render::errorLegend();
        char buf[64];
        std::snprintf(buf, sizeof buf, " (point acc %.3f)", render::countErrors(kinds).accuracy());
        title += buf;
        break;
      }
      case render::ColorMode::kChanges: break;
    }
  }
  title += ": " + std::string(render::colorModeName(mode)) + ", " + std::string(render::viewName(rp.view));

  const gpu::DeviceKind kind = gpu::parseDeviceKind(globalOptions().device);
  if (kind == gpu::DeviceKind::kCpu) throw InvalidArgument("rescan render: needs a Vulkan device (--device cpu given)");
  // kVulkan, not kAuto: there is no CPU fallback to announce, only one clear error line.
  std::unique_ptr<gpu::Context> ctx;
  try {
    ctx = gpu::openContext(gpu::DeviceKind::kVulkan);
  } catch (const GpuError& e) {
    throw GpuError(std::string("rescan render: no usable Vulkan device (") + e.what() +
                   "); install a Vulkan driver, e.g. mesa-vulkan-drivers");
  }
  if (!ctx) throw GpuError("rescan render: no usable Vulkan device (install a Vulkan driver, e.g. mesa-vulkan-drivers)");
  if (!ctx->supportsGraphics()) throw GpuError("rescan render: Vulkan device '" + ctx->deviceName() + "' has no graphics queue");

  const Aabb box = render::robustBounds(cloud.positions);
  if (box.empty()) throw IoError(o.input + ": no finite point to render");
  const render::Camera cam = render::fitCamera(rp.view, box, rp.width, rp.height);
  render::Image image = render::renderCloud(*ctx, cloud, colors, cam, rp);
  render::drawMoveArrows(image, cam, arrows);
  if (!o.no_text) render::annotate(image, title, legend);
  render::writePng(image, o.out);
  std::printf("picture     %s (%dx%d, %zu points, %s, %s view, %s)\n", o.out.c_str(), rp.width, rp.height, cloud.size(),
              std::string(render::colorModeName(mode)).c_str(), std::string(render::viewName(rp.view)).c_str(),
              ctx->deviceName().c_str());
}

}  // namespace

void addRenderCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("render", "Render a scan (PLY) or a model store's model completion to a PNG (Vulkan, offscreen)");
  auto o = std::make_shared<RenderOptions>();
  cmd->add_option("input", o->input, "A PLY scan, or a model store folder (renders its latest arrangement)")->required();
  cmd->add_option("--mode", o->mode, "Colours: rgb, instance, semantic, error (PLY + --truth), changes (model store)")
      ->check(CLI::IsMember({"rgb", "instance", "semantic", "error", "changes"}))
      ->capture_default_str();
  cmd->add_option("--view", o->view, "top (orthographic, ceiling cut) or three-quarter (perspective, near walls cut)")
      ->check(CLI::IsMember({"top", "three-quarter", "3/4"}))
      ->capture_default_str();
  cmd->add_option("--out", o->out, "PNG to write (atomically)")->required();
  cmd->add_option("--size", o->size, "Picture size WxH in pixels")->capture_default_str();
  addScanOptions(cmd, o->scan);
  cmd->add_option("--truth", o->truth, "Ground-truth PLY with the same points (for --mode error)");
  cmd->add_option("--step", o->step, "Model store: the arrangement of this step (default: the last)");
  cmd->add_option("--supersample", o->supersample, "Anti-aliasing: render at N x the size, 1..4")
      ->check(CLI::Range(1, 4))
      ->capture_default_str();
  cmd->add_option("--point-scale", o->point_scale, "Multiply every point's splat radius")->capture_default_str();
  cmd->add_flag("--no-text", o->no_text, "No title or legend on the picture");
  cmd->callback([o] { runRender(*o); });
}

}  // namespace rescan::cli
