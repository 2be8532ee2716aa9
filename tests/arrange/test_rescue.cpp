// Re-identification (rescue.h): an object the arrangement left at its empty old place, or left out, takes
// its own well-scored proposal unless another placed object occupies it.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "engine/core/error.h"
#include "engine/arrange/rescue.h"
#include "tests/arrange/passes_fixtures.h"
#include "tests/support/fixtures.h"

namespace rescan::arrange {
namespace {

using namespace rescan::passes_fixtures;

// The chair (uid 7) moved to (1.5, -1.5): the arrangement left it at its old, now empty place (score
// 0.05, or left it out); its proposals hold the new place at 0.9 and a worse pose at 0.7.
struct RescueCase {
  Fixture f = fixture();
  Pose chair_new = Pose::floor(1.5, -1.5, 0.7);
  ProposalSet proposals;
  Arrangement chosen;
  RescueCase() {
    proposals.objects = {{.uid = kTable, .class_id = 7, .candidates = {{f.previous.find(kTable)->pose, 0.9, true}}},
                         {.uid = kChair, .class_id = 5, .candidates = {{chair_new, 0.9, false},
                                                                       {Pose::floor(-2.0, 2.0, 0.0), 0.7, false},
                                                                       {f.previous.find(kChair)->pose, 0.05, true}}}};
    chosen = f.previous;
    chosen.step = 1;
    chosen.placements[3].score = 0.05;  // the chair at its old place
  }
};

TEST(Rescue, AnObjectLeftAtItsEmptyOldPlaceTakesItsWellScoredProposal) {
  const RescueCase c;
  const RescueResult r = rescuePoorPlacements(c.f.model, c.f.previous, c.chosen, c.proposals);
  ASSERT_EQ(r.rescued.size(), 1u);
  EXPECT_EQ(r.rescued[0].uid, kChair);
  EXPECT_TRUE(r.rescued[0].was_placed);
  EXPECT_DOUBLE_EQ(r.rescued[0].chosen_score, 0.05);
  EXPECT_TRUE(r.arrangement.find(kChair)->pose.isApprox(c.chair_new));
  EXPECT_DOUBLE_EQ(r.arrangement.find(kChair)->score, 0.9);
  // The others as they were.
  EXPECT_TRUE(r.arrangement.find(kTable)->pose.isApprox(c.f.previous.find(kTable)->pose));
  EXPECT_TRUE(r.arrangement.find(kBooks)->pose.isApprox(c.f.previous.find(kBooks)->pose));
}

TEST(Rescue, AnObjectLeftOutIsAddedAtItsProposal) {
  RescueCase c;
  c.chosen.placements.erase(c.chosen.placements.begin() + 3);
  const RescueResult r = rescuePoorPlacements(c.f.model, c.f.previous, c.chosen, c.proposals);
  ASSERT_EQ(r.rescued.size(), 1u);
  EXPECT_FALSE(r.rescued[0].was_placed);
  ASSERT_NE(r.arrangement.find(kChair), nullptr);
  EXPECT_TRUE(r.arrangement.find(kChair)->pose.isApprox(c.chair_new));
  EXPECT_EQ(r.arrangement.placements.back().uid, kChair);  // sorted by uid
}

TEST(Rescue, AnObjectGoneFromThePreviousArrangementReturnsWhereTheScanShowsIt) {
  RescueCase c;
  // The chair was left out at an earlier step (hidden, or taken away and brought back): absent from both
  // the previous and the chosen arrangement, it is still the model's, and the scan shows it at chair_new.
  Arrangement previous = c.f.previous;
  previous.placements.erase(previous.placements.begin() + 3);
  c.chosen.placements.erase(c.chosen.placements.begin() + 3);
  const RescueResult r = rescuePoorPlacements(c.f.model, previous, c.chosen, c.proposals);
  ASSERT_EQ(r.rescued.size(), 1u);
  EXPECT_EQ(r.rescued[0].uid, kChair);
  EXPECT_FALSE(r.rescued[0].was_placed);
  ASSERT_NE(r.arrangement.find(kChair), nullptr);
  EXPECT_TRUE(r.arrangement.find(kChair)->pose.isApprox(c.chair_new));
}

TEST(Rescue, APlaceAnotherObjectOccupiesIsNotTaken) {
  RescueCase c;
  c.chosen.placements[1].pose = Pose::floor(1.5, -1.4, 0.0);  // the table stands there
  const RescueResult r = rescuePoorPlacements(c.f.model, c.f.previous, c.chosen, c.proposals);
  // The next proposal (0.7, free) is still 0.65 above the chosen pose's score: it is taken instead.
  ASSERT_EQ(r.rescued.size(), 1u);
  EXPECT_TRUE(r.arrangement.find(kChair)->pose.isApprox(Pose::floor(-2.0, 2.0, 0.0)));
  // With the occupancy check off (the intersection idea off, as its ablation row runs) the best is taken.
  RescueParams overlapping;
  overlapping.max_overlap = 1.0;
  const RescueResult r1 = rescuePoorPlacements(c.f.model, c.f.previous, c.chosen, c.proposals, overlapping);
  ASSERT_EQ(r1.rescued.size(), 1u);
  EXPECT_TRUE(r1.arrangement.find(kChair)->pose.isApprox(c.chair_new));
  RescueParams strict;
  strict.min_score = 0.75;
  const RescueResult r2 = rescuePoorPlacements(c.f.model, c.f.previous, c.chosen, c.proposals, strict);
  EXPECT_TRUE(r2.rescued.empty());
  EXPECT_TRUE(r2.arrangement.find(kChair)->pose.isApprox(c.f.previous.find(kChair)->pose));
}

// With colour evidence: the red chair's best proposal lands on a blue thing of its shape, which is another
// object however well it fits; the next proposal, where the scan shows red, is taken instead. Without the
// evidence, or with the test off, the best proposal is.
TEST(Rescue, AProposalWhereTheScanShowsAnotherColourIsNotTaken) {
  const RescueCase c;
  const Rgb red{200, 40, 40}, blue{40, 60, 190};
  const auto add = [](PointCloud& cloud, const PointCloud& g, const Pose& pose, Rgb colour, std::int32_t uid) {
    addPainted(cloud, g, pose, colour, 5, uid);
  };
  const PointCloud& chair = c.f.model.find(kChair)->geometry;
  const Pose elsewhere = c.proposals.objects[1].candidates[1].pose;
  PointCloud before, now;
  add(before, chair, c.f.previous.find(kChair)->pose, red, kChair);
  add(now, chair, c.chair_new, blue, kNoInstance);
  add(now, chair, elsewhere, red, kNoInstance);
  const Appearance appearance(now, &before);

  const RescueResult r = rescuePoorPlacements(c.f.model, c.f.previous, c.chosen, c.proposals, {}, &appearance);
  ASSERT_EQ(r.rescued.size(), 1u);
  EXPECT_TRUE(r.arrangement.find(kChair)->pose.isApprox(elsewhere));
  EXPECT_DOUBLE_EQ(r.arrangement.find(kChair)->score, 0.7);

  EXPECT_TRUE(rescuePoorPlacements(c.f.model, c.f.previous, c.chosen, c.proposals).arrangement.find(kChair)->pose.isApprox(c.chair_new));
  RescueParams off;
  off.max_colour_off = 3.0;
  EXPECT_TRUE(rescuePoorPlacements(c.f.model, c.f.previous, c.chosen, c.proposals, off, &appearance)
                  .arrangement.find(kChair)
                  ->pose.isApprox(c.chair_new));
  RescueParams bad;
  bad.max_colour_off = -0.1;
  EXPECT_THROW(rescuePoorPlacements(c.f.model, c.f.previous, c.chosen, c.proposals, bad, &appearance), InvalidArgument);
}

TEST(Rescue, WellExplainedPlacementsAndWeakProposalsAreLeftAlone) {
  RescueCase c;
  c.chosen.placements[3].score = 0.85;  // the chair is where the scan shows it
  EXPECT_TRUE(rescuePoorPlacements(c.f.model, c.f.previous, c.chosen, c.proposals).rescued.empty());
  c.chosen.placements[3].score = 0.05;
  c.proposals.objects[1].candidates = {{c.chair_new, 0.3, false}};  // nothing scores well elsewhere
  EXPECT_TRUE(rescuePoorPlacements(c.f.model, c.f.previous, c.chosen, c.proposals).rescued.empty());
  RescueParams off;
  off.enabled = false;
  c.proposals = RescueCase().proposals;
  EXPECT_TRUE(rescuePoorPlacements(c.f.model, c.f.previous, c.chosen, c.proposals, off).rescued.empty());
  RescueParams bad;
  bad.min_gain = -0.1;
  EXPECT_THROW(rescuePoorPlacements(c.f.model, c.f.previous, c.chosen, c.proposals, bad), InvalidArgument);
}

}  // namespace
}  // namespace rescan::arrange
