// Offscreen rendering with Vulkan graphics pipelines (docs/render.md "Rendering"). Per frame, in one
// submission: clear colour + depth, draw the mesh (indexed triangles), draw the points (point sprites, or
// indexed quads of 4 vertices per point where the device lacks largePoints), end the render pass
// (attachment -> TRANSFER_SRC), copy the colour image into a host-visible buffer, then make the copy
// visible to the host. Vertex data lives in host-visible buffers owned here (gpu::Buffer is
// storage-only); no descriptor sets, every per-frame constant is a push constant (render_layout.h).
#include "render/renderer.h"

#include <vulkan/vulkan.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "engine/core/error.h"
#include "engine/core/log.h"
#include "engine/gpu/context.h"
#include "engine/gpu/vk_check.h"
#include "shaders/render_mesh.frag.spv.h"
#include "shaders/render_mesh.vert.spv.h"
#include "shaders/render_points.frag.spv.h"
#include "shaders/render_points.vert.spv.h"
#include "shaders/render_sprites.frag.spv.h"
#include "shaders/render_sprites.vert.spv.h"
#include "shaders/shared/render_layout.h"

namespace rescan::render {

void validate(const RenderParams& p) {
  auto bad = [](const std::string& what) { throw InvalidArgument("RenderParams: " + what); };
  if (p.width < 1 || p.width > 16384 || p.height < 1 || p.height > 16384)
    bad("size " + std::to_string(p.width) + "x" + std::to_string(p.height) + " outside 1..16384");
  if (p.supersample < 1 || p.supersample > 4) bad("supersample " + std::to_string(p.supersample) + " outside 1..4");
  if (!(p.point_size_scale > 0.f) || !std::isfinite(p.point_size_scale)) bad("point_size_scale must be > 0");
  if (!(p.default_radius > 0.f) || !std::isfinite(p.default_radius)) bad("default_radius must be > 0");
  if (!(p.min_splat_px >= 0.f) || !(p.max_splat_px >= p.min_splat_px) || !std::isfinite(p.max_splat_px))
    bad("splat pixel range [" + std::to_string(p.min_splat_px) + ", " + std::to_string(p.max_splat_px) + "] is invalid");
  if (!(p.ambient >= 0.f && p.ambient <= 1.f)) bad("ambient " + std::to_string(p.ambient) + " outside [0, 1]");
}

namespace {

using layout::RenderPush;
using layout::RenderVertex;

constexpr VkFormat kColorFormat = VK_FORMAT_R8G8B8A8_UNORM;

// A host-visible, coherent, persistently mapped buffer (vertex / index / readback).
struct HostBuffer {
  VkDevice device = VK_NULL_HANDLE;
  VkBuffer buffer = VK_NULL_HANDLE;
  VkDeviceMemory memory = VK_NULL_HANDLE;
  VkDeviceSize size = 0;
  void* mapped = nullptr;

  void release() noexcept {
    if (device == VK_NULL_HANDLE) return;
    if (mapped != nullptr) vkUnmapMemory(device, memory);
    if (buffer != VK_NULL_HANDLE) vkDestroyBuffer(device, buffer, nullptr);
    if (memory != VK_NULL_HANDLE) vkFreeMemory(device, memory, nullptr);
    buffer = VK_NULL_HANDLE;
    memory = VK_NULL_HANDLE;
    mapped = nullptr;
    size = 0;
  }
  // Makes room for `bytes` (grows geometrically, never shrinks).
  void reserve(gpu::Context& ctx, VkDeviceSize bytes, VkBufferUsageFlags usage) {
    if (bytes <= size && buffer != VK_NULL_HANDLE) return;
    release();
    device = ctx.device();
    const VkDeviceSize want = std::max<VkDeviceSize>(bytes, 4096);
    const VkBufferCreateInfo bi{.sType = VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO, .size = want, .usage = usage,
                                .sharingMode = VK_SHARING_MODE_EXCLUSIVE};
    VK_CHECK(vkCreateBuffer(device, &bi, nullptr, &buffer));
    VkMemoryRequirements req{};
    vkGetBufferMemoryRequirements(device, buffer, &req);
    const VkMemoryAllocateInfo ai{.sType = VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO, .allocationSize = req.size,
                                  .memoryTypeIndex = ctx.findMemoryType(req.memoryTypeBits,
                                      VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT)};
    VK_CHECK(vkAllocateMemory(device, &ai, nullptr, &memory));
    VK_CHECK(vkBindBufferMemory(device, buffer, memory, 0));
    VK_CHECK(vkMapMemory(device, memory, 0, VK_WHOLE_SIZE, 0, &mapped));
    size = want;
  }
};

struct DeviceImage {
  VkDevice device = VK_NULL_HANDLE;
  VkImage image = VK_NULL_HANDLE;
  VkDeviceMemory memory = VK_NULL_HANDLE;
  VkImageView view = VK_NULL_HANDLE;
  void release() noexcept {
    if (device == VK_NULL_HANDLE) return;
    if (view != VK_NULL_HANDLE) vkDestroyImageView(device, view, nullptr);
    if (image != VK_NULL_HANDLE) vkDestroyImage(device, image, nullptr);
    if (memory != VK_NULL_HANDLE) vkFreeMemory(device, memory, nullptr);
    view = VK_NULL_HANDLE;
    image = VK_NULL_HANDLE;
    memory = VK_NULL_HANDLE;
  }
  void create(gpu::Context& ctx, int w, int h, VkFormat format, VkImageUsageFlags usage, VkImageAspectFlags aspect) {
    release();
    device = ctx.device();
    const VkImageCreateInfo ii{.sType = VK_STRUCTURE_TYPE_IMAGE_CREATE_INFO, .imageType = VK_IMAGE_TYPE_2D, .format = format,
                               .extent = {static_cast<std::uint32_t>(w), static_cast<std::uint32_t>(h), 1}, .mipLevels = 1,
                               .arrayLayers = 1, .samples = VK_SAMPLE_COUNT_1_BIT, .tiling = VK_IMAGE_TILING_OPTIMAL,
                               .usage = usage, .sharingMode = VK_SHARING_MODE_EXCLUSIVE,
                               .initialLayout = VK_IMAGE_LAYOUT_UNDEFINED};
    VK_CHECK(vkCreateImage(device, &ii, nullptr, &image));
    VkMemoryRequirements req{};
    vkGetImageMemoryRequirements(device, image, &req);
    const VkMemoryAllocateInfo ai{.sType = VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO, .allocationSize = req.size,
                                  .memoryTypeIndex = ctx.findMemoryType(req.memoryTypeBits, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT)};
    VK_CHECK(vkAllocateMemory(device, &ai, nullptr, &memory));
    VK_CHECK(vkBindImageMemory(device, image, memory, 0));
    const VkImageViewCreateInfo vi{.sType = VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO, .image = image,
                                   .viewType = VK_IMAGE_VIEW_TYPE_2D, .format = format,
                                   .subresourceRange = {aspect, 0, 1, 0, 1}};
    VK_CHECK(vkCreateImageView(device, &vi, nullptr, &view));
  }
};

VkFormat pickDepthFormat(VkPhysicalDevice phys) {
  for (VkFormat f : {VK_FORMAT_D32_SFLOAT, VK_FORMAT_X8_D24_UNORM_PACK32, VK_FORMAT_D24_UNORM_S8_UINT, VK_FORMAT_D16_UNORM}) {
    VkFormatProperties fp{};
    vkGetPhysicalDeviceFormatProperties(phys, f, &fp);
    if (fp.optimalTilingFeatures & VK_FORMAT_FEATURE_DEPTH_STENCIL_ATTACHMENT_BIT) return f;
  }
  throw GpuError("OffscreenRenderer: the device offers no depth attachment format");
}

RenderVertex vertexOf(const Vec3f& p, const Vec3f* n, Rgb c, float radius) {
  RenderVertex v{};
  v.position[0] = p.x();
  v.position[1] = p.y();
  v.position[2] = p.z();
  if (n != nullptr && n->allFinite()) {
    v.normal[0] = n->x();
    v.normal[1] = n->y();
    v.normal[2] = n->z();
  }
  v.rgba[0] = c[0];
  v.rgba[1] = c[1];
  v.rgba[2] = c[2];
  v.rgba[3] = 255;
  v.radius = radius;
  return v;
}

layout::Mat4 toLayout(const Mat4f& m) {
  layout::Mat4 out{};
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) out.m[c * 4 + r] = m(r, c);
  return out;
}

// Throws InvalidArgument for inconsistent inputs: colour counts, non-finite coordinates, a camera fitted
// for another aspect ratio or with non-finite matrices (params are validated too).
void checkFrameInput(const PointCloud& cloud, std::span<const Rgb> cloud_colors, const TriangleMesh& mesh,
                     std::span<const Rgb> mesh_colors, const Camera& camera, const RenderParams& params) {
  validate(params);
  cloud.validate("OffscreenRenderer: cloud");
  mesh.validate("OffscreenRenderer: mesh");
  if (!cloud_colors.empty() && cloud_colors.size() != cloud.size())
    throw InvalidArgument("OffscreenRenderer: " + std::to_string(cloud_colors.size()) + " colours for " +
                          std::to_string(cloud.size()) + " points");
  if (!mesh_colors.empty() && mesh_colors.size() != mesh.vertices.size())
    throw InvalidArgument("OffscreenRenderer: " + std::to_string(mesh_colors.size()) + " colours for " +
                          std::to_string(mesh.vertices.size()) + " mesh vertices");
  if (const std::int64_t bad = firstNonFinite(cloud); bad >= 0)
    throw InvalidArgument("OffscreenRenderer: point " + std::to_string(bad) + " has a non-finite coordinate");
  if (const std::int64_t bad = firstNonFinite(mesh.vertices); bad >= 0)
    throw InvalidArgument("OffscreenRenderer: mesh vertex " + std::to_string(bad) + " has a non-finite coordinate");
  if (camera.width <= 0 || camera.height <= 0 ||
      std::abs(static_cast<double>(camera.width) * params.height / (static_cast<double>(camera.height) * params.width) - 1.0) > 0.01)
    throw InvalidArgument("OffscreenRenderer: camera fitted for " + std::to_string(camera.width) + "x" +
                          std::to_string(camera.height) + " but the picture is " + std::to_string(params.width) + "x" +
                          std::to_string(params.height) + " (aspect differs)");
  if (!camera.viewProj().allFinite()) throw InvalidArgument("OffscreenRenderer: camera matrices are not finite");
}

// The points the camera keeps (cut-away applied on the host: deterministic, input order kept), each with its
// colour and splat radius.
std::vector<RenderVertex> pointVertices(const PointCloud& cloud, std::span<const Rgb> cloud_colors, const Camera& camera,
                                        const RenderParams& params) {
  std::vector<RenderVertex> points;
  points.reserve(cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Vec3f& p = cloud.positions[i];
    if (!camera.keeps(p)) continue;
    float r = cloud.hasRadius() ? cloud.radius[i] : params.default_radius;
    if (!(r > 0.f) || !std::isfinite(r)) r = params.default_radius;
    const Rgb c = cloud_colors.empty() ? (cloud.hasColors() ? cloud.colors[i] : kDefaultPointColor) : cloud_colors[i];
    points.push_back(vertexOf(p, cloud.hasNormals() ? &cloud.normals[i] : nullptr, c, r * params.point_size_scale));
  }
  return points;
}

// A mesh's vertices (all of them) and the indices of the triangles the camera keeps whole.
struct MeshDraw {
  std::vector<RenderVertex> vertices;
  std::vector<std::uint32_t> indices;
};

MeshDraw meshDraw(const TriangleMesh& mesh, std::span<const Rgb> mesh_colors, const Camera& camera) {
  MeshDraw d;
  if (mesh.empty()) return d;
  d.vertices.reserve(mesh.vertices.size());
  const PointCloud& v = mesh.vertices;
  for (std::size_t i = 0; i < v.size(); ++i) {
    const Rgb c = mesh_colors.empty() ? (v.hasColors() ? v.colors[i] : kDefaultPointColor) : mesh_colors[i];
    d.vertices.push_back(vertexOf(v.positions[i], nullptr, c, 0.f));
  }
  d.indices.reserve(mesh.faces.size() * 3);
  for (const auto& f : mesh.faces)
    if (camera.keeps(v.positions[f[0]]) && camera.keeps(v.positions[f[1]]) && camera.keeps(v.positions[f[2]]))
      d.indices.insert(d.indices.end(), {f[0], f[1], f[2]});
  return d;
}

// Push constants of the points' draw for a w x h target supersampled ss times. With `sprites`, splats are
// also limited by the device's largest point sprite, `max_point_size` pixels (a diameter).
RenderPush pointPush(const Camera& camera, const RenderParams& params, int ss, int w, int h, bool sprites,
                     float max_point_size, bool has_normals) {
  RenderPush push{};
  push.view_proj = toLayout(camera.viewProj());
  Vec3f light = (-camera.forward.normalized() + Vec3f(0.3f, 0.8f, 0.2f)).normalized();
  push.light = {light.x(), light.y(), light.z(), params.ambient};
  const float ppm = std::abs(camera.proj(1, 1)) * 0.5f * static_cast<float>(h);
  float max_px = params.max_splat_px * static_cast<float>(ss);
  if (sprites) max_px = std::min(max_px, 0.5f * max_point_size);  // gl_PointSize is a diameter
  const float min_px = std::min(params.min_splat_px * static_cast<float>(ss), max_px);
  push.splat = {ppm, min_px, max_px, params.shade && has_normals ? 1.f : 0.f};
  push.viewport = {2.f / static_cast<float>(w), 2.f / static_cast<float>(h), 0.f, 0.f};
  return push;
}

}  // namespace

struct OffscreenRenderer::Impl {
  gpu::Context& ctx;
  VkDevice device = VK_NULL_HANDLE;
  VkFormat depth_format = VK_FORMAT_UNDEFINED;
  VkRenderPass render_pass = VK_NULL_HANDLE;
  VkPipelineLayout layout = VK_NULL_HANDLE;
  VkPipeline points_pipeline = VK_NULL_HANDLE;   // instanced quads
  VkPipeline sprites_pipeline = VK_NULL_HANDLE;  // point sprites (only with largePoints)
  VkPipeline mesh_pipeline = VK_NULL_HANDLE;
  float max_point_size = 1.f;                    // pixels (limits.pointSizeRange[1]) when sprites exist
  // Attachments of the current size.
  int fb_width = 0, fb_height = 0;
  DeviceImage color, depth;
  VkFramebuffer framebuffer = VK_NULL_HANDLE;
  HostBuffer readback, point_vertices, quad_indices, mesh_vertices, mesh_indices;
  std::size_t quad_index_points = 0;  // points the quad index buffer covers

  explicit Impl(gpu::Context& c) : ctx(c), device(c.device()) {
    if (!ctx.supportsGraphics())
      throw GpuError("OffscreenRenderer: device '" + ctx.deviceName() + "' has no graphics queue");
    try {
      depth_format = pickDepthFormat(ctx.physicalDevice());
      createRenderPass();
      createPipelines();
    } catch (...) {
      destroy();
      throw;
    }
  }
  ~Impl() { destroy(); }

  void destroy() noexcept {
    if (device == VK_NULL_HANDLE) return;
    vkDeviceWaitIdle(device);
    releaseTargets();
    readback.release();
    point_vertices.release();
    quad_indices.release();
    mesh_vertices.release();
    mesh_indices.release();
    if (points_pipeline != VK_NULL_HANDLE) vkDestroyPipeline(device, points_pipeline, nullptr);
    if (sprites_pipeline != VK_NULL_HANDLE) vkDestroyPipeline(device, sprites_pipeline, nullptr);
    if (mesh_pipeline != VK_NULL_HANDLE) vkDestroyPipeline(device, mesh_pipeline, nullptr);
    if (layout != VK_NULL_HANDLE) vkDestroyPipelineLayout(device, layout, nullptr);
    if (render_pass != VK_NULL_HANDLE) vkDestroyRenderPass(device, render_pass, nullptr);
    points_pipeline = sprites_pipeline = mesh_pipeline = VK_NULL_HANDLE;
    layout = VK_NULL_HANDLE;
    render_pass = VK_NULL_HANDLE;
    device = VK_NULL_HANDLE;
  }

  void releaseTargets() noexcept {
    if (framebuffer != VK_NULL_HANDLE) vkDestroyFramebuffer(device, framebuffer, nullptr);
    framebuffer = VK_NULL_HANDLE;
    color.release();
    depth.release();
    fb_width = fb_height = 0;
  }

  void createRenderPass() {
    const VkAttachmentDescription att[2] = {
        {.format = kColorFormat, .samples = VK_SAMPLE_COUNT_1_BIT, .loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR,
         .storeOp = VK_ATTACHMENT_STORE_OP_STORE, .stencilLoadOp = VK_ATTACHMENT_LOAD_OP_DONT_CARE,
         .stencilStoreOp = VK_ATTACHMENT_STORE_OP_DONT_CARE, .initialLayout = VK_IMAGE_LAYOUT_UNDEFINED,
         .finalLayout = VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL},
        {.format = depth_format, .samples = VK_SAMPLE_COUNT_1_BIT, .loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR,
         .storeOp = VK_ATTACHMENT_STORE_OP_DONT_CARE, .stencilLoadOp = VK_ATTACHMENT_LOAD_OP_DONT_CARE,
         .stencilStoreOp = VK_ATTACHMENT_STORE_OP_DONT_CARE, .initialLayout = VK_IMAGE_LAYOUT_UNDEFINED,
         .finalLayout = VK_IMAGE_LAYOUT_DEPTH_STENCIL_ATTACHMENT_OPTIMAL}};
    const VkAttachmentReference color_ref{0, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL};
    const VkAttachmentReference depth_ref{1, VK_IMAGE_LAYOUT_DEPTH_STENCIL_ATTACHMENT_OPTIMAL};
    const VkSubpassDescription sub{.pipelineBindPoint = VK_PIPELINE_BIND_POINT_GRAPHICS, .colorAttachmentCount = 1,
                                   .pColorAttachments = &color_ref, .pDepthStencilAttachment = &depth_ref};
    // Intent: the previous frame's copy out of the colour image finishes before this frame clears it, and
    // this frame's colour writes finish before the copy to the readback buffer.
    const VkSubpassDependency deps[2] = {
        {.srcSubpass = VK_SUBPASS_EXTERNAL, .dstSubpass = 0,
         .srcStageMask = VK_PIPELINE_STAGE_TRANSFER_BIT | VK_PIPELINE_STAGE_LATE_FRAGMENT_TESTS_BIT,
         .dstStageMask = VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT | VK_PIPELINE_STAGE_EARLY_FRAGMENT_TESTS_BIT,
         .srcAccessMask = VK_ACCESS_TRANSFER_READ_BIT | VK_ACCESS_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT,
         .dstAccessMask = VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT | VK_ACCESS_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT |
                          VK_ACCESS_DEPTH_STENCIL_ATTACHMENT_READ_BIT},
        {.srcSubpass = 0, .dstSubpass = VK_SUBPASS_EXTERNAL, .srcStageMask = VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT,
         .dstStageMask = VK_PIPELINE_STAGE_TRANSFER_BIT, .srcAccessMask = VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT,
         .dstAccessMask = VK_ACCESS_TRANSFER_READ_BIT}};
    const VkRenderPassCreateInfo ci{.sType = VK_STRUCTURE_TYPE_RENDER_PASS_CREATE_INFO, .attachmentCount = 2,
                                    .pAttachments = att, .subpassCount = 1, .pSubpasses = &sub, .dependencyCount = 2,
                                    .pDependencies = deps};
    VK_CHECK(vkCreateRenderPass(device, &ci, nullptr, &render_pass));
  }

  VkShaderModule module(std::span<const std::uint32_t> code) {
    const VkShaderModuleCreateInfo ci{.sType = VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO, .codeSize = code.size_bytes(),
                                      .pCode = code.data()};
    VkShaderModule m = VK_NULL_HANDLE;
    VK_CHECK(vkCreateShaderModule(device, &ci, nullptr, &m));
    return m;
  }

  enum class Kind { kQuads, kSprites, kMesh };
  VkPipeline pipeline(std::span<const std::uint32_t> vert, std::span<const std::uint32_t> frag, Kind kind) {
    const bool points = kind != Kind::kMesh;
    VkShaderModule vm = module(vert), fm = VK_NULL_HANDLE;
    VkPipeline p = VK_NULL_HANDLE;
    try {
      fm = module(frag);
      const VkPipelineShaderStageCreateInfo stages[2] = {
          {.sType = VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO, .stage = VK_SHADER_STAGE_VERTEX_BIT, .module = vm, .pName = "main"},
          {.sType = VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO, .stage = VK_SHADER_STAGE_FRAGMENT_BIT, .module = fm, .pName = "main"}};
      const VkVertexInputBindingDescription binding{0, sizeof(RenderVertex),
                                                    VK_VERTEX_INPUT_RATE_VERTEX};
      std::vector<VkVertexInputAttributeDescription> attrs = {
          {RENDER_LOC_POSITION, 0, VK_FORMAT_R32G32B32_SFLOAT, offsetof(RenderVertex, position)},
          {RENDER_LOC_COLOR, 0, VK_FORMAT_R8G8B8A8_UNORM, offsetof(RenderVertex, rgba)}};
      if (points) {
        attrs.push_back({RENDER_LOC_NORMAL, 0, VK_FORMAT_R32G32B32_SFLOAT, offsetof(RenderVertex, normal)});
        attrs.push_back({RENDER_LOC_RADIUS, 0, VK_FORMAT_R32_SFLOAT, offsetof(RenderVertex, radius)});
      }
      const VkPipelineVertexInputStateCreateInfo vin{.sType = VK_STRUCTURE_TYPE_PIPELINE_VERTEX_INPUT_STATE_CREATE_INFO,
                                                     .vertexBindingDescriptionCount = 1, .pVertexBindingDescriptions = &binding,
                                                     .vertexAttributeDescriptionCount = static_cast<std::uint32_t>(attrs.size()),
                                                     .pVertexAttributeDescriptions = attrs.data()};
      const VkPipelineInputAssemblyStateCreateInfo ia{.sType = VK_STRUCTURE_TYPE_PIPELINE_INPUT_ASSEMBLY_STATE_CREATE_INFO,
                                                      .topology = kind == Kind::kSprites ? VK_PRIMITIVE_TOPOLOGY_POINT_LIST
                                                                                         : VK_PRIMITIVE_TOPOLOGY_TRIANGLE_LIST};
      const VkPipelineViewportStateCreateInfo vp{.sType = VK_STRUCTURE_TYPE_PIPELINE_VIEWPORT_STATE_CREATE_INFO,
                                                 .viewportCount = 1, .scissorCount = 1};
      const VkPipelineRasterizationStateCreateInfo rs{.sType = VK_STRUCTURE_TYPE_PIPELINE_RASTERIZATION_STATE_CREATE_INFO,
                                                      .polygonMode = VK_POLYGON_MODE_FILL, .cullMode = VK_CULL_MODE_NONE,
                                                      .frontFace = VK_FRONT_FACE_COUNTER_CLOCKWISE, .lineWidth = 1.f};
      const VkPipelineMultisampleStateCreateInfo ms{.sType = VK_STRUCTURE_TYPE_PIPELINE_MULTISAMPLE_STATE_CREATE_INFO,
                                                    .rasterizationSamples = VK_SAMPLE_COUNT_1_BIT};
      const VkPipelineDepthStencilStateCreateInfo ds{.sType = VK_STRUCTURE_TYPE_PIPELINE_DEPTH_STENCIL_STATE_CREATE_INFO,
                                                     .depthTestEnable = VK_TRUE, .depthWriteEnable = VK_TRUE,
                                                     .depthCompareOp = VK_COMPARE_OP_LESS};
      const VkPipelineColorBlendAttachmentState blend{.blendEnable = VK_FALSE, .colorWriteMask = 0xF};
      const VkPipelineColorBlendStateCreateInfo cb{.sType = VK_STRUCTURE_TYPE_PIPELINE_COLOR_BLEND_STATE_CREATE_INFO,
                                                   .attachmentCount = 1, .pAttachments = &blend};
      const VkDynamicState dyn[2] = {VK_DYNAMIC_STATE_VIEWPORT, VK_DYNAMIC_STATE_SCISSOR};
      const VkPipelineDynamicStateCreateInfo dy{.sType = VK_STRUCTURE_TYPE_PIPELINE_DYNAMIC_STATE_CREATE_INFO,
                                                .dynamicStateCount = 2, .pDynamicStates = dyn};
      const VkGraphicsPipelineCreateInfo ci{.sType = VK_STRUCTURE_TYPE_GRAPHICS_PIPELINE_CREATE_INFO, .stageCount = 2,
                                            .pStages = stages, .pVertexInputState = &vin, .pInputAssemblyState = &ia,
                                            .pViewportState = &vp, .pRasterizationState = &rs, .pMultisampleState = &ms,
                                            .pDepthStencilState = &ds, .pColorBlendState = &cb, .pDynamicState = &dy,
                                            .layout = layout, .renderPass = render_pass, .subpass = 0};
      VK_CHECK(vkCreateGraphicsPipelines(device, ctx.pipelineCache(), 1, &ci, nullptr, &p));
    } catch (...) {
      vkDestroyShaderModule(device, vm, nullptr);
      if (fm != VK_NULL_HANDLE) vkDestroyShaderModule(device, fm, nullptr);
      throw;
    }
    vkDestroyShaderModule(device, vm, nullptr);
    vkDestroyShaderModule(device, fm, nullptr);
    return p;
  }

  void createPipelines() {
    const VkPushConstantRange range{VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, 0, sizeof(RenderPush)};
    const VkPipelineLayoutCreateInfo li{.sType = VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO, .pushConstantRangeCount = 1,
                                        .pPushConstantRanges = &range};
    VK_CHECK(vkCreatePipelineLayout(device, &li, nullptr, &layout));
    points_pipeline = pipeline(kRenderPointsVertSpv, kRenderPointsFragSpv, Kind::kQuads);
    mesh_pipeline = pipeline(kRenderMeshVertSpv, kRenderMeshFragSpv, Kind::kMesh);
    // The context enables largePoints wherever the device supports it (engine/gpu/context.cpp).
    VkPhysicalDeviceFeatures features{};
    vkGetPhysicalDeviceFeatures(ctx.physicalDevice(), &features);
    const float max_size = ctx.properties().limits.pointSizeRange[1];
    if (features.largePoints && max_size >= 16.f) {
      sprites_pipeline = pipeline(kRenderSpritesVertSpv, kRenderSpritesFragSpv, Kind::kSprites);
      max_point_size = max_size;
    }
  }

  void ensureTargets(int w, int h) {
    if (w == fb_width && h == fb_height && framebuffer != VK_NULL_HANDLE) return;
    releaseTargets();
    color.create(ctx, w, h, kColorFormat, VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT,
                 VK_IMAGE_ASPECT_COLOR_BIT);
    depth.create(ctx, w, h, depth_format, VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT, VK_IMAGE_ASPECT_DEPTH_BIT);
    const VkImageView views[2] = {color.view, depth.view};
    const VkFramebufferCreateInfo fi{.sType = VK_STRUCTURE_TYPE_FRAMEBUFFER_CREATE_INFO, .renderPass = render_pass,
                                     .attachmentCount = 2, .pAttachments = views, .width = static_cast<std::uint32_t>(w),
                                     .height = static_cast<std::uint32_t>(h), .layers = 1};
    VK_CHECK(vkCreateFramebuffer(device, &fi, nullptr, &framebuffer));
    fb_width = w;
    fb_height = h;
  }

  Image frame(const PointCloud& cloud, std::span<const Rgb> cloud_colors, const TriangleMesh& mesh,
              std::span<const Rgb> mesh_colors, const Camera& camera, const RenderParams& params);
  int supersampleFactor(const RenderParams& params) const;
  void upload(const std::vector<RenderVertex>& points, bool sprites, const MeshDraw& mesh);
  void record(VkCommandBuffer cmd, int w, int h, const RenderParams& params, std::size_t points, bool sprites,
              std::size_t mesh_index_count, const RenderPush& push, const RenderPush& mesh_push) const;
};

// Supersampling factor that the device's framebuffer limits allow.
int OffscreenRenderer::Impl::supersampleFactor(const RenderParams& params) const {
  const VkPhysicalDeviceLimits& lim = ctx.properties().limits;
  const auto max_w = static_cast<int>(std::min(lim.maxFramebufferWidth, lim.maxImageDimension2D));
  const auto max_h = static_cast<int>(std::min(lim.maxFramebufferHeight, lim.maxImageDimension2D));
  int ss = params.supersample;
  while (ss > 1 && (params.width * ss > max_w || params.height * ss > max_h)) --ss;
  if (params.width > max_w || params.height > max_h)
    throw InvalidArgument("OffscreenRenderer: " + std::to_string(params.width) + "x" + std::to_string(params.height) +
                          " exceeds the device's framebuffer limit " + std::to_string(max_w) + "x" + std::to_string(max_h));
  return ss;
}

// Copies the frame's vertex and index data into the host-visible buffers (grown as needed).
void OffscreenRenderer::Impl::upload(const std::vector<RenderVertex>& points, bool sprites, const MeshDraw& mesh) {
  if (!points.empty() && sprites) {
    point_vertices.reserve(ctx, points.size() * sizeof(RenderVertex), VK_BUFFER_USAGE_VERTEX_BUFFER_BIT);
    std::memcpy(point_vertices.mapped, points.data(), points.size() * sizeof(RenderVertex));
  } else if (!points.empty()) {
    // Quads: each point's vertex 4 times (corner = gl_VertexIndex & 3), two triangles per point from a
    // shared index buffer (indexed, not instanced: lavapipe runs instances one by one).
    if (points.size() > 0x3FFFFFFFull) throw InvalidArgument("OffscreenRenderer: more than 2^30 points");
    point_vertices.reserve(ctx, points.size() * 4 * sizeof(RenderVertex), VK_BUFFER_USAGE_VERTEX_BUFFER_BIT);
    auto* dst = static_cast<RenderVertex*>(point_vertices.mapped);
    for (std::size_t i = 0; i < points.size(); ++i)
      for (int k = 0; k < 4; ++k) dst[i * 4 + static_cast<std::size_t>(k)] = points[i];
    if (quad_index_points < points.size()) {
      quad_indices.reserve(ctx, points.size() * 6 * sizeof(std::uint32_t), VK_BUFFER_USAGE_INDEX_BUFFER_BIT);
      auto* idx = static_cast<std::uint32_t*>(quad_indices.mapped);
      for (std::size_t i = 0; i < points.size(); ++i) {
        const auto b = static_cast<std::uint32_t>(i * 4);
        const std::uint32_t q[6] = {b, b + 1, b + 2, b + 2, b + 1, b + 3};
        std::memcpy(idx + i * 6, q, sizeof q);
      }
      quad_index_points = points.size();
    }
  }
  if (!mesh.indices.empty()) {
    mesh_vertices.reserve(ctx, mesh.vertices.size() * sizeof(RenderVertex), VK_BUFFER_USAGE_VERTEX_BUFFER_BIT);
    std::memcpy(mesh_vertices.mapped, mesh.vertices.data(), mesh.vertices.size() * sizeof(RenderVertex));
    mesh_indices.reserve(ctx, mesh.indices.size() * sizeof(std::uint32_t), VK_BUFFER_USAGE_INDEX_BUFFER_BIT);
    std::memcpy(mesh_indices.mapped, mesh.indices.data(), mesh.indices.size() * sizeof(std::uint32_t));
  }
}

// The frame's commands: clear, mesh, points, end of the render pass, copy of the colour image into the
// readback buffer, and the barrier that makes the copy visible to the host.
void OffscreenRenderer::Impl::record(VkCommandBuffer cmd, int w, int h, const RenderParams& params, std::size_t points,
                                     bool sprites, std::size_t mesh_index_count, const RenderPush& push,
                                     const RenderPush& mesh_push) const {
  VkClearValue clears[2]{};
  clears[0].color = {{params.background[0] / 255.f, params.background[1] / 255.f, params.background[2] / 255.f, 1.f}};
  clears[1].depthStencil = {1.f, 0};
  const VkRenderPassBeginInfo rb{.sType = VK_STRUCTURE_TYPE_RENDER_PASS_BEGIN_INFO, .renderPass = render_pass,
                                 .framebuffer = framebuffer,
                                 .renderArea = {{0, 0}, {static_cast<std::uint32_t>(w), static_cast<std::uint32_t>(h)}},
                                 .clearValueCount = 2, .pClearValues = clears};
  vkCmdBeginRenderPass(cmd, &rb, VK_SUBPASS_CONTENTS_INLINE);
  const VkViewport viewport{0.f, 0.f, static_cast<float>(w), static_cast<float>(h), 0.f, 1.f};
  const VkRect2D scissor{{0, 0}, {static_cast<std::uint32_t>(w), static_cast<std::uint32_t>(h)}};
  vkCmdSetViewport(cmd, 0, 1, &viewport);
  vkCmdSetScissor(cmd, 0, 1, &scissor);
  const VkDeviceSize zero = 0;
  if (mesh_index_count > 0) {
    vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, mesh_pipeline);
    vkCmdPushConstants(cmd, layout, VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, 0, sizeof(RenderPush), &mesh_push);
    vkCmdBindVertexBuffers(cmd, 0, 1, &mesh_vertices.buffer, &zero);
    vkCmdBindIndexBuffer(cmd, mesh_indices.buffer, 0, VK_INDEX_TYPE_UINT32);
    vkCmdDrawIndexed(cmd, static_cast<std::uint32_t>(mesh_index_count), 1, 0, 0, 0);
  }
  if (points > 0) {
    vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, sprites ? sprites_pipeline : points_pipeline);
    vkCmdPushConstants(cmd, layout, VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, 0, sizeof(RenderPush), &push);
    vkCmdBindVertexBuffers(cmd, 0, 1, &point_vertices.buffer, &zero);
    if (sprites) {
      vkCmdDraw(cmd, static_cast<std::uint32_t>(points), 1, 0, 0);
    } else {
      vkCmdBindIndexBuffer(cmd, quad_indices.buffer, 0, VK_INDEX_TYPE_UINT32);
      vkCmdDrawIndexed(cmd, static_cast<std::uint32_t>(points * 6), 1, 0, 0, 0);
    }
  }
  vkCmdEndRenderPass(cmd);
  // The render pass left the colour image in TRANSFER_SRC_OPTIMAL (its final layout).
  const VkBufferImageCopy region{.bufferOffset = 0, .bufferRowLength = 0, .bufferImageHeight = 0,
                                 .imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1}, .imageOffset = {0, 0, 0},
                                 .imageExtent = {static_cast<std::uint32_t>(w), static_cast<std::uint32_t>(h), 1}};
  vkCmdCopyImageToBuffer(cmd, color.image, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, readback.buffer, 1, &region);
  // Intent: the copy's writes are visible to the host once the fence signals.
  const VkMemoryBarrier mb{.sType = VK_STRUCTURE_TYPE_MEMORY_BARRIER, .srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT,
                           .dstAccessMask = VK_ACCESS_HOST_READ_BIT};
  vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_HOST_BIT, 0, 1, &mb, 0, nullptr, 0, nullptr);
}

Image OffscreenRenderer::Impl::frame(const PointCloud& cloud, std::span<const Rgb> cloud_colors, const TriangleMesh& mesh,
                                     std::span<const Rgb> mesh_colors, const Camera& camera, const RenderParams& params) {
  checkFrameInput(cloud, cloud_colors, mesh, mesh_colors, camera, params);
  const int ss = supersampleFactor(params);
  const int w = params.width * ss, h = params.height * ss;

  const std::vector<RenderVertex> points = pointVertices(cloud, cloud_colors, camera, params);
  const MeshDraw mdraw = meshDraw(mesh, mesh_colors, camera);
  if (points.size() > 0xFFFFFFFFull || mdraw.indices.size() > 0xFFFFFFFFull)
    throw InvalidArgument("OffscreenRenderer: more than 2^32 points or indices");

  ensureTargets(w, h);
  const VkDeviceSize image_bytes = static_cast<VkDeviceSize>(w) * static_cast<VkDeviceSize>(h) * 4;
  readback.reserve(ctx, image_bytes, VK_BUFFER_USAGE_TRANSFER_DST_BIT);
  const bool sprites = params.point_sprites && sprites_pipeline != VK_NULL_HANDLE;
  upload(points, sprites, mdraw);

  const RenderPush push = pointPush(camera, params, ss, w, h, sprites, max_point_size, cloud.hasNormals());
  RenderPush mesh_push = push;
  mesh_push.splat.w = params.shade ? 1.f : 0.f;
  ctx.submit([&](VkCommandBuffer cmd) {
    record(cmd, w, h, params, points.size(), sprites, mdraw.indices.size(), push, mesh_push);
  });

  Image big;
  big.width = w;
  big.height = h;
  big.rgba.resize(static_cast<std::size_t>(image_bytes));
  std::memcpy(big.rgba.data(), readback.mapped, big.rgba.size());
  return ss == 1 ? big : resized(big, params.width, params.height);
}

OffscreenRenderer::OffscreenRenderer(gpu::Context& ctx) : impl_(std::make_unique<Impl>(ctx)) {}
OffscreenRenderer::~OffscreenRenderer() = default;
gpu::Context& OffscreenRenderer::context() const { return impl_->ctx; }

Image OffscreenRenderer::renderCloud(const PointCloud& cloud, std::span<const Rgb> colors, const Camera& camera,
                                     const RenderParams& params) {
  return impl_->frame(cloud, colors, TriangleMesh{}, {}, camera, params);
}

Image OffscreenRenderer::renderMesh(const TriangleMesh& mesh, std::span<const Rgb> colors, const Camera& camera,
                                    const RenderParams& params) {
  return impl_->frame(PointCloud{}, {}, mesh, colors, camera, params);
}

Image OffscreenRenderer::render(const PointCloud& cloud, std::span<const Rgb> cloud_colors, const TriangleMesh& mesh,
                                std::span<const Rgb> mesh_colors, const Camera& camera, const RenderParams& params) {
  return impl_->frame(cloud, cloud_colors, mesh, mesh_colors, camera, params);
}

Image renderCloud(gpu::Context& ctx, const PointCloud& cloud, std::span<const Rgb> colors, const Camera& camera,
                  const RenderParams& params) {
  OffscreenRenderer r(ctx);
  return r.renderCloud(cloud, colors, camera, params);
}

Image renderMesh(gpu::Context& ctx, const TriangleMesh& mesh, std::span<const Rgb> colors, const Camera& camera,
                 const RenderParams& params) {
  OffscreenRenderer r(ctx);
  return r.renderMesh(mesh, colors, camera, params);
}

}  // namespace rescan::render
