#pragma once
// Changes between time steps: objects move, identical (or, with swap_similar, similar) objects swap
// places, objects disappear and new ones appear; the rest stay exactly where they were. Objects resting
// on another (a lamp on a night stand, books on a desk) move with it ("carried") and vanish with it.
// Static classes never change; unannotated clutter (class 0) only moves with what it rests on.
// After every change the layout rules still hold: no interpenetration, door swing areas free.
#include <cstdint>
#include <span>
#include <vector>

#include "engine/synth/layout.h"

namespace rescan::synth {

enum class ChangeType { kMoved, kSwapped, kCarried, kRemoved, kNew };
const char* changeName(ChangeType type);  // "moved", "swapped", "carried", "removed", "new"

// One change from step k-1 to step k (docs/truth_format.md).
struct Change {
  std::int32_t instance = 0;
  ChangeType type = ChangeType::kMoved;
  std::int32_t other = kNoInstance;  // swapped: the partner; carried: the carrier it rests on
  double distance = 0.0;             // x-z distance between old and new position, metres
  double yaw_deg = 0.0;              // absolute yaw change, degrees in [0, 180]
};

struct Step {
  std::vector<ObjectState> objects;           // present objects
  std::vector<Change> changes;                // from the previous step (empty for step 0)
  std::vector<std::int32_t> changed_since_0;  // ascending (see changedSince)
  const ObjectState* find(std::int32_t instance) const;
};

struct MotionParams {
  IntRange moves{1, 3};          // per step
  IntRange swaps{0, 1};          // pairs of identical objects that exchange poses
  IntRange removals{0, 1};
  IntRange additions{0, 1};
  float min_distance = 0.2f;     // metres, x-z distance of a move
  float max_distance = 3.0f;
  float carrier_move_probability = 0.4f;  // a move picks an object with things on it, when there is one
  float copy_probability = 0.5f;          // a new object is one more copy of a template already there
  bool swap_similar = false;              // swaps also pair objects of the same kind that differ in shape
  bool remove_unloaded = false;           // removals pick only objects with nothing resting on them, so a
                                          // long sequence does not empty the room's supports
  float margin = 0.03f;                   // metres between footprints
  int attempts = 300;                     // tries per change before it is dropped
};

// Step k from step k-1 (`prev`); `first` is step 0. May add templates (new objects) and consumes
// instance ids from `next_instance` (never reused). `changed_since_0` leaves out unannotated objects
// (class 0): their points carry no instance, so no metric can score them.
Step advanceStep(const Step& prev, const Step& first, std::vector<Template>& templates, const Room& room,
                 std::span<const ObjectBox> keep_out, const MotionParams& params, Rng& rng, std::int32_t& next_instance);

// Instances present in both steps whose pose differs by more than `min_distance` metres (3D) or
// `min_angle_deg` degrees, ascending.
std::vector<std::int32_t> changedSince(const Step& first, const Step& step, double min_distance = 0.01, double min_angle_deg = 1.0);

}  // namespace rescan::synth
