// A move needs evidence (placements.h, requireMoveEvidence): a dynamic object placed away from its previous
// pose, or placed with none, on next to no score is left out; placements at their previous pose, static
// objects and well-scored moves are kept as they are.
#include <gtest/gtest.h>

#include <algorithm>

#include "engine/arrange/placements.h"
#include "engine/core/error.h"
#include "tests/arrange/passes_fixtures.h"

namespace rescan::arrange {
namespace {

using namespace rescan::passes_fixtures;

bool places(const Arrangement& a, std::int32_t uid) { return a.find(uid) != nullptr; }

// The table moved on a good score; the chair moved 2 m on `chair_score`; the books kept at their old place
// on 0.05 (the stay pass's decision, the scan not seeing them); the floor on a poor score.
Arrangement chosenWith(const Fixture& f, double chair_score) {
  Arrangement a;
  a.step = 1;
  a.placements = {{.uid = kFloor, .pose = Pose::identity(), .score = 0.1},
                  {.uid = kTable, .pose = f.table_new, .score = 0.9},
                  {.uid = kBooks, .pose = f.previous.find(kBooks)->pose, .score = 0.05},
                  {.uid = kChair, .pose = Pose::floor(1.0, 0.4, 0.3), .score = chair_score}};
  return a;
}

TEST(MoveEvidence, AMoveOnNextToNoScoreIsLeftOut) {
  const Fixture f = fixture();
  const MoveEvidenceResult r = requireMoveEvidence(f.model, f.previous, chosenWith(f, 0.05));
  EXPECT_FALSE(places(r.arrangement, kChair));
  ASSERT_EQ(r.left_out.size(), 1u);
  EXPECT_EQ(r.left_out[0].uid, kChair);
  EXPECT_DOUBLE_EQ(r.left_out[0].score, 0.05);
  // The rest as chosen: the table's move on 0.9, the books at their previous pose on 0.05, the static floor.
  for (const std::int32_t uid : {kFloor, kTable, kBooks}) EXPECT_TRUE(places(r.arrangement, uid)) << uid;
  EXPECT_EQ(r.arrangement.placements.size(), 3u);
}

TEST(MoveEvidence, AMoveTheScanSupportsIsKept) {
  const Fixture f = fixture();
  const Arrangement chosen = chosenWith(f, 0.30);
  const MoveEvidenceResult r = requireMoveEvidence(f.model, f.previous, chosen);
  EXPECT_TRUE(r.left_out.empty());
  EXPECT_EQ(r.arrangement.placements.size(), chosen.placements.size());
  // At the bound itself: kept (below it: left out).
  MoveEvidenceParams p;
  p.min_score = 0.30;
  EXPECT_TRUE(requireMoveEvidence(f.model, f.previous, chosen, p).left_out.empty());
  p.min_score = 0.31;
  EXPECT_EQ(requireMoveEvidence(f.model, f.previous, chosen, p).left_out.size(), 1u);
}

TEST(MoveEvidence, PoseNoiseWithinTheUnmovedToleranceIsNoMove) {
  const Fixture f = fixture();
  Arrangement chosen = chosenWith(f, 0.05);
  // The chair 2 cm and 3 degrees off its previous pose, on a poor score: unmoved, kept.
  const Pose before = f.previous.find(kChair)->pose;
  chosen.placements[3].pose = Pose::floor(before.t.x() + 0.02, before.t.z(), 0.05);
  EXPECT_TRUE(requireMoveEvidence(f.model, f.previous, chosen).left_out.empty());
  // With a tolerance of 1 cm it moved.
  MoveEvidenceParams p;
  p.unmoved_distance = 0.01;
  EXPECT_EQ(requireMoveEvidence(f.model, f.previous, chosen, p).left_out.size(), 1u);
}

TEST(MoveEvidence, AnObjectThePreviousArrangementLackedNeedsTheScoreToo) {
  const Fixture f = fixture();
  Arrangement previous = f.previous;
  std::erase_if(previous.placements, [](const Placement& p) { return p.uid == kChair; });
  EXPECT_EQ(requireMoveEvidence(f.model, previous, chosenWith(f, 0.1)).left_out.size(), 1u);
  EXPECT_TRUE(requireMoveEvidence(f.model, previous, chosenWith(f, 0.5)).left_out.empty());
}

TEST(MoveEvidence, OffLeavesThePlacementsAsTheyAre) {
  const Fixture f = fixture();
  MoveEvidenceParams p;
  p.enabled = false;
  const MoveEvidenceResult r = requireMoveEvidence(f.model, f.previous, chosenWith(f, 0.0), p);
  EXPECT_TRUE(r.left_out.empty());
  EXPECT_TRUE(places(r.arrangement, kChair));
}

TEST(MoveEvidence, BadParametersAndUnknownUidsAreRefused) {
  const Fixture f = fixture();
  MoveEvidenceParams p;
  p.min_score = 1.5;
  EXPECT_THROW(requireMoveEvidence(f.model, f.previous, chosenWith(f, 0.1), p), InvalidArgument);
  p = {};
  p.unmoved_yaw = -1.0;
  EXPECT_THROW(requireMoveEvidence(f.model, f.previous, chosenWith(f, 0.1), p), InvalidArgument);
  Arrangement chosen = chosenWith(f, 0.1);
  chosen.placements.push_back({.uid = 99, .pose = Pose::identity(), .score = 0.9});
  EXPECT_THROW(requireMoveEvidence(f.model, f.previous, chosen), InvalidArgument);
}

}  // namespace
}  // namespace rescan::arrange
