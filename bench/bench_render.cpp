// Offscreen rendering (docs/render.md): frame time for 1 M points and 1 M triangles at 1280x960, and all the
// pictures of one step of a paper-preset-sized scene (~500 k points). Prints the Vulkan device.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdio>
#include <memory>

#include "engine/core/random.h"
#include "engine/gpu/context.h"
#include "render/camera.h"
#include "render/renderer.h"
#include "render/step_pictures.h"

namespace {

using namespace rescan;

gpu::Context* context() {
  static std::unique_ptr<gpu::Context> ctx = [] {
    auto c = gpu::openContext(gpu::DeviceKind::kAuto);
    std::fprintf(stderr, "bench_render: device %s\n", c ? c->deviceName().c_str() : "(none)");
    return c;
  }();
  return ctx.get();
}

render::OffscreenRenderer* renderer() {
  static std::unique_ptr<render::OffscreenRenderer> r =
      context() && context()->supportsGraphics() ? std::make_unique<render::OffscreenRenderer>(*context()) : nullptr;
  return r.get();
}

// A 6 x 2.7 x 5 m room (floor, four walls, ceiling) with 24 box "furniture" objects, `n` points on the
// surfaces, 1 cm radius, normals, colours, classes and instance ids.
PointCloud syntheticRoom(std::size_t n, std::uint64_t seed) {
  Rng rng(seed);
  struct Box {
    Vec3f lo, hi;
    std::int32_t cls, inst;
  };
  std::vector<Box> boxes = {{{0, -0.02f, 0}, {6, 0, 5}, 2, 0}, {{0, 2.7f, 0}, {6, 2.72f, 5}, 22, 1},
                            {{-0.02f, 0, 0}, {0, 2.7f, 5}, 1, 2}, {{6, 0, 0}, {6.02f, 2.7f, 5}, 1, 3},
                            {{0, 0, -0.02f}, {6, 2.7f, 0}, 1, 4}, {{0, 0, 5}, {6, 2.7f, 5.02f}, 1, 5}};
  for (int i = 0; i < 24; ++i) {
    const float x = static_cast<float>(rng.uniform(0.3, 5.2)), z = static_cast<float>(rng.uniform(0.3, 4.2));
    const float w = static_cast<float>(rng.uniform(0.3, 0.8)), h = static_cast<float>(rng.uniform(0.4, 1.2));
    boxes.push_back({{x, 0, z}, {x + w, h, z + w}, 5 + i % 5, 6 + i});
  }
  PointCloud c;
  c.reserve(n);
  c.normals.reserve(n);
  c.colors.reserve(n);
  c.radius.reserve(n);
  c.class_id.reserve(n);
  c.instance_id.reserve(n);
  // Faces chosen in proportion to their area: a uniform density like a fused scan (~1 cm spacing at 1 M).
  std::vector<double> cum;
  double total = 0.0;
  for (const Box& b : boxes)
    for (int face = 0; face < 6; ++face) {
      const Vec3f s = b.hi - b.lo;
      const int axis = face / 2;
      total += static_cast<double>(s[(axis + 1) % 3]) * static_cast<double>(s[(axis + 2) % 3]);
      cum.push_back(total);
    }
  for (std::size_t i = 0; i < n; ++i) {
    const auto pick = static_cast<std::size_t>(std::lower_bound(cum.begin(), cum.end(), rng.uniform() * total) - cum.begin());
    const Box& b = boxes[std::min(pick / 6, boxes.size() - 1)];
    const int face = static_cast<int>(pick % 6);
    const int axis = face / 2;
    Vec3f p;
    for (int a = 0; a < 3; ++a) p[a] = static_cast<float>(rng.uniform(b.lo[a], b.hi[a]));
    p[axis] = face % 2 ? b.hi[axis] : b.lo[axis];
    Vec3f nrm = Vec3f::Zero();
    nrm[axis] = face % 2 ? 1.f : -1.f;
    c.positions.push_back(p);
    c.normals.push_back(nrm);
    c.colors.push_back({static_cast<std::uint8_t>(120 + b.inst * 3), 110, static_cast<std::uint8_t>(90 + b.cls * 4)});
    c.radius.push_back(0.01f);
    c.class_id.push_back(b.cls);
    c.instance_id.push_back(b.inst);
  }
  return c;
}

// A height-field grid of `quads_x` x `quads_z` quads (2 triangles each) over 6 x 5 m.
TriangleMesh gridMesh(int quads_x, int quads_z) {
  TriangleMesh m;
  for (int j = 0; j <= quads_z; ++j)
    for (int i = 0; i <= quads_x; ++i) {
      const float x = 6.f * static_cast<float>(i) / static_cast<float>(quads_x), z = 5.f * static_cast<float>(j) / static_cast<float>(quads_z);
      m.vertices.positions.emplace_back(x, 0.3f * std::sin(3.f * x) * std::cos(2.f * z) + 0.5f, z);
      m.vertices.colors.push_back({static_cast<std::uint8_t>(40 * i % 255), 150, static_cast<std::uint8_t>(30 * j % 255)});
    }
  const auto idx = [&](int i, int j) { return static_cast<std::uint32_t>(j * (quads_x + 1) + i); };
  for (int j = 0; j < quads_z; ++j)
    for (int i = 0; i < quads_x; ++i) {
      m.faces.push_back({idx(i, j), idx(i + 1, j), idx(i + 1, j + 1)});
      m.faces.push_back({idx(i, j), idx(i + 1, j + 1), idx(i, j + 1)});
    }
  return m;
}

void BM_Points1M(benchmark::State& state) {
  if (!renderer()) return state.SkipWithError("no Vulkan device with graphics");
  const PointCloud cloud = syntheticRoom(1000000, 1);
  render::RenderParams p;
  p.supersample = static_cast<int>(state.range(0));
  p.view = state.range(1) ? render::View::kThreeQuarter : render::View::kTopDown;
  p.point_sprites = state.range(2) != 0;
  const render::Camera cam = render::fitCamera(p.view, bounds(cloud), p.width, p.height);
  const auto colors = render::instanceColors(cloud);
  renderer()->renderCloud(cloud, colors, cam, p);  // warm-up (pipeline JIT)
  for (auto _ : state) benchmark::DoNotOptimize(renderer()->renderCloud(cloud, colors, cam, p));
  state.SetLabel(context()->deviceName() + (state.range(1) ? ", three-quarter" : ", top") + ", ss " +
                 std::to_string(p.supersample) + (p.point_sprites ? ", sprites" : ", quads"));
}
// Args: supersample, view (0 top, 1 three-quarter), point sprites (1) or indexed quads (0).
BENCHMARK(BM_Points1M)
    ->Args({1, 0, 1})->Args({1, 0, 0})->Args({2, 0, 1})->Args({2, 0, 0})->Args({2, 1, 1})->Args({2, 1, 0})
    ->Unit(benchmark::kMillisecond)->UseRealTime();

// Fixed cost of a frame: clear, read back 1280x960 (x supersample^2), box filter; no geometry.
void BM_EmptyFrame(benchmark::State& state) {
  if (!renderer()) return state.SkipWithError("no Vulkan device with graphics");
  render::RenderParams p;
  p.supersample = static_cast<int>(state.range(0));
  Aabb b;
  b.extend(Vec3f(0, 0, 0));
  b.extend(Vec3f(6, 2.7f, 5));
  const render::Camera cam = render::fitCamera(render::View::kTopDown, b, p.width, p.height);
  renderer()->renderCloud(PointCloud{}, {}, cam, p);
  for (auto _ : state) benchmark::DoNotOptimize(renderer()->renderCloud(PointCloud{}, {}, cam, p));
  state.SetLabel(context()->deviceName() + ", ss " + std::to_string(p.supersample));
}
BENCHMARK(BM_EmptyFrame)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_Triangles1M(benchmark::State& state) {
  if (!renderer()) return state.SkipWithError("no Vulkan device with graphics");
  const TriangleMesh mesh = gridMesh(1000, 500);
  render::RenderParams p;
  p.supersample = static_cast<int>(state.range(0));
  const render::Camera cam = render::fitCamera(render::View::kThreeQuarter, bounds(mesh.vertices), p.width, p.height);
  renderer()->renderMesh(mesh, {}, cam, p);
  for (auto _ : state) benchmark::DoNotOptimize(renderer()->renderMesh(mesh, {}, cam, p));
  state.SetLabel(context()->deviceName() + ", ss " + std::to_string(p.supersample) + ", " +
                 std::to_string(mesh.faces.size()) + " triangles");
}
BENCHMARK(BM_Triangles1M)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// All six pictures of one step (input, predicted, truth, errors, model, changes) of a ~500 k point scene.
void BM_StepPictures500k(benchmark::State& state) {
  if (!renderer()) return state.SkipWithError("no Vulkan device with graphics");
  const PointCloud scan = syntheticRoom(500000, 2);
  TemporalModel model;
  Arrangement a0, a1;
  a0.step = 0;
  a1.step = 1;
  for (std::int32_t uid = 0; uid < 30; ++uid) {
    ObjectModel o;
    o.uid = uid;
    std::vector<std::uint32_t> idx;
    for (std::size_t i = 0; i < scan.size(); ++i)
      if (scan.instance_id[i] == uid) idx.push_back(static_cast<std::uint32_t>(i));
    o.geometry = subset(scan, idx);
    o.class_id = o.geometry.class_id.empty() ? 0 : o.geometry.class_id[0];
    model.objects.push_back(std::move(o));
    a0.placements.push_back({uid, Pose::identity(), 1.0});
    a1.placements.push_back({uid, uid % 7 == 3 ? Pose::floor(0.4, 0.2, 0.3) : Pose::identity(), 1.0});
  }
  model.arrangements = {a0, a1};
  PointCloud pred = scan;
  for (std::size_t i = 0; i < pred.size(); i += 17) pred.instance_id[i] = kNoInstance, pred.class_id[i] = 0;
  render::StepPicturesParams params;
  params.render.view = render::View::kThreeQuarter;
  render::StepInput in;
  in.step = 1;
  in.prediction = &pred;
  in.ground_truth = &scan;
  in.model = &model;
  render::renderStepPictures(*renderer(), in, params);
  for (auto _ : state) benchmark::DoNotOptimize(render::renderStepPictures(*renderer(), in, params));
  state.SetLabel(context()->deviceName() + ", 6 pictures 1280x960 ss 2");
}
BENCHMARK(BM_StepPictures500k)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

}  // namespace
