// Lookalikes matched by least motion (lookalikes.h): identical chairs fill the places the scan shows them,
// moving as little as possible.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "engine/core/error.h"
#include "engine/arrange/lookalikes.h"
#include "tests/arrange/passes_fixtures.h"
#include "tests/support/fixtures.h"

namespace rescan::arrange {
namespace {

using namespace rescan::passes_fixtures;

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

TEST(Lookalikes, AChairFoundGoneLosesToALookalikeSeenLastTimeHoweverFarThatMoved) {
  // Chair 12 was found gone last time (the previous arrangement leaves it out). Chair 11 moved 3.5 m from B
  // to E, more than unseen_motion; the arrangement put chair 12 there. The chair seen last time takes E.
  LookalikeCase c;
  c.previous.placements.pop_back();
  const Pose E = Pose::floor(0.0, 3.5, 0.0);
  for (auto& op : c.proposals.objects) op.candidates = {{c.A, 0.9, op.uid == kC10}, {E, 0.8, false}};
  const Arrangement chosen = c.chosen({{kC10, c.A, 0.9}, {kC11, c.B, 0.05}, {kC12, E, 0.8}});
  const LookalikeResult r = assignLookalikes(c.model, c.previous, chosen, c.proposals);
  ASSERT_NE(r.arrangement.find(kC11), nullptr);
  EXPECT_TRUE(r.arrangement.find(kC11)->pose.isApprox(E));
  EXPECT_EQ(r.arrangement.find(kC12), nullptr) << "chair 12 stays gone";
  // Where no chair seen last time can fill the place, the chair found gone keeps it.
  for (auto& op : c.proposals.objects)
    if (op.uid != kC12) op.candidates = {{c.A, 0.9, op.uid == kC10}};
  const LookalikeResult alone = assignLookalikes(c.model, c.previous, chosen, c.proposals);
  ASSERT_NE(alone.arrangement.find(kC12), nullptr);
  EXPECT_TRUE(alone.arrangement.find(kC12)->pose.isApprox(E));
}

TEST(Lookalikes, AChairStillExplainingItsOldPlaceKeepsItWhateverItsNeighboursDo) {
  // Nothing moved. Chair 11's place went unseen (placed there scoring 0.05); its proposals find chair 10's
  // place, and chair 10's find another place D (a proposal on clutter). Filling every slot would move chair
  // 10 to D and chair 11 onto chair 10's place; chair 10 still explains its old place, so it keeps it.
  LookalikeCase c;
  c.proposals.objects = {{.uid = kC10, .class_id = 5, .candidates = {{c.A, 0.9, true}, {c.D, 0.8, false}}},
                         {.uid = kC11, .class_id = 5, .candidates = {{c.A, 0.88, false}}},
                         {.uid = kC12, .class_id = 5, .candidates = {{c.C, 0.9, true}}}};
  const Arrangement chosen = c.chosen({{kC10, c.A, 0.9}, {kC11, c.B, 0.05}, {kC12, c.C, 0.9}});
  const LookalikeResult r = assignLookalikes(c.model, c.previous, chosen, c.proposals);
  EXPECT_TRUE(r.changed.empty());
  expectSamePlacements(r.arrangement, chosen);
  LookalikeParams unpinned;
  unpinned.pin_unmoved = false;
  const LookalikeResult u = assignLookalikes(c.model, c.previous, chosen, c.proposals, unpinned);
  ASSERT_NE(u.arrangement.find(kC10), nullptr);
  EXPECT_TRUE(u.arrangement.find(kC10)->pose.isApprox(c.D)) << "without the pin, one more slot filled wins";
  EXPECT_TRUE(u.arrangement.find(kC11)->pose.isApprox(c.A));
}

TEST(Lookalikes, AChairWhosePlaceIsSeenOnlyInPartStillHoldsIt) {
  // Nothing moved. The scan shows chair 10's place only in part: at its previous pose it scores 0.35, below
  // slot_score, while chair 11's model (whose own place went unseen) fits that part at 0.88, and chair 10's
  // proposals find another place D (clutter). At its previous pose above pin_score, chair 10 holds A.
  LookalikeCase c;
  c.proposals.objects = {{.uid = kC10, .class_id = 5, .candidates = {{c.D, 0.8, false}, {c.A, 0.35, true}}},
                         {.uid = kC11, .class_id = 5, .candidates = {{c.A, 0.88, false}}},
                         {.uid = kC12, .class_id = 5, .candidates = {{c.C, 0.9, true}}}};
  const Arrangement chosen = c.chosen({{kC10, c.A, 0.35}, {kC11, c.B, 0.05}, {kC12, c.C, 0.9}});
  const LookalikeResult r = assignLookalikes(c.model, c.previous, chosen, c.proposals);
  EXPECT_TRUE(r.changed.empty());
  expectSamePlacements(r.arrangement, chosen);
  LookalikeParams strict;
  strict.pin_score = 0.5;  // only slot_score's placements hold their places
  const LookalikeResult u = assignLookalikes(c.model, c.previous, chosen, c.proposals, strict);
  ASSERT_NE(u.arrangement.find(kC10), nullptr);
  EXPECT_TRUE(u.arrangement.find(kC10)->pose.isApprox(c.D)) << "its place is a free slot then";
  ASSERT_NE(u.arrangement.find(kC11), nullptr);
  EXPECT_TRUE(u.arrangement.find(kC11)->pose.isApprox(c.A));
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
  bad = {};
  bad.pin_score = -0.1;
  EXPECT_THROW(assignLookalikes(c.model, c.previous, chosen, c.proposals, bad), InvalidArgument);
  Arrangement unknown = chosen;
  unknown.placements.push_back({99, c.A, 0.9});
  EXPECT_THROW(assignLookalikes(c.model, c.previous, unknown, c.proposals), InvalidArgument);
}

}  // namespace
}  // namespace rescan::arrange

namespace rescan::arrange {
namespace {

// Two identical night stands (uids 20, 21; red and blue) swapped places: shape and place cannot tell the
// swap from "nothing moved", colour can. The arrangement left each at its old place.
struct SwapCase {
  TemporalModel model;
  Arrangement previous, chosen;
  Pose P = Pose::floor(-1.0, 0.0, 0.0), Q = Pose::floor(1.5, 0.5, 0.0);
  ProposalSet proposals;
  PointCloud before, now;  // the previous segmented scan and the new scan, coloured
  static constexpr Rgb kRed{200, 40, 40}, kBlue{40, 60, 190};
  SwapCase() {
    const PointCloud stand = fixtures::boxSurface({-0.25f, 0.f, -0.2f}, {0.25f, 0.6f, 0.2f}, 0.02f);
    model.objects = {{.uid = 0, .class_id = 2, .geometry = {}},
                     {.uid = 20, .class_id = 32, .geometry = stand},
                     {.uid = 21, .class_id = 32, .geometry = stand}};
    model.objects[0].geometry.positions = {{0.f, 0.f, 0.f}};
    previous.step = 0;
    previous.placements = {{0, Pose::identity(), 1.0}, {20, P, 0.9}, {21, Q, 0.9}};
    model.arrangements = {previous};
    chosen = previous;
    chosen.step = 1;
    for (const std::int32_t uid : {20, 21})
      proposals.objects.push_back({.uid = uid, .class_id = 32, .candidates = {{P, 0.9, uid == 20}, {Q, 0.9, uid == 21}}});
    const auto add = [](PointCloud& c, const PointCloud& g, const Pose& pose, Rgb colour, std::int32_t uid) {
      addPainted(c, g, pose, colour, 32, uid);
    };
    add(before, stand, P, kRed, 20);
    add(before, stand, Q, kBlue, 21);
    add(now, stand, P, kBlue, kNoInstance);  // the blue one stands where the red one stood
    add(now, stand, Q, kRed, kNoInstance);
    now.class_id.clear();
    now.instance_id.clear();
  }
  // Each model fits the other's place with `score` (its own with 0.9).
  void fitOthersPlaces(double score) {
    for (auto& op : proposals.objects)
      op.candidates = op.uid == 20 ? std::vector<PoseCandidate>{{P, 0.9, true}, {Q, score, false}}
                                   : std::vector<PoseCandidate>{{Q, 0.9, true}, {P, score, false}};
  }
  // The same case with nothing swapped: the new scan shows each colour where it was.
  SwapCase unswapped() const {
    SwapCase same = *this;
    same.now = same.before;
    same.now.class_id.clear();
    same.now.instance_id.clear();
    return same;
  }
};

// Each night stand took the other's place, with its proposal there scoring `score`.
void expectSwapped(const SwapCase& c, const LookalikeResult& r, double score) {
  ASSERT_EQ(r.changed.size(), 2u);
  EXPECT_TRUE(r.arrangement.find(20)->pose.isApprox(c.Q));
  EXPECT_DOUBLE_EQ(r.arrangement.find(20)->score, score);
  EXPECT_TRUE(r.arrangement.find(21)->pose.isApprox(c.P));
}

TEST(Lookalikes, IdsFollowTheColourOfSwappedLookalikes) {
  const SwapCase c;
  const Appearance appearance(c.now, &c.before);
  ASSERT_TRUE(appearance.reference(20).has_value());
  const LookalikeResult r = assignLookalikes(c.model, c.previous, c.chosen, c.proposals, {}, &appearance);
  ASSERT_EQ(r.changed.size(), 2u);
  EXPECT_TRUE(r.arrangement.find(20)->pose.isApprox(c.Q));
  EXPECT_TRUE(r.arrangement.find(21)->pose.isApprox(c.P));
  // Without colour (or with the same colour on both) nothing moved.
  EXPECT_TRUE(assignLookalikes(c.model, c.previous, c.chosen, c.proposals).changed.empty());
  LookalikeParams no_colour;
  no_colour.colour_weight = 0.0;
  EXPECT_TRUE(assignLookalikes(c.model, c.previous, c.chosen, c.proposals, no_colour, &appearance).changed.empty());
}

TEST(Lookalikes, SwappedLookalikesOfDifferentShapeFollowTheirColourToo) {
  // As above, but each model fits the other's place far less well than the model already there (0.55
  // against 0.9: a partial view completed it differently), beyond score_tolerance. The colours say who
  // stands where, so a proposal explaining scan points there at all (slot_score) fills the place.
  SwapCase c;
  c.fitOthersPlaces(0.55);
  const Appearance appearance(c.now, &c.before);
  expectSwapped(c, assignLookalikes(c.model, c.previous, c.chosen, c.proposals, {}, &appearance), 0.55);
  // Below slot_score the place is not explained by that model at all: nothing moves.
  SwapCase poor = c;
  for (auto& op : poor.proposals.objects) op.candidates.back().score = 0.35;
  EXPECT_TRUE(assignLookalikes(poor.model, poor.previous, poor.chosen, poor.proposals, {}, &appearance).changed.empty());
  // Not swapped (each shows its own colour): the poorer fits elsewhere are no reason to move.
  const SwapCase same = c.unswapped();
  const Appearance own(same.now, &same.before);
  EXPECT_TRUE(assignLookalikes(same.model, same.previous, same.chosen, same.proposals, {}, &own).changed.empty());
}

TEST(ColourScore, APoseShowingAnotherColourScoresLessThanOneShowingTheObjectsOwn) {
  const SwapCase c;  // each model scores 0.9 at both places; the red one now stands at Q
  const Appearance appearance(c.now, &c.before);
  const ProposalSet w = weighByColour(c.proposals, c.model, appearance);
  const ObjectProposals& red = *w.find(20);
  ASSERT_EQ(red.candidates.size(), 2u);
  EXPECT_TRUE(red.candidates[0].pose.isApprox(c.Q));  // its own colour there: best first now
  EXPECT_DOUBLE_EQ(red.candidates[0].score, 0.9);
  EXPECT_LT(red.candidates[1].score, 0.5);            // blue at P, far beyond the noise
  EXPECT_TRUE(red.candidates[1].from_history);
  // Nothing swapped: the old place shows the object's own colour and keeps its score, first.
  const SwapCase same = c.unswapped();
  const Appearance own(same.now, &same.before);
  const ObjectProposals unswapped_red = *weighByColour(same.proposals, same.model, own).find(20);
  EXPECT_TRUE(unswapped_red.candidates[0].pose.isApprox(c.P));
  EXPECT_DOUBLE_EQ(unswapped_red.candidates[0].score, 0.9);
  EXPECT_LT(unswapped_red.candidates[1].score, 0.5);
  // No colour evidence: the scores stand.
  const Appearance none(c.now, nullptr);
  EXPECT_EQ(weighByColour(c.proposals, c.model, none), c.proposals);
  ColourScoreParams off;
  off.enabled = false;
  EXPECT_EQ(weighByColour(c.proposals, c.model, appearance, off), c.proposals);
  ColourScoreParams bad;
  bad.weight = -1.0;
  EXPECT_THROW(weighByColour(c.proposals, c.model, appearance, bad), InvalidArgument);
  ProposalSet unknown = c.proposals;
  unknown.objects.push_back({.uid = 99, .class_id = 32, .candidates = {}});
  EXPECT_THROW(weighByColour(unknown, c.model, appearance), InvalidArgument);
}

TEST(Lookalikes, LookalikesOfCloserPaintsThatSwappedFollowTheColoursAtBothPlaces) {
  // Two blues 0.07 apart (less than colour_noise, so neither place alone is evidence), the models fitting
  // each other's places 0.3 worse than their own (beyond score_tolerance): each place shows the other's
  // colour, and together that is a swap.
  SwapCase c;
  const Rgb blue{40, 60, 190}, bluer{40, 70, 205};
  const auto paint = [&](PointCloud& cloud, Rgb at_p, Rgb at_q) {
    for (std::size_t i = 0; i < cloud.size(); ++i) cloud.colors[i] = cloud.positions[i].x() < 0.25f ? at_p : at_q;
  };
  paint(c.before, blue, bluer);
  paint(c.now, bluer, blue);
  c.fitOthersPlaces(0.6);
  const Appearance appearance(c.now, &c.before);
  expectSwapped(c, assignLookalikes(c.model, c.previous, c.chosen, c.proposals, {}, &appearance), 0.6);
  // Without the two-place rule the colours are within noise: nothing moves.
  LookalikeParams off;
  off.swap_colour_gain = 0.0;
  EXPECT_TRUE(assignLookalikes(c.model, c.previous, c.chosen, c.proposals, off, &appearance).changed.empty());
  // Not swapped: each shows its own colour best at its own place.
  const SwapCase same = c.unswapped();
  const Appearance own(same.now, &same.before);
  EXPECT_TRUE(assignLookalikes(same.model, same.previous, same.chosen, same.proposals, {}, &own).changed.empty());
  // One place alone showing the other colour (the second shows both as they were): no swap.
  SwapCase half = c;
  paint(half.now, bluer, bluer);
  const Appearance one_place(half.now, &half.before);
  EXPECT_TRUE(assignLookalikes(half.model, half.previous, half.chosen, half.proposals, {}, &one_place).changed.empty());
  LookalikeParams bad;
  bad.swap_colour_gain = -0.1;
  EXPECT_THROW(assignLookalikes(c.model, c.previous, c.chosen, c.proposals, bad, &appearance), InvalidArgument);
}

TEST(Lookalikes, ObjectsOfTwoClassesThatSwappedFollowTheirColoursAndKeepThePlacesTheyTook) {
  // The blue night stand's class is a guess ("box": an object the first scan did not show is classed by its
  // extents), so the two are no lookalikes of one class; the colours at both places still say they swapped.
  SwapCase c;
  c.model.objects[2].class_id = 29;
  c.proposals.objects[1].class_id = 29;
  c.fitOthersPlaces(0.6);
  // A third night stand (red, as uid 20) stood 0.5 m from Q and is gone from its place; its proposal at Q
  // scores 0.9. By least motion it would take Q from uid 20, whose swap the colours showed.
  const PointCloud stand = c.model.find(20)->geometry;
  const Pose R = Pose::floor(1.5, 1.0, 0.0);
  c.model.objects.push_back({.uid = 22, .class_id = 32, .geometry = stand});
  c.previous.placements.push_back({22, R, 0.9});
  c.model.arrangements = {c.previous};
  c.proposals.objects.push_back({.uid = 22, .class_id = 32, .candidates = {{c.Q, 0.9, false}}});
  addPainted(c.before, stand, R, SwapCase::kRed, 32, 22);
  const Appearance appearance(c.now, &c.before);
  const LookalikeResult r = assignLookalikes(c.model, c.previous, c.chosen, c.proposals, {}, &appearance);
  ASSERT_NE(r.arrangement.find(20), nullptr);
  ASSERT_NE(r.arrangement.find(21), nullptr);
  EXPECT_TRUE(r.arrangement.find(20)->pose.isApprox(c.Q));
  EXPECT_DOUBLE_EQ(r.arrangement.find(20)->score, 0.6);
  EXPECT_TRUE(r.arrangement.find(21)->pose.isApprox(c.P));
  EXPECT_EQ(r.arrangement.find(22), nullptr);
  ASSERT_EQ(r.changed.size(), 2u);  // one decision per uid
  EXPECT_EQ(r.changed[0].uid, 20);
  EXPECT_EQ(r.changed[0].slot_of, 21);
  EXPECT_EQ(r.changed[1].uid, 21);
  // Without the two-place rule, or not swapped: each stays.
  LookalikeParams off;
  off.swap_colour_gain = 0.0;
  const LookalikeResult kept = assignLookalikes(c.model, c.previous, c.chosen, c.proposals, off, &appearance);
  EXPECT_TRUE(kept.arrangement.find(20)->pose.isApprox(c.P));
  EXPECT_TRUE(kept.arrangement.find(21)->pose.isApprox(c.Q));
  const SwapCase same = c.unswapped();
  const Appearance own(same.now, &same.before);
  const LookalikeResult unswapped = assignLookalikes(same.model, same.previous, same.chosen, same.proposals, {}, &own);
  EXPECT_TRUE(unswapped.arrangement.find(20)->pose.isApprox(c.P));
  EXPECT_TRUE(unswapped.arrangement.find(21)->pose.isApprox(c.Q));
}

TEST(Lookalikes, ALookalikeThePreviousScanDidNotShowTakesItsModelsColour) {
  // As in the swap above, but the previous scan did not show the red night stand (hidden behind the bed):
  // without a reference colour it was pinned at its old place, where the blue one stands now, and the
  // swap was missed. Its model's colour (fused from earlier scans) is the reference then.
  SwapCase c;
  PointCloud hidden;
  for (std::size_t i = 0; i < c.before.size(); ++i)
    if (c.before.instance_id[i] != 20) hidden.appendFrom(c.before, i);
  c.model.objects[1].geometry.colors.assign(c.model.objects[1].geometry.size(), SwapCase::kRed);
  c.model.objects[2].geometry.colors.assign(c.model.objects[2].geometry.size(), SwapCase::kBlue);
  const Appearance with_model(c.now, &hidden, {}, &c.model);
  ASSERT_TRUE(with_model.reference(20).has_value());
  const LookalikeResult r = assignLookalikes(c.model, c.previous, c.chosen, c.proposals, {}, &with_model);
  EXPECT_TRUE(r.arrangement.find(20)->pose.isApprox(c.Q));
  EXPECT_TRUE(r.arrangement.find(21)->pose.isApprox(c.P));
  const Appearance scan_only(c.now, &hidden);
  EXPECT_FALSE(scan_only.reference(20).has_value());
  const LookalikeResult old = assignLookalikes(c.model, c.previous, c.chosen, c.proposals, {}, &scan_only);
  ASSERT_NE(old.arrangement.find(20), nullptr);
  EXPECT_TRUE(old.arrangement.find(20)->pose.isApprox(c.P));
}

TEST(Lookalikes, ARescanWhiteBalanceShiftIsNoEvidence) {
  SwapCase c;
  // Not swapped, every colour 5 % darker in the new scan.
  c.now.colors.clear();
  for (std::size_t i = 0; i < c.before.size(); ++i) {
    const Rgb& b = c.before.colors[i];
    c.now.colors.push_back({std::uint8_t(b[0] * 0.95), std::uint8_t(b[1] * 0.95), std::uint8_t(b[2] * 0.95)});
  }
  c.now.positions = c.before.positions;
  c.now.normals = c.before.normals;
  const Appearance appearance(c.now, &c.before);
  EXPECT_TRUE(assignLookalikes(c.model, c.previous, c.chosen, c.proposals, {}, &appearance).changed.empty());
}

}  // namespace
}  // namespace rescan::arrange
