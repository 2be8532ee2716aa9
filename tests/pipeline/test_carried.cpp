// Objects carried on moved furniture (carried.h): a small box on a table-sized box follows the table when
// the new scan shows it there, and is not invented on the table when it was taken off.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "engine/core/error.h"
#include "engine/pipeline/carried.h"
#include "engine/pipeline/label_fill.h"
#include "tests/support/fixtures.h"
#include "vdb/nearest_field.h"

namespace rescan::pipeline {
namespace {

constexpr std::int32_t kFloor = 0, kTable = 5, kBooks = 6, kChair = 7;

PointCloud posed(const PointCloud& c, const Pose& p) { return transformed(c, p); }

PointCloud floorCloud() {
  PointCloud f;
  for (int i = 0; i < 120; ++i)
    for (int j = 0; j < 120; ++j) {
      f.positions.push_back({-3.f + 0.05f * i, 0.f, -3.f + 0.05f * j});
      f.normals.push_back({0.f, 1.f, 0.f});
    }
  return f;
}

struct Fixture {
  TemporalModel model;
  Arrangement previous;
  Pose table_new = Pose::floor(1.4, 0.9, 1.2);
  Pose books_truth;  // where the books are when they travel with the table
};

// A table (1.0 x 0.75 x 0.7 m box, uid 5) with books (0.3 x 0.12 x 0.22 m, uid 6) on its top, a chair-sized
// box (uid 7) on the floor beside it, and the floor (uid 0, static). Object frames: x-z centred, y up from 0.
Fixture fixture() {
  Fixture f;
  f.model.objects = {{.uid = kFloor, .class_id = 2, .geometry = {}},
                     {.uid = kTable, .class_id = 7, .geometry = fixtures::boxSurface({-0.5f, 0.f, -0.35f}, {0.5f, 0.75f, 0.35f}, 0.02f)},
                     {.uid = kBooks, .class_id = 23, .geometry = fixtures::boxSurface({-0.15f, 0.f, -0.11f}, {0.15f, 0.12f, 0.11f}, 0.01f)},
                     {.uid = kChair, .class_id = 5, .geometry = fixtures::boxSurface({-0.25f, 0.f, -0.25f}, {0.25f, 0.9f, 0.25f}, 0.02f)}};
  f.model.objects[0].geometry.positions = {{0.f, 0.f, 0.f}};
  f.model.objects[0].geometry.normals = {{0.f, 1.f, 0.f}};
  f.previous.step = 0;
  f.previous.placements = {{.uid = kFloor, .pose = Pose::identity(), .score = 1.0},
                           {.uid = kTable, .pose = Pose::floor(-1.0, -0.5, 0.0), .score = 0.9},
                           {.uid = kBooks, .pose = Pose::floor(-0.8, -0.4, 0.4, 0.75), .score = 0.8},
                           {.uid = kChair, .pose = Pose::floor(-1.0, 0.4, 0.0), .score = 0.9}};
  f.model.arrangements = {f.previous};
  f.books_truth = f.table_new * f.previous.find(kTable)->pose.inverse() * f.previous.find(kBooks)->pose;
  return f;
}

// The new scan: floor, chair unmoved, table at its new pose, books on it (with_books) or nowhere.
PointCloud newScan(const Fixture& f, bool with_books) {
  PointCloud s = floorCloud();
  s = concatenate(s, posed(f.model.find(kChair)->geometry, f.previous.find(kChair)->pose));
  s = concatenate(s, posed(f.model.find(kTable)->geometry, f.table_new));
  if (with_books) s = concatenate(s, posed(f.model.find(kBooks)->geometry, f.books_truth));
  return s;
}

// What the arrangement chose: table and chair right, the books left at their old place (or left out).
Arrangement chosenWithBooksAtOldPlace(const Fixture& f, bool books_placed) {
  Arrangement a;
  a.step = 1;
  a.placements = {{.uid = kFloor, .pose = Pose::identity(), .score = 1.0},
                  {.uid = kTable, .pose = f.table_new, .score = 0.9}};
  if (books_placed) a.placements.push_back({.uid = kBooks, .pose = f.previous.find(kBooks)->pose, .score = 0.05});
  a.placements.push_back({.uid = kChair, .pose = f.previous.find(kChair)->pose, .score = 0.9});
  return a;
}

double yawBetween(const Pose& a, const Pose& b) {
  double d = b.yaw() - a.yaw();
  while (d > std::numbers::pi) d -= 2 * std::numbers::pi;
  while (d <= -std::numbers::pi) d += 2 * std::numbers::pi;
  return std::abs(d);
}

TEST(Carried, InfersThatTheBooksRestOnTheTableAndNothingElse) {
  const Fixture f = fixture();
  const std::vector<SupportRelation> rel = inferSupports(f.model, f.previous);
  ASSERT_EQ(rel.size(), 1u);
  EXPECT_EQ(rel[0].child, kBooks);
  EXPECT_EQ(rel[0].support, kTable);
  EXPECT_NEAR(rel[0].bottom, 0.75, 1e-6);
  EXPECT_NEAR(rel[0].surface, 0.75, 1e-6);
}

TEST(Carried, NoRelationWhenTheChildFloatsOrIsBesideTheSupport) {
  Fixture f = fixture();
  // 0.2 m above the top: not resting on it.
  f.previous.placements[2].pose = Pose::floor(-0.8, -0.4, 0.4, 0.95);
  EXPECT_TRUE(inferSupports(f.model, f.previous).empty());
  // At table height but beside the table's footprint.
  f.previous.placements[2].pose = Pose::floor(0.3, -0.5, 0.4, 0.75);
  EXPECT_TRUE(inferSupports(f.model, f.previous).empty());
}

TEST(Carried, TheBooksFollowTheMovedTable) {
  const Fixture f = fixture();
  const PointCloud scan = newScan(f, true);
  const NearestField field = vdb::buildNearestField(scan);
  const kernels::DeviceField dfield(nullptr, field);
  for (const bool placed : {true, false}) {
    SCOPED_TRACE(placed ? "books left at their old place" : "books left out");
    const CarryResult r = carryOnSupports(f.model, f.previous, chosenWithBooksAtOldPlace(f, placed), dfield, nullptr);
    ASSERT_EQ(r.decisions.size(), 1u);
    EXPECT_TRUE(r.decisions[0].applied);
    EXPECT_EQ(r.decisions[0].was_placed, placed);
    EXPECT_GT(r.decisions[0].carried_score, 0.8);
    EXPECT_LT(r.decisions[0].chosen_score, 0.1);
    EXPECT_EQ(r.applied, 1u);
    const Placement* books = r.arrangement.find(kBooks);
    ASSERT_NE(books, nullptr);
    EXPECT_LT(books->pose.distanceTo(f.books_truth), 0.02);
    EXPECT_LT(yawBetween(books->pose, f.books_truth), 2.0 * std::numbers::pi / 180.0);
    EXPECT_GT(books->score, 0.8);
    // Everything else as the arrangement chose it, sorted by uid.
    ASSERT_EQ(r.arrangement.placements.size(), 4u);
    for (std::size_t i = 1; i < r.arrangement.placements.size(); ++i)
      EXPECT_LT(r.arrangement.placements[i - 1].uid, r.arrangement.placements[i].uid);
    EXPECT_TRUE(r.arrangement.find(kTable)->pose.isApprox(f.table_new));
    EXPECT_TRUE(r.arrangement.find(kChair)->pose.isApprox(f.previous.find(kChair)->pose));
  }
}

TEST(Carried, TheBooksAreNotInventedOnATableTheyWereTakenOff) {
  const Fixture f = fixture();
  const PointCloud scan = newScan(f, false);
  const NearestField field = vdb::buildNearestField(scan);
  const kernels::DeviceField dfield(nullptr, field);
  for (const bool placed : {true, false}) {
    SCOPED_TRACE(placed ? "books left at their old place" : "books left out");
    const Arrangement chosen = chosenWithBooksAtOldPlace(f, placed);
    const CarryResult r = carryOnSupports(f.model, f.previous, chosen, dfield, nullptr);
    ASSERT_EQ(r.decisions.size(), 1u);
    EXPECT_FALSE(r.decisions[0].applied);
    EXPECT_LT(r.decisions[0].carried_score, 0.2);  // the empty table top alone does not explain books
    EXPECT_EQ(r.applied, 0u);
    ASSERT_EQ(r.arrangement.placements.size(), chosen.placements.size());
    EXPECT_EQ(r.arrangement.find(kBooks) != nullptr, placed);
  }
}

TEST(Carried, NothingHappensWhenTheSupportDidNotMoveOrTheCarryIsOff) {
  const Fixture f = fixture();
  const PointCloud scan = newScan(f, true);
  const NearestField field = vdb::buildNearestField(scan);
  const kernels::DeviceField dfield(nullptr, field);
  Arrangement still = f.previous;
  still.step = 1;
  const CarryResult r = carryOnSupports(f.model, f.previous, still, dfield, nullptr);
  EXPECT_TRUE(r.decisions.empty());
  ASSERT_EQ(r.relations.size(), 1u);
  EXPECT_TRUE(r.arrangement.find(kBooks)->pose.isApprox(f.previous.find(kBooks)->pose));
  CarryParams off;
  off.enabled = false;
  const CarryResult r2 = carryOnSupports(f.model, f.previous, chosenWithBooksAtOldPlace(f, true), dfield, nullptr, off);
  EXPECT_TRUE(r2.decisions.empty());
  EXPECT_TRUE(r2.arrangement.find(kBooks)->pose.isApprox(f.previous.find(kBooks)->pose));
}

TEST(Carried, AnotherPlacedObjectOfTheClassThereBlocksTheCarry) {
  Fixture f = fixture();
  f.model.objects.push_back({.uid = 8, .class_id = 23, .geometry = f.model.find(kBooks)->geometry});
  const PointCloud scan = newScan(f, true);
  const NearestField field = vdb::buildNearestField(scan);
  const kernels::DeviceField dfield(nullptr, field);
  Arrangement chosen = chosenWithBooksAtOldPlace(f, true);
  chosen.placements.push_back({.uid = 8, .pose = f.books_truth, .score = 0.9});
  const CarryResult r = carryOnSupports(f.model, f.previous, chosen, dfield, nullptr);
  ASSERT_EQ(r.decisions.size(), 1u);
  EXPECT_FALSE(r.decisions[0].applied);
}

TEST(Carried, BadInputThrows) {
  const Fixture f = fixture();
  const PointCloud scan = newScan(f, true);
  const NearestField field = vdb::buildNearestField(scan);
  const kernels::DeviceField dfield(nullptr, field);
  CarryParams bad;
  bad.min_score = 1.5;
  EXPECT_THROW(carryOnSupports(f.model, f.previous, f.previous, dfield, nullptr, bad), InvalidArgument);
  SupportParams sp;
  sp.contact = -1.0;
  EXPECT_THROW(inferSupports(f.model, f.previous, sp), InvalidArgument);
  Arrangement unknown = f.previous;
  unknown.placements.push_back({.uid = 99, .pose = Pose::identity(), .score = 0.5});
  EXPECT_THROW(inferSupports(f.model, unknown), InvalidArgument);
}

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

void expectSamePlacements(const Arrangement& a, const Arrangement& b) {
  ASSERT_EQ(a.placements.size(), b.placements.size());
  for (std::size_t i = 0; i < a.placements.size(); ++i) {
    EXPECT_EQ(a.placements[i].uid, b.placements[i].uid);
    EXPECT_TRUE(a.placements[i].pose.isApprox(b.placements[i].pose));
    EXPECT_DOUBLE_EQ(a.placements[i].score, b.placements[i].score);
  }
}

// Lookalikes: three identical chairs (uids 10, 11, 12) in a row at A, B, C. In the new scan chair 12 is
// gone and chair 11 moved to D, 1.44 m from B and 1.70 m from C.
constexpr std::int32_t kC10 = 10, kC11 = 11, kC12 = 12;
struct LookalikeCase {
  TemporalModel model;
  Arrangement previous;
  Pose A = Pose::floor(-2.0, 0.0, 0.0), B = Pose::floor(0.0, 0.0, 0.0), C = Pose::floor(2.0, 0.0, 0.0),
       D = Pose::floor(0.8, 1.2, 0.3);
  ProposalSet proposals;
  LookalikeCase() {
    const PointCloud chair = fixtures::boxSurface({-0.25f, 0.f, -0.25f}, {0.25f, 0.9f, 0.25f}, 0.05f);
    model.objects = {{.uid = kFloor, .class_id = 2, .geometry = {}},
                     {.uid = kC10, .class_id = 5, .geometry = chair},
                     {.uid = kC11, .class_id = 5, .geometry = chair},
                     {.uid = kC12, .class_id = 5, .geometry = chair}};
    model.objects[0].geometry.positions = {{0.f, 0.f, 0.f}};
    previous.step = 0;
    previous.placements = {{kFloor, Pose::identity(), 1.0}, {kC10, A, 0.9}, {kC11, B, 0.9}, {kC12, C, 0.9}};
    model.arrangements = {previous};
    // Every chair's proposals: A and D score well (a chair stands there), B and C are empty.
    for (const std::int32_t uid : {kC10, kC11, kC12})
      proposals.objects.push_back({.uid = uid, .class_id = 5, .candidates = {{A, 0.9, uid == kC10}, {D, 0.8, false}}});
  }
  Arrangement chosen(std::vector<Placement> chairs) const {
    Arrangement a;
    a.step = 1;
    a.placements = {{kFloor, Pose::identity(), 1.0}};
    for (auto& p : chairs) a.placements.push_back(p);
    return a;
  }
};

TEST(Lookalikes, TheNearerChairTakesThePlaceAndTheFarOneIsLeftOut) {
  const LookalikeCase c;
  // The arrangement moved the far chair 12 to D and kept chair 11 on its empty place.
  const Arrangement chosen = c.chosen({{kC10, c.A, 0.9}, {kC11, c.B, 0.05}, {kC12, c.D, 0.75}});
  const LookalikeResult r = assignLookalikes(c.model, c.previous, chosen, c.proposals);
  ASSERT_NE(r.arrangement.find(kC11), nullptr);
  EXPECT_TRUE(r.arrangement.find(kC11)->pose.isApprox(c.D));
  EXPECT_DOUBLE_EQ(r.arrangement.find(kC11)->score, 0.8);
  EXPECT_EQ(r.arrangement.find(kC12), nullptr) << "its place went to chair 11";
  EXPECT_TRUE(r.arrangement.find(kC10)->pose.isApprox(c.A));
  ASSERT_EQ(r.changed.size(), 2u);
  EXPECT_EQ(r.changed[0].uid, kC11);
  EXPECT_TRUE(r.changed[0].placed);
  EXPECT_EQ(r.changed[0].slot_of, kC12);
  EXPECT_EQ(r.changed[1].uid, kC12);
  EXPECT_FALSE(r.changed[1].placed);
  // Placements stay sorted by uid.
  for (std::size_t i = 1; i < r.arrangement.placements.size(); ++i)
    EXPECT_LT(r.arrangement.placements[i - 1].uid, r.arrangement.placements[i].uid);
}

TEST(Lookalikes, OffOrWithoutLeastMotionTheArrangementsChoiceStands) {
  // Without least motion (the hysteresis idea off, as its ablation row runs) both matchings fill the two
  // places the scan shows, so nothing prefers moving chair 11 over chair 12.
  const LookalikeCase c;
  const Arrangement chosen = c.chosen({{kC10, c.A, 0.9}, {kC11, c.B, 0.05}, {kC12, c.D, 0.75}});
  LookalikeParams off, no_motion;
  off.enabled = false;
  no_motion.least_motion = false;
  for (const LookalikeParams& p : {off, no_motion}) {
    const LookalikeResult r = assignLookalikes(c.model, c.previous, chosen, c.proposals, p);
    EXPECT_TRUE(r.changed.empty());
    expectSamePlacements(r.arrangement, chosen);
  }
}

TEST(Lookalikes, AChairThePreviousScanDidNotShowIsChargedAsTakenAway) {
  LookalikeCase c;
  c.previous.placements[2].score = 0.1;  // chair 11 was not seen at B last time
  const Arrangement chosen = c.chosen({{kC10, c.A, 0.9}, {kC11, c.B, 0.05}, {kC12, c.D, 0.75}});
  const LookalikeResult r = assignLookalikes(c.model, c.previous, chosen, c.proposals);
  EXPECT_TRUE(r.changed.empty());
  EXPECT_TRUE(r.arrangement.find(kC12)->pose.isApprox(c.D));
}

TEST(Lookalikes, UnmovedObjectsKeepTheirPlaces) {
  LookalikeCase c;
  // Nothing moved; every chair's proposals hold all three places equally well.
  for (auto& op : c.proposals.objects) op.candidates = {{c.A, 0.9, false}, {c.B, 0.9, false}, {c.C, 0.9, false}};
  const Arrangement chosen = c.chosen({{kC10, c.A, 0.9}, {kC11, c.B, 0.9}, {kC12, c.C, 0.9}});
  const LookalikeResult r = assignLookalikes(c.model, c.previous, chosen, c.proposals);
  EXPECT_TRUE(r.changed.empty());
  expectSamePlacements(r.arrangement, chosen);
}

TEST(Lookalikes, AMovedObjectTakesTheNearerOfTwoPlacesTheScanShowsIt) {
  // One table moved: the arrangement put it 2.6 m away, where a lookalike appeared; an unoccupied
  // proposal 1.7 m away explains it as well, so it goes there (the far one becomes a new object).
  LookalikeCase c;
  c.model.objects.resize(2);  // floor and chair 10 only
  c.previous.placements.resize(2);
  c.model.arrangements = {c.previous};
  const Pose near = Pose::floor(-2.0, 1.7, 0.0), far = Pose::floor(0.6, 0.0, 0.0);
  c.proposals.objects = {{.uid = kC10, .class_id = 5, .candidates = {{far, 0.85, false}, {near, 0.8, false}}}};
  const Arrangement chosen = c.chosen({{kC10, far, 0.85}});
  const LookalikeResult r = assignLookalikes(c.model, c.previous, chosen, c.proposals);
  ASSERT_EQ(r.changed.size(), 1u);
  EXPECT_TRUE(r.arrangement.find(kC10)->pose.isApprox(near));
  EXPECT_EQ(r.changed[0].slot_of, 0);  // an unoccupied proposal
  // Occupied by another object there, or scoring under proposal_score: the arrangement's choice stays.
  LookalikeCase occupied = c;
  occupied.model.objects.push_back({.uid = 20, .class_id = 7, .geometry = fixtures::boxSurface({-0.5f, 0.f, -0.5f}, {0.5f, 0.7f, 0.5f}, 0.05f)});
  Arrangement with_table = chosen;
  with_table.placements.push_back({20, near, 0.9});
  EXPECT_TRUE(assignLookalikes(occupied.model, c.previous, with_table, c.proposals).changed.empty());
  LookalikeParams overlapping;  // the occupancy check off: the table's place is a slot too
  overlapping.max_overlap = 1.0;
  const LookalikeResult ro = assignLookalikes(occupied.model, c.previous, with_table, c.proposals, overlapping);
  ASSERT_EQ(ro.changed.size(), 1u);
  EXPECT_TRUE(ro.arrangement.find(kC10)->pose.isApprox(near));
  LookalikeParams strict;
  strict.proposal_score = 0.82;
  EXPECT_TRUE(assignLookalikes(c.model, c.previous, chosen, c.proposals, strict).changed.empty());
}

TEST(Lookalikes, BadInputThrows) {
  const LookalikeCase c;
  const Arrangement chosen = c.chosen({{kC10, c.A, 0.9}, {kC11, c.B, 0.05}, {kC12, c.D, 0.75}});
  LookalikeParams bad;
  bad.match_radius = -1.0;
  EXPECT_THROW(assignLookalikes(c.model, c.previous, chosen, c.proposals, bad), InvalidArgument);
  bad = {};
  bad.slot_score = 1.5;
  EXPECT_THROW(assignLookalikes(c.model, c.previous, chosen, c.proposals, bad), InvalidArgument);
  Arrangement unknown = chosen;
  unknown.placements.push_back({99, c.A, 0.9});
  EXPECT_THROW(assignLookalikes(c.model, c.previous, unknown, c.proposals), InvalidArgument);
}

// A re-identified chair whose model (cut from a view that hid its legs) holds only the seat and back: the
// legs in the new scan, below the model's box, join it through the label fill's growth.
TEST(LabelFill, LegsBelowAModelThatLacksThemJoinIt) {
  TemporalModel model;
  model.objects = {{.uid = kFloor, .class_id = 2, .geometry = {}},
                   {.uid = kChair, .class_id = 5, .geometry = fixtures::boxSurface({-0.25f, 0.45f, -0.25f}, {0.25f, 0.9f, 0.25f}, 0.03f)}};
  model.objects[0].geometry.positions = {{0.f, 0.f, 0.f}};
  Arrangement arrangement;
  const Pose at = Pose::floor(0.5, -0.5, 0.3);
  arrangement.placements = {{.uid = kFloor, .pose = Pose::identity(), .score = 1.0}, {.uid = kChair, .pose = at, .score = 0.8}};
  PointCloud scan = floorCloud();
  const std::size_t floor_n = scan.size();
  const PointCloud seat = posed(model.objects[1].geometry, at);
  scan = concatenate(scan, seat);
  const std::size_t seat_end = scan.size();
  for (const float x : {-0.22f, 0.22f})
    for (const float z : {-0.22f, 0.22f})
      for (int k = 0; k < 22; ++k) {
        scan.positions.push_back(at.apply(Vec3f(x, 0.02f + 0.02f * k, z)));
        scan.normals.push_back({1.f, 0.f, 0.f});
      }
  std::vector<std::uint8_t> is_static(scan.size(), 0);
  std::vector<std::int32_t> labels(scan.size(), kNoInstance);
  for (std::size_t i = 0; i < floor_n; ++i) {
    is_static[i] = 1;
    labels[i] = kFloor;
  }
  for (std::size_t i = floor_n; i < seat_end; ++i) labels[i] = kChair;
  std::vector<std::int32_t> grown = labels;
  const FillResult r = fillLabels(scan, is_static, model, arrangement, grown);
  EXPECT_EQ(r.grown, scan.size() - seat_end);
  for (std::size_t i = seat_end; i < scan.size(); ++i) EXPECT_EQ(grown[i], kChair) << "leg point " << i;
  FillParams old;
  old.grow_below = 0.f;
  std::vector<std::int32_t> kept = labels;
  EXPECT_EQ(fillLabels(scan, is_static, model, arrangement, kept, old).grown, 0u);
  old.grow_below = -1.f;
  EXPECT_THROW(fillLabels(scan, is_static, model, arrangement, kept, old), InvalidArgument);
}

}  // namespace
}  // namespace rescan::pipeline
