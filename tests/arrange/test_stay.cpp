// Objects that stayed (stay.h): an object whose previous pose still explains the scan about as well as the
// pose the arrangement chose keeps its previous pose exactly, unless another object now stands there.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "engine/arrange/stay.h"
#include "engine/core/error.h"
#include "tests/arrange/passes_fixtures.h"

namespace rescan::arrange {
namespace {

using namespace rescan::passes_fixtures;

// The chair (uid 7) did not move; the arrangement chose a pose 2 cm and 12 degrees off (an ICP nudge of a
// near-symmetric object), scoring 0.86, while its previous pose (the history candidate) scores 0.84.
struct StayCase {
  Fixture f = fixture();
  Pose chair_old = f.previous.find(kChair)->pose;
  Pose chair_nudged = Pose::floor(-0.98, 0.4, 12.0 * std::numbers::pi / 180.0);
  ProposalSet proposals;
  Arrangement chosen;
  StayCase() {
    proposals.objects = {{.uid = kTable, .class_id = 7, .candidates = {{f.previous.find(kTable)->pose, 0.9, true}}},
                         {.uid = kChair, .class_id = 5, .candidates = {{chair_nudged, 0.86, false}, {chair_old, 0.84, true}}}};
    chosen = f.previous;
    chosen.step = 1;
    chosen.placements[3].pose = chair_nudged;
    chosen.placements[3].score = 0.86;
  }
};

TEST(Stay, PoseNoiseIsNotAMove) {
  const StayCase c;
  const StayResult r = keepStayers(c.f.model, c.f.previous, c.chosen, c.proposals);
  ASSERT_EQ(r.kept.size(), 1u);
  EXPECT_EQ(r.kept[0].uid, kChair);
  EXPECT_TRUE(r.kept[0].was_placed);
  EXPECT_DOUBLE_EQ(r.kept[0].chosen_score, 0.86);
  EXPECT_TRUE(r.arrangement.find(kChair)->pose.isApprox(c.chair_old));
  EXPECT_DOUBLE_EQ(r.arrangement.find(kChair)->score, 0.84);
  EXPECT_TRUE(r.arrangement.find(kTable)->pose.isApprox(c.f.previous.find(kTable)->pose));
}

TEST(Stay, AClearlyBetterNewPlaceIsAMove) {
  StayCase c;
  c.proposals.objects[1].candidates[1].score = 0.70;  // the old place explains the scan clearly worse
  const StayResult r = keepStayers(c.f.model, c.f.previous, c.chosen, c.proposals);
  EXPECT_TRUE(r.kept.empty());
  EXPECT_TRUE(r.arrangement.find(kChair)->pose.isApprox(c.chair_nudged));
}

// Turned or nudged in place, the old pose may score a little more below the chosen one (0.08 here, over
// `tolerance`) and still be kept (`in_place_tolerance`); the same gap after a move across the room is a move.
TEST(Stay, InPlaceTheOldPoseMayScoreSomewhatLower) {
  StayCase c;
  c.proposals.objects[1].candidates[1].score = 0.78;
  const StayResult r = keepStayers(c.f.model, c.f.previous, c.chosen, c.proposals);
  ASSERT_EQ(r.kept.size(), 1u);
  EXPECT_TRUE(r.arrangement.find(kChair)->pose.isApprox(c.chair_old));
  StayParams strict;
  strict.in_place_tolerance = 0.0;
  EXPECT_TRUE(keepStayers(c.f.model, c.f.previous, c.chosen, c.proposals, strict).kept.empty());
  const Pose far = Pose::floor(0.3, -1.2, 12.0 * std::numbers::pi / 180.0);
  c.chosen.placements[3].pose = far;
  c.proposals.objects[1].candidates[0].pose = far;
  EXPECT_TRUE(keepStayers(c.f.model, c.f.previous, c.chosen, c.proposals).kept.empty());
}

// A small object's sparse normals can make its true, unmoved pose score poorly (0.30 here) and a pose turned
// in place score well (0.86). By distance alone its old pose explains the scan as well as the turned one
// when nothing turned, so it stays, on the better score (the rescue pass then leaves it be); a table really
// turned in place by 40 degrees leaves much of its old surface empty, and the turn stands.
TEST(Stay, TurnedInPlaceWithItsSurfaceStillWhereItWasIsNotAMove) {
  const Fixture f = fixture();
  const Pose old_pose = f.previous.find(kTable)->pose;
  const Pose turned = old_pose * Pose::floor(0.0, 0.0, 40.0 * std::numbers::pi / 180.0);
  ProposalSet proposals;
  proposals.objects = {{.uid = kTable, .class_id = 7, .candidates = {{turned, 0.86, false}, {old_pose, 0.30, true}}},
                       {.uid = kChair, .class_id = 5, .candidates = {{f.previous.find(kChair)->pose, 0.9, true}}}};
  Arrangement chosen = f.previous;
  chosen.step = 1;
  place(chosen, kTable, turned, 0.86);
  const auto sceneWithTable = [&](const Pose& table) {
    return concatenate(concatenate(floorCloud(), posed(f.model.find(kChair)->geometry, f.previous.find(kChair)->pose)),
                       posed(f.model.find(kTable)->geometry, table));
  };
  const PointCloud unmoved = sceneWithTable(old_pose), really_turned = sceneWithTable(turned);

  const StayResult r = keepStayers(f.model, f.previous, chosen, proposals, {}, &unmoved);
  ASSERT_EQ(r.kept.size(), 1u);
  EXPECT_EQ(r.kept[0].uid, kTable);
  EXPECT_TRUE(r.arrangement.find(kTable)->pose.isApprox(old_pose));
  EXPECT_DOUBLE_EQ(r.arrangement.find(kTable)->score, 0.86);

  EXPECT_TRUE(keepStayers(f.model, f.previous, chosen, proposals, {}, &really_turned).kept.empty());
  // Without the scan, or with the test off, the pose score alone decides: a turn.
  EXPECT_TRUE(keepStayers(f.model, f.previous, chosen, proposals).kept.empty());
  StayParams off;
  off.still_fraction = 2.0;
  EXPECT_TRUE(keepStayers(f.model, f.previous, chosen, proposals, off, &unmoved).kept.empty());
  StayParams bad;
  bad.still_distance = 0.0;
  EXPECT_THROW(keepStayers(f.model, f.previous, chosen, proposals, bad, &unmoved), InvalidArgument);
}

TEST(Stay, AnEmptyOldPlaceIsNotKept) {
  StayCase c;
  c.chosen.placements[3].score = 0.3;
  c.proposals.objects[1].candidates[1].score = 0.3;  // about as bad as the chosen pose, but below min_score
  EXPECT_TRUE(keepStayers(c.f.model, c.f.previous, c.chosen, c.proposals).kept.empty());
}

TEST(Stay, AnOldPlaceAnotherObjectNowTakesIsNotKept) {
  StayCase c;
  c.chosen.placements[1].pose = c.chair_old;  // the table moved to where the chair stood...
  c.proposals.objects[0].candidates[0].score = 0.2;  // ... and its own old place is empty
  EXPECT_TRUE(keepStayers(c.f.model, c.f.previous, c.chosen, c.proposals).kept.empty());
  StayParams no_check;
  no_check.max_overlap = 1.0;  // the intersection idea switched off
  EXPECT_EQ(keepStayers(c.f.model, c.f.previous, c.chosen, c.proposals, no_check).kept.size(), 1u);
}

TEST(Stay, AnObjectLeftOutReturnsWhenItsOldPlaceStillShowsIt) {
  StayCase c;
  c.chosen.placements.erase(c.chosen.placements.begin() + 3);
  const StayResult r = keepStayers(c.f.model, c.f.previous, c.chosen, c.proposals);
  ASSERT_EQ(r.kept.size(), 1u);
  EXPECT_FALSE(r.kept[0].was_placed);
  ASSERT_NE(r.arrangement.find(kChair), nullptr);
  EXPECT_TRUE(r.arrangement.find(kChair)->pose.isApprox(c.chair_old));
  c.proposals.objects[1].candidates[1].score = 0.55;  // below absent_min_score: gone stays gone
  EXPECT_TRUE(keepStayers(c.f.model, c.f.previous, c.chosen, c.proposals).kept.empty());
}

TEST(Stay, APlacementWithinTheUnmovedToleranceIsThePreviousPose) {
  StayCase c;
  const Pose near = Pose::floor(-0.99, 0.41, 0.05);  // 1.4 cm and 2.9 degrees off
  c.chosen.placements[3].pose = near;
  c.proposals.objects[1].candidates[1].score = 0.5;  // whatever the scores say
  const StayResult r = keepStayers(c.f.model, c.f.previous, c.chosen, c.proposals);
  ASSERT_EQ(r.kept.size(), 1u);
  EXPECT_TRUE(r.kept[0].chosen.isApprox(near));
  EXPECT_TRUE(r.arrangement.find(kChair)->pose.isApprox(c.chair_old));
}

TEST(Stay, NeighboursThatStoodThereBeforeDoNotOccupyThePlace) {
  StayCase c;
  // The books sit at their previous pose right beside the chair's old place: their boxes overlap, as they
  // did in the previous arrangement. The chair still stays.
  c.f.previous.placements[2].pose = Pose::floor(-1.0, 0.25, 0.0);
  c.chosen.placements[2].pose = c.f.previous.placements[2].pose;
  const StayResult r = keepStayers(c.f.model, c.f.previous, c.chosen, c.proposals);
  ASSERT_EQ(r.kept.size(), 1u);
  EXPECT_EQ(r.kept[0].uid, kChair);
}

// Scans for the unseen rule: the previous scan saw the floor, the table and the chair; the new one sees the
// table moved and either misses a disc of the room around the chair's place (nothing there, not even
// floor) or shows the floor where the chair stood (it was taken away).
PointCloud withoutDisc(const PointCloud& c, float x, float z, float radius) {
  std::vector<std::uint32_t> keep;
  for (std::uint32_t i = 0; i < c.size(); ++i)
    if (std::hypot(c.positions[i].x() - x, c.positions[i].z() - z) > radius) keep.push_back(i);
  return subset(c, keep);
}

TEST(Stay, AnObjectWhosePlaceTheScanMissedStays) {
  StayCase c;
  c.proposals.objects[1].candidates = {{c.chair_old, 0.0, true}};  // no scan point explains its old pose
  c.chosen.placements.erase(c.chosen.placements.begin() + 3);      // and the arrangement left it out
  const PointCloud before = concatenate(
      concatenate(floorCloud(), posed(c.f.model.find(kChair)->geometry, c.chair_old)),
      posed(c.f.model.find(kTable)->geometry, c.f.previous.find(kTable)->pose));
  const PointCloud missed = withoutDisc(newScan(c.f, false), -1.0f, 0.4f, 0.6f);
  const StayResult r = keepStayers(c.f.model, c.f.previous, c.chosen, c.proposals, {}, &missed, &before);
  ASSERT_EQ(r.kept.size(), 1u);
  EXPECT_EQ(r.kept[0].uid, kChair);
  EXPECT_TRUE(r.kept[0].unseen);
  EXPECT_EQ(r.kept[0].cells_now, 0u);
  EXPECT_GT(r.kept[0].cells_before, 120u);  // about 0.6 m x 0.6 m in 5 cm cells
  ASSERT_NE(r.arrangement.find(kChair), nullptr);
  EXPECT_TRUE(r.arrangement.find(kChair)->pose.isApprox(c.chair_old));
  EXPECT_DOUBLE_EQ(r.arrangement.find(kChair)->score, 0.9);  // its previous score: no pass takes it elsewhere
  // Kept at its old pose on a poor score, the same: the previous score stands.
  Arrangement poor = c.chosen;
  place(poor, kChair, c.chair_old, 0.05);
  const StayResult rp = keepStayers(c.f.model, c.f.previous, poor, c.proposals, {}, &missed, &before);
  ASSERT_EQ(rp.kept.size(), 1u);
  EXPECT_TRUE(rp.kept[0].was_placed);
  EXPECT_DOUBLE_EQ(rp.arrangement.find(kChair)->score, 0.9);

  // Taken away: the scan shows the floor it hid, so it is not kept.
  PointCloud gone = floorCloud();
  gone = concatenate(gone, posed(c.f.model.find(kTable)->geometry, c.f.table_new));
  EXPECT_TRUE(keepStayers(c.f.model, c.f.previous, c.chosen, c.proposals, {}, &gone, &before).kept.empty());
  // Without the scans, or with the rule off, nothing is decided on it.
  EXPECT_TRUE(keepStayers(c.f.model, c.f.previous, c.chosen, c.proposals).kept.empty());
  StayParams off;
  off.keep_unseen = false;
  EXPECT_TRUE(keepStayers(c.f.model, c.f.previous, c.chosen, c.proposals, off, &missed, &before).kept.empty());
}

TEST(Stay, AnObjectWhosePlaceTheScanMissedStaysRatherThanTakeAnotherColoursPlace) {
  // The red chair's place is missed by the scan; the arrangement moved it 2 m onto a box of its shape.
  StayCase c;
  const Pose elsewhere = Pose::floor(1.0, 1.5, 0.0);
  c.proposals.objects[1].candidates = {{elsewhere, 0.8, false}, {c.chair_old, 0.0, true}};
  c.chosen.placements[3].pose = elsewhere;
  c.chosen.placements[3].score = 0.8;
  const PointCloud& chair = c.f.model.find(kChair)->geometry;
  const Rgb grey{120, 120, 120}, red{200, 30, 30}, blue{30, 40, 190}, brown{120, 80, 40};
  PointCloud before;
  addPainted(before, floorCloud(), Pose::identity(), grey, 2, kFloor);
  addPainted(before, chair, c.chair_old, red, 5, kChair);
  addPainted(before, c.f.model.find(kTable)->geometry, c.f.previous.find(kTable)->pose, brown, 7, kTable);
  // The new scan: the table where it was, the disc around the chair's place missed, and at `elsewhere` a
  // box of the chair's shape in `paint`.
  const auto scanWith = [&](Rgb paint) {
    PointCloud s;
    addPainted(s, floorCloud(), Pose::identity(), grey, 0, kNoInstance);
    addPainted(s, c.f.model.find(kTable)->geometry, c.f.previous.find(kTable)->pose, brown, 0, kNoInstance);
    addPainted(s, chair, elsewhere, paint, 0, kNoInstance);
    return withoutDisc(s, -1.0f, 0.4f, 0.6f);
  };
  const auto keptAtOldPlace = [&](Rgb paint, const StayParams& params) {
    const PointCloud scan = scanWith(paint);
    const Appearance appearance(scan, &before);
    const StayResult r = keepStayers(c.f.model, c.f.previous, c.chosen, c.proposals, params, &scan, &before, &appearance);
    const Placement* p = r.arrangement.find(kChair);
    EXPECT_NE(p, nullptr);
    return p && p->pose.isApprox(c.chair_old);
  };
  EXPECT_TRUE(keptAtOldPlace(blue, {}));   // another object stands there: the chair stays where it was unseen
  EXPECT_FALSE(keptAtOldPlace(red, {}));   // the chair itself: it moved
  StayParams off;
  off.max_colour_off = 3.0;
  EXPECT_FALSE(keptAtOldPlace(blue, off));  // the colour test off: the arrangement's move stands
}

TEST(Stay, AnObjectWhosePlaceTheScanSeesOnlyInPartStaysWhenWhatIsSeenFitsIt) {
  // Something now hides most of the chair's place (a disc missing off its centre): a quarter or so of
  // the footprint cells seen before are seen now, and the previous pose scores 0.2 on that part.
  StayCase c;
  c.proposals.objects[1].candidates = {{c.chair_old, 0.2, true}};
  Arrangement poor = c.chosen;
  place(poor, kChair, c.chair_old, 0.2);
  const PointCloud before = concatenate(
      concatenate(floorCloud(), posed(c.f.model.find(kChair)->geometry, c.chair_old)),
      posed(c.f.model.find(kTable)->geometry, c.f.previous.find(kTable)->pose));
  const PointCloud hidden = withoutDisc(newScan(c.f, false), -1.15f, 0.4f, 0.35f);
  const StayResult r = keepStayers(c.f.model, c.f.previous, poor, c.proposals, {}, &hidden, &before);
  ASSERT_EQ(r.kept.size(), 1u);
  EXPECT_EQ(r.kept[0].uid, kChair);
  EXPECT_TRUE(r.kept[0].unseen);
  const double seen = double(r.kept[0].cells_now) / double(r.kept[0].cells_before);
  EXPECT_GT(seen, 0.1);  // beyond the unseen rule
  EXPECT_LE(seen, 0.5);
  EXPECT_DOUBLE_EQ(r.arrangement.find(kChair)->score, 0.9);
  // What is seen does not fit it (a fifth of the seen share or less, as an emptied place): not kept.
  Arrangement empty = poor;
  place(empty, kChair, c.chair_old, 0.1 * seen);
  EXPECT_TRUE(keepStayers(c.f.model, c.f.previous, empty, c.proposals, {}, &hidden, &before).kept.empty());
  // The rule off (its fraction at the unseen one's): not kept either.
  StayParams off;
  off.partly_seen_fraction = off.unseen_fraction;
  EXPECT_TRUE(keepStayers(c.f.model, c.f.previous, poor, c.proposals, off, &hidden, &before).kept.empty());
}

TEST(Stay, DisabledOrBadParameters) {
  const StayCase c;
  StayParams off;
  off.enabled = false;
  EXPECT_TRUE(keepStayers(c.f.model, c.f.previous, c.chosen, c.proposals, off).kept.empty());
  StayParams bad;
  bad.tolerance = -0.1;
  EXPECT_THROW(keepStayers(c.f.model, c.f.previous, c.chosen, c.proposals, bad), InvalidArgument);
  StayParams bad_place;
  bad_place.in_place_distance = -1.0;
  EXPECT_THROW(keepStayers(c.f.model, c.f.previous, c.chosen, c.proposals, bad_place), InvalidArgument);
  StayParams bad_partly;
  bad_partly.partly_seen_score = 1.5;
  EXPECT_THROW(keepStayers(c.f.model, c.f.previous, c.chosen, c.proposals, bad_partly), InvalidArgument);
  StayParams bad_colour;
  bad_colour.max_colour_off = std::nan("");
  EXPECT_THROW(keepStayers(c.f.model, c.f.previous, c.chosen, c.proposals, bad_colour), InvalidArgument);
}

}  // namespace
}  // namespace rescan::arrange
