#pragma once
// Pose proposals (Rescan section 3.3; docs/propose.md): for each dynamic object of the model, a ranked
// list of candidate poses in the new scan. Produced by the pose-proposal stage (engine/propose), consumed by
// the arrangement optimisation (engine/arrange). Plain values, no stage types.
#include <cstdint>
#include <vector>

#include "engine/core/math.h"

namespace rescan {

struct PoseCandidate {
  Pose pose;                  // object frame -> scan frame
  double score = 0.0;         // the proposal score of the posed object against the scan, in [0, 1]
                              // (docs/propose.md, "Kernels")
  bool from_history = false;  // one of the object's poses in a past arrangement (always proposed)
  bool operator==(const PoseCandidate&) const = default;
};

struct ObjectProposals {
  std::int32_t uid = 0;
  std::int32_t class_id = 0;
  std::vector<PoseCandidate> candidates;  // best score first, after non-maximum suppression; may be empty
  bool operator==(const ObjectProposals&) const = default;
};

struct ProposalSet {
  std::vector<ObjectProposals> objects;  // sorted by uid, unique uids
  const ObjectProposals* find(std::int32_t uid) const {
    for (const auto& o : objects)
      if (o.uid == uid) return &o;
    return nullptr;
  }
  bool operator==(const ProposalSet&) const = default;
};

}  // namespace rescan
