#pragma once
// Offscreen Vulkan renderer for point clouds and triangle meshes (docs/render.md "Rendering"). Colour and
// depth attachments, graphics pipelines for point splats (a point sprite, or an indexed screen-space
// quad, per point, sized by the point's radius, cut to a disc) and for triangles, two-sided Lambert
// shading, read back into an Image.
// Needs a gpu::Context whose queue does graphics (supportsGraphics()); otherwise GpuError.
// Same input, same device: same bytes (no randomness, primitives drawn in input order).
#include <memory>
#include <span>

#include "engine/core/mesh.h"
#include "engine/core/point_cloud.h"
#include "render/camera.h"
#include "render/colors.h"
#include "render/image.h"

namespace rescan::gpu {
class Context;
}

namespace rescan::render {

struct RenderParams {
  int width = 1280;                    // output pixels
  int height = 960;                    // output pixels
  View view = View::kTopDown;          // for callers that fit the camera (CLI, renderStepPictures)
  ColorMode mode = ColorMode::kRgb;    // for callers that pick the colours (CLI, renderStepPictures)
  Rgb background{255, 255, 255};
  float point_size_scale = 1.0f;       // multiplies every point's radius (unitless)
  float default_radius = 0.01f;        // metres, for clouds without a radius attribute
  float min_splat_px = 0.75f;          // output pixels: smallest splat radius (far points never vanish)
  float max_splat_px = 40.f;           // output pixels: largest splat radius
  int supersample = 2;                 // 1..4: render at N x the size, box-filter down (anti-aliasing)
  bool point_sprites = true;           // points as sprites (gl_PointSize) where the device has largePoints
                                       // (much faster on lavapipe); false or unsupported: instanced quads
  bool shade = true;                   // Lambert shading from normals (points) / faces (meshes)
  float ambient = 0.4f;                // share of light that does not depend on the normal, [0, 1]
};

// Throws InvalidArgument naming the bad field (sizes outside 1..16384, supersample outside 1..4, ...).
void validate(const RenderParams& params);

// Caches the render pass, both pipelines, the attachments of the last size and the vertex buffers, so a
// run's many pictures pay the pipeline set-up once. Borrows `ctx` (must outlive the renderer). Not copyable.
// One frame at a time (not thread-safe).
class OffscreenRenderer {
 public:
  explicit OffscreenRenderer(gpu::Context& ctx);  // throws GpuError (no graphics queue, Vulkan failures)
  ~OffscreenRenderer();
  OffscreenRenderer(const OffscreenRenderer&) = delete;
  OffscreenRenderer& operator=(const OffscreenRenderer&) = delete;

  // `colors`: one per point (or vertex), or empty for rgbColors(). Points and triangles outside the
  // camera's cut-away planes are dropped. The camera's aspect must match params (width/height, within 1 %).
  // Throws InvalidArgument for mismatched sizes, non-finite positions or bad params; GpuError from Vulkan.
  Image renderCloud(const PointCloud& cloud, std::span<const Rgb> colors, const Camera& camera, const RenderParams& params);
  Image renderMesh(const TriangleMesh& mesh, std::span<const Rgb> colors, const Camera& camera, const RenderParams& params);
  // Both in one frame (depth-tested against each other). Either may be empty.
  Image render(const PointCloud& cloud, std::span<const Rgb> cloud_colors, const TriangleMesh& mesh,
               std::span<const Rgb> mesh_colors, const Camera& camera, const RenderParams& params);

  gpu::Context& context() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// One-shot forms (build a renderer per call: for a single picture).
Image renderCloud(gpu::Context& ctx, const PointCloud& cloud, std::span<const Rgb> colors, const Camera& camera,
                  const RenderParams& params);
Image renderMesh(gpu::Context& ctx, const TriangleMesh& mesh, std::span<const Rgb> colors, const Camera& camera,
                 const RenderParams& params);

}  // namespace rescan::render
