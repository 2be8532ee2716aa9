// Re-identification (rescue.h): an object the arrangement left at its empty old place, or left out, takes
// its own well-scored proposal unless another placed object occupies it; a poorly placed occupant gives way
// to an object that fits its place far better; a placement on another colour yields to a better one.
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

// The chair stands at chair_new, but the arrangement laid the books' model there (score 0.2: the books are
// hidden, their model kept over the chair) and put the chair elsewhere at a fair 0.7. The chair's proposal
// at chair_new fits far better than the books do there: the chair takes it, and the books, with no proposal
// of their own, are left out.
TEST(Rescue, APoorlyPlacedOccupantGivesWayToAnObjectThatFitsItsPlaceFarBetter) {
  RescueCase c;
  const Pose elsewhere = c.proposals.objects[1].candidates[1].pose;
  c.chosen.placements[2].pose = c.chair_new;
  c.chosen.placements[2].score = 0.2;
  c.chosen.placements[3].pose = elsewhere;
  c.chosen.placements[3].score = 0.7;
  const RescueResult r = rescuePoorPlacements(c.f.model, c.f.previous, c.chosen, c.proposals);
  ASSERT_EQ(r.rescued.size(), 1u);
  EXPECT_EQ(r.rescued[0].uid, kChair);
  EXPECT_DOUBLE_EQ(r.rescued[0].chosen_score, 0.7);
  EXPECT_TRUE(r.arrangement.find(kChair)->pose.isApprox(c.chair_new));
  EXPECT_EQ(r.arrangement.find(kBooks), nullptr);
  EXPECT_EQ(r.displaced, std::vector<std::int32_t>{kBooks});
  EXPECT_NE(r.arrangement.find(kTable), nullptr);

  // An occupant placed well enough there keeps its place.
  RescueCase fair = c;
  fair.chosen.placements[2].score = 0.65;
  const RescueResult kept = rescuePoorPlacements(fair.f.model, fair.f.previous, fair.chosen, fair.proposals);
  EXPECT_TRUE(kept.rescued.empty());
  EXPECT_TRUE(kept.arrangement.find(kChair)->pose.isApprox(elsewhere));
  // A small object does not displace a larger one that the scan still shows in part: the books (placed at
  // 0.8) have a proposal scoring 0.9 at the chair's old place, where the chair scores 0.2, but their box
  // covers a fiftieth of the chair's, less than the chair's score, as a prop that fits on a table is no
  // evidence against the table. Where the scan shows nothing of the chair (0.01) they take the place.
  RescueCase large;
  large.chosen.placements[3].score = 0.2;
  const Pose chair_old = large.f.previous.find(kChair)->pose;
  large.proposals.objects.insert(large.proposals.objects.begin() + 1,
                                 {.uid = kBooks, .class_id = 23, .candidates = {{chair_old, 0.9, false}}});
  const RescueResult small_one = rescuePoorPlacements(large.f.model, large.f.previous, large.chosen, large.proposals);
  EXPECT_TRUE(small_one.arrangement.find(kBooks)->pose.isApprox(large.f.previous.find(kBooks)->pose));
  EXPECT_TRUE(small_one.arrangement.find(kChair)->pose.isApprox(large.chair_new));  // rescued as before
  large.chosen.placements[3].score = 0.01;
  const RescueResult empty_box = rescuePoorPlacements(large.f.model, large.f.previous, large.chosen, large.proposals);
  EXPECT_TRUE(empty_box.arrangement.find(kBooks)->pose.isApprox(chair_old));
  EXPECT_TRUE(empty_box.arrangement.find(kChair)->pose.isApprox(large.chair_new));  // looked at again, rescued
  // A poorly placed object displaces too, with the larger gain, but not an object of its own class: which of
  // two of a kind stands where is the lookalike pass's question (least motion, colour), and the carry
  // pass's for things on a moved support.
  RescueCase poor = c;
  poor.chosen.placements[3].pose = c.f.previous.find(kChair)->pose;
  poor.chosen.placements[3].score = 0.05;
  const RescueResult by_poor = rescuePoorPlacements(poor.f.model, poor.f.previous, poor.chosen, poor.proposals);
  EXPECT_TRUE(by_poor.arrangement.find(kChair)->pose.isApprox(c.chair_new));
  EXPECT_EQ(by_poor.arrangement.find(kBooks), nullptr);
  poor.f.model.objects[2].class_id = 5;  // the books a chair, as the chair is
  const RescueResult same_class = rescuePoorPlacements(poor.f.model, poor.f.previous, poor.chosen, poor.proposals);
  EXPECT_TRUE(same_class.arrangement.find(kChair)->pose.isApprox(elsewhere));  // the next free proposal
  EXPECT_TRUE(same_class.arrangement.find(kBooks)->pose.isApprox(c.chair_new));
  // A proposal only a little better than the chair's placement does not displace anyone.
  RescueCase small = c;
  small.proposals.objects[1].candidates[0].score = 0.75;
  EXPECT_TRUE(rescuePoorPlacements(small.f.model, small.f.previous, small.chosen, small.proposals).rescued.empty());
  // A well placed object does not leave its place for a better free one: the arrangement chose between them.
  RescueCase free = c;
  free.chosen.placements[2] = c.f.previous.placements[2];
  EXPECT_TRUE(rescuePoorPlacements(free.f.model, free.f.previous, free.chosen, free.proposals).rescued.empty());
  // Switched off (a gain above 1), and a bad parameter.
  RescueParams off;
  off.displace_gain = 1.5;
  EXPECT_TRUE(rescuePoorPlacements(c.f.model, c.f.previous, c.chosen, c.proposals, off).rescued.empty());
  RescueParams bad;
  bad.displace_gain = -0.1;
  EXPECT_THROW(rescuePoorPlacements(c.f.model, c.f.previous, c.chosen, c.proposals, bad), InvalidArgument);
}

TEST(Rescue, BoxOverlapIsTheShareOfTheSmallerBoxAndBoxCoverTheShareOfTheSecond) {
  const Aabb big{{0.f, 0.f, 0.f}, {2.f, 1.f, 1.f}}, half{{1.f, 0.f, 0.f}, {3.f, 1.f, 1.f}}, inner{{0.5f, 0.f, 0.f}, {1.f, 0.5f, 0.5f}};
  EXPECT_DOUBLE_EQ(boxOverlap(big, half), 0.5);
  EXPECT_DOUBLE_EQ(boxOverlap(big, inner), 1.0);
  EXPECT_DOUBLE_EQ(boxOverlap(inner, big), 1.0);
  EXPECT_DOUBLE_EQ(boxCover(big, inner), 1.0);
  EXPECT_DOUBLE_EQ(boxCover(inner, big), 0.0625);
  const Aabb apart{{5.f, 0.f, 0.f}, {6.f, 1.f, 1.f}}, flat{{0.f, 0.f, 0.f}, {1.f, 0.f, 1.f}};
  EXPECT_DOUBLE_EQ(boxOverlap(big, apart), 0.0);
  EXPECT_DOUBLE_EQ(boxCover(big, flat), 0.0);
  EXPECT_DOUBLE_EQ(boxOverlap(big, flat), 0.0);
}

// The arrangement placed the red chair, at a fair score, on a blue thing of its shape, while the scan shows
// red at its own proposal scoring a little better: the placement shows another object, so the chair takes
// the proposal however small the gain. Without colour evidence it stays.
TEST(Rescue, AnObjectPlacedOnAnotherColourTakesABetterPlaceShowingItsOwn) {
  RescueCase c;
  const Rgb red{200, 40, 40}, blue{40, 60, 190};
  const PointCloud& chair = c.f.model.find(kChair)->geometry;
  const Pose elsewhere = c.proposals.objects[1].candidates[1].pose;
  PointCloud before, now;
  addPainted(before, chair, c.f.previous.find(kChair)->pose, red, 5, kChair);
  addPainted(now, chair, elsewhere, blue, 5, kNoInstance);
  addPainted(now, chair, c.chair_new, red, 5, kNoInstance);
  const Appearance appearance(now, &before);
  c.chosen.placements[3].pose = elsewhere;
  c.chosen.placements[3].score = 0.8;
  c.proposals.objects[1].candidates[0].score = 0.85;
  c.proposals.objects[1].candidates[1].score = 0.8;

  const RescueResult r = rescuePoorPlacements(c.f.model, c.f.previous, c.chosen, c.proposals, {}, &appearance);
  ASSERT_EQ(r.rescued.size(), 1u);
  EXPECT_TRUE(r.arrangement.find(kChair)->pose.isApprox(c.chair_new));
  EXPECT_DOUBLE_EQ(r.arrangement.find(kChair)->score, 0.85);
  EXPECT_TRUE(rescuePoorPlacements(c.f.model, c.f.previous, c.chosen, c.proposals).rescued.empty());
  RescueParams off;
  off.max_colour_off = 3.0;
  EXPECT_TRUE(rescuePoorPlacements(c.f.model, c.f.previous, c.chosen, c.proposals, off, &appearance).rescued.empty());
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
