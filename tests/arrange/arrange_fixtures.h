#pragma once
// Small arrangement problems built in code: box furniture in a 6 x 5 m room, a scan made of the posed boxes
// plus a floor (masked static), hand-made proposals (true poses plus distractors) and a previous arrangement.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "engine/arrange/arrangement.h"
#include "engine/core/model.h"
#include "engine/core/proposal.h"
#include "engine/core/random.h"
#include "tests/support/fixtures.h"

namespace rescan::arrange_fixtures {

inline constexpr std::int32_t kChair = 5, kTable = 7, kSofa = 6, kWall = 1;

// Object-frame box geometry centred on the x-z origin, from the floor up (outward normals).
inline PointCloud boxObject(float sx, float sy, float sz, float spacing = 0.025f) {
  return fixtures::boxSurface({-0.5f * sx, 0.f, -0.5f * sz}, {0.5f * sx, sy, 0.5f * sz}, spacing);
}
inline PointCloud chairGeometry() { return boxObject(0.5f, 0.9f, 0.5f); }
inline PointCloud tableGeometry() { return boxObject(1.2f, 0.75f, 0.7f); }
inline PointCloud sofaGeometry() { return boxObject(1.8f, 0.8f, 0.8f); }

struct Scenario {
  TemporalModel model;
  PointCloud scan;
  std::vector<std::uint8_t> mask;  // 1 = dynamic
  ProposalSet proposals;
  Arrangement previous;
  bool has_previous = true;

  Scenario() {
    model.objects.clear();
    previous.step = 0;
    // Floor of the 6 x 5 m room, static.
    for (int i = 0; i <= 120; ++i)
      for (int j = 0; j <= 100; ++j) {
        scan.positions.emplace_back(0.05f * static_cast<float>(i), 0.f, 0.05f * static_cast<float>(j));
        mask.push_back(0);
      }
  }
  // Adds an object to the model (kept sorted by uid).
  void addObject(std::int32_t uid, std::int32_t cls, const PointCloud& geometry) {
    model.objects.push_back({uid, cls, geometry});
    std::sort(model.objects.begin(), model.objects.end(), [](const ObjectModel& a, const ObjectModel& b) { return a.uid < b.uid; });
  }
  // The object's geometry resampled (2 cm instead of 2.5 cm, like another scan) at `pose` into the scan.
  void addToScan(float sx, float sy, float sz, const Pose& pose) {
    const PointCloud g = boxObject(sx, sy, sz, 0.02f);
    for (const auto& p : g.positions) {
      if (p.y() < 1e-4f) continue;  // nothing under furniture
      scan.positions.push_back(pose.apply(p));
      mask.push_back(1);
    }
  }
  void place(std::int32_t uid, const Pose& pose) { previous.placements.push_back({uid, pose, 1.0}); }
  void candidate(std::int32_t uid, const Pose& pose, double score, bool history = false) {
    ObjectProposals* op = nullptr;
    for (auto& o : proposals.objects)
      if (o.uid == uid) op = &o;
    if (!op) {
      const ObjectModel* m = model.find(uid);
      proposals.objects.push_back({uid, m ? m->class_id : 0, {}});
      std::sort(proposals.objects.begin(), proposals.objects.end(),
                [](const ObjectProposals& a, const ObjectProposals& b) { return a.uid < b.uid; });
      for (auto& o : proposals.objects)
        if (o.uid == uid) op = &o;
    }
    op->candidates.push_back({pose, score, history});
    std::stable_sort(op->candidates.begin(), op->candidates.end(),
                     [](const PoseCandidate& a, const PoseCandidate& b) { return a.score > b.score; });
  }
  // `n` distractor poses for `uid` at empty places of the room (away from `avoid`), scores in [lo, hi].
  void distractors(std::int32_t uid, int n, double lo, double hi, std::uint64_t seed, const std::vector<Vec3d>& avoid) {
    Rng rng(seed);
    int made = 0;
    for (int tries = 0; tries < 1000 && made < n; ++tries) {
      const double x = rng.uniform(0.5, 5.5), z = rng.uniform(0.5, 4.5), yaw = rng.uniform(-3.1, 3.1);
      bool clear = true;
      for (const auto& a : avoid)
        if (std::hypot(a.x() - x, a.z() - z) < 1.4) clear = false;
      if (!clear) continue;
      candidate(uid, Pose::floor(x, z, yaw), rng.uniform(lo, hi));
      ++made;
    }
  }
  arrange::ArrangeInput input() const {
    arrange::ArrangeInput in;
    in.scan = &scan;
    in.dynamic_mask = mask;
    in.model = &model;
    in.proposals = &proposals;
    in.previous = has_previous ? &previous : nullptr;
    in.step = 1;
    return in;
  }
};

inline const Placement* findPlacement(const Arrangement& a, std::int32_t uid) { return a.find(uid); }

}  // namespace rescan::arrange_fixtures
