#pragma once
// A synthetic scene: one furnished room over several time steps, with its ground truth.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "engine/synth/motion.h"

namespace rescan::synth {

struct SceneParams {
  RoomParams room;
  MotionParams motion;
  int steps = 3;  // time steps, >= 1
};

struct SyntheticScene {
  std::string name;
  std::uint64_t seed = 0;
  Room room;
  std::vector<Template> templates;   // shared by every step; identical copies share one template
  std::vector<ObjectBox> keep_out;   // door swing areas
  std::vector<Step> steps;           // step k: objects, changes since k-1, changed since 0
  std::vector<TriangleMesh> meshes;  // per step: stepMesh(scene, k)
};

// Deterministic for (params, seed). Throws InvalidArgument for steps < 1 or a room outside 1..50 m.
// Instance ids stay below 255 (InvalidArgument when the parameters would need more).
SyntheticScene generateScene(const SceneParams& params, std::uint64_t seed, const std::string& name = "synth");

// Every present object's template mesh at its pose, one part after another in object order. Vertices carry
// the material colour, class_id (NYU40) and instance_id of their object.
TriangleMesh stepMesh(const SyntheticScene& scene, int k);

// Oriented boxes of the objects present at step k (furniture and room structure), e.g. to keep a camera
// path out of the furniture.
std::vector<ObjectBox> stepBoxes(const SyntheticScene& scene, int k);

// For every instance present at step k, the other present instances with the same template (identical
// geometry), ascending. Instances without an identical partner are left out.
std::map<std::int32_t, std::vector<std::int32_t>> equivalentInstances(const SyntheticScene& scene, int k);

}  // namespace rescan::synth
