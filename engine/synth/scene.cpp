// Scene assembly: layout at step 0, then one motion step per later step.
#include "engine/synth/scene.h"

#include <algorithm>
#include <string>

#include "engine/core/error.h"

namespace rescan::synth {

SyntheticScene generateScene(const SceneParams& params, std::uint64_t seed, const std::string& name) {
  if (params.steps < 1) throw InvalidArgument("generateScene: steps must be >= 1, got " + std::to_string(params.steps));
  const RoomParams& r = params.room;
  if (!(r.min_width >= 1.f && r.max_width <= 50.f && r.min_width <= r.max_width && r.min_depth >= 1.f && r.max_depth <= 50.f &&
        r.min_depth <= r.max_depth && r.min_height >= 1.f && r.min_height <= r.max_height))
    throw InvalidArgument("generateScene: room size ranges must be ordered and within 1..50 m");
  Rng rng(hashIndex(seed, 0x5CE7E));
  Layout layout = generateLayout(params.room, rng);
  SyntheticScene s;
  s.name = name;
  s.seed = seed;
  s.room = layout.room;
  s.templates = std::move(layout.templates);
  s.keep_out = std::move(layout.keep_out);
  Step first;
  first.objects = std::move(layout.objects);
  s.steps.push_back(std::move(first));
  std::int32_t next = layout.next_instance;
  for (int k = 1; k < params.steps; ++k) {
    Rng step_rng(hashIndex(seed, 0x57E9000 + static_cast<std::uint64_t>(k)));
    s.steps.push_back(advanceStep(s.steps.back(), s.steps.front(), s.templates, s.room, s.keep_out, params.motion, step_rng, next));
  }
  if (next > 255)
    throw InvalidArgument("generateScene: " + std::to_string(next) + " instance ids needed, more than 255 (fewer objects or steps)");
  for (int k = 0; k < params.steps; ++k) s.meshes.push_back(stepMesh(s, k));
  return s;
}

TriangleMesh stepMesh(const SyntheticScene& scene, int k) {
  if (k < 0 || k >= static_cast<int>(scene.steps.size())) throw InvalidArgument("stepMesh: no step " + std::to_string(k));
  TriangleMesh m;
  for (const auto& o : scene.steps[static_cast<std::size_t>(k)].objects) {
    const Template& t = scene.templates[static_cast<std::size_t>(o.template_index)];
    TriangleMesh part = t.mesh;
    part.vertices.class_id.assign(part.vertices.size(), t.class_id);
    // unannotated clutter (class 0) has no instance in the scans, as in a real annotated scan
    part.vertices.instance_id.assign(part.vertices.size(), t.class_id == 0 ? kNoInstance : o.instance);
    appendTransformed(m, part, o.pose);
  }
  return m;
}

std::vector<ObjectBox> stepBoxes(const SyntheticScene& scene, int k) {
  std::vector<ObjectBox> out;
  for (const auto& o : scene.steps.at(static_cast<std::size_t>(k)).objects)
    out.push_back(objectBox(scene.templates[static_cast<std::size_t>(o.template_index)], o.pose));
  return out;
}

std::map<std::int32_t, std::vector<std::int32_t>> equivalentInstances(const SyntheticScene& scene, int k) {
  std::map<std::int32_t, std::vector<std::int32_t>> out;
  const auto& objects = scene.steps.at(static_cast<std::size_t>(k)).objects;
  for (const auto& a : objects)
    for (const auto& b : objects)
      if (a.instance != b.instance && a.template_index == b.template_index &&
          scene.templates[static_cast<std::size_t>(a.template_index)].class_id != 0)  // unannotated: no instance
        out[a.instance].push_back(b.instance);
  for (auto& [base, eq] : out) std::sort(eq.begin(), eq.end());
  return out;
}

}  // namespace rescan::synth
