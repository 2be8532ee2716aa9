// reidentifyPiece: a lost object's model found in an unexplained piece of the scan that shows only part of
// it; a piece of another shape or colour is no one's. updateModel takes such a piece back for the object
// instead of making it a new object.
#include "engine/transfer/reidentify.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "engine/core/error.h"
#include "engine/core/motion.h"
#include "engine/transfer/model_update.h"
#include "tests/support/fixtures.h"

namespace rescan::transfer {
namespace {

constexpr std::int32_t kFloor = 0, kChair = 7, kTall = 8;

void paint(PointCloud& c, Rgb rgb) { c.colors.assign(c.size(), rgb); }

// Floor, a chair (seat and back) and a tall narrow box, all dynamic but the floor; the chair is lost.
TemporalModel lostChairModel() {
  TemporalModel m;
  PointCloud floor;
  floor.positions = {{0.f, 0.f, 0.f}};
  PointCloud chair = fixtures::seatAndBack(0.01f);
  paint(chair, {200, 40, 40});
  PointCloud tall = fixtures::boxSurface({-0.1f, 0.f, -0.1f}, {0.1f, 1.2f, 0.1f}, 0.01f);
  paint(tall, {200, 40, 40});
  m.objects = {{.uid = kFloor, .class_id = 2, .geometry = floor},
               {.uid = kChair, .class_id = 5, .geometry = chair},
               {.uid = kTall, .class_id = 39, .geometry = tall}};
  Arrangement a;
  a.step = 0;
  a.placements = {{kFloor, Pose::identity(), 1.0}, {kChair, Pose::floor(-1.0, 0.5, 0.0), 0.9}, {kTall, Pose::floor(1.0, 1.0, 0.0), 0.9}};
  m.arrangements = {a};
  return m;
}

// The part of the chair a scan sees from one side: the faces whose normals point towards +x or up, at `pose`.
PointCloud sideView(const Pose& pose) {
  const PointCloud chair = fixtures::seatAndBack(0.01f);
  PointCloud side;
  for (std::size_t i = 0; i < chair.size(); ++i)
    if (chair.normals[i].x() > 0.5f || chair.normals[i].y() > 0.5f) side.appendFrom(chair, i);
  PointCloud out = transformed(side, pose);
  paint(out, {205, 45, 38});
  return out;
}

TEST(Reidentify, ALostChairSeenFromOneSideIsFoundAtItsNewPose) {
  const TemporalModel m = lostChairModel();
  const Pose at = Pose::floor(2.0, -1.0, 1.0);  // moved 3.2 m and turned 57 degrees
  const PointCloud piece = sideView(at);
  ASSERT_GT(piece.size(), 500u);
  const std::vector<std::int32_t> lost = {kChair, kTall};
  const auto r = reidentifyPiece(m, lost, piece);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->uid, kChair);
  EXPECT_GE(r->explained, 0.95);
  EXPECT_LT(r->pose.floorDistanceTo(at), 0.02);
  EXPECT_LT(std::abs(yawDelta(r->pose, at)), 2.0 * std::numbers::pi / 180.0);
}

TEST(Reidentify, APieceOfAnotherShapeOrColourIsNoOnes) {
  const TemporalModel m = lostChairModel();
  const std::vector<std::int32_t> chair_only = {kChair};
  // Another shape: a flat wide slab the chair's faces cannot explain.
  PointCloud slab = fixtures::boxSurface({1.5f, 0.f, 1.5f}, {2.3f, 0.2f, 1.9f}, 0.01f);
  paint(slab, {200, 40, 40});
  EXPECT_FALSE(reidentifyPiece(m, chair_only, slab).has_value());
  // The chair's shape in another colour.
  PointCloud blue = sideView(Pose::floor(2.0, -1.0, 1.0));
  paint(blue, {40, 40, 200});
  EXPECT_FALSE(reidentifyPiece(m, chair_only, blue).has_value());
  ReidentifyParams no_colour;
  no_colour.max_colour_difference = no_colour.prefilter_colour_difference = 10.0;
  EXPECT_TRUE(reidentifyPiece(m, chair_only, blue, no_colour).has_value());
  ReidentifyParams off;
  off.enabled = false;
  EXPECT_FALSE(reidentifyPiece(m, chair_only, sideView(Pose::floor(2.0, -1.0, 1.0)), off).has_value());
}

// Mean colour of the points, [0, 1].
Eigen::Vector3d meanOf(const PointCloud& c) {
  Eigen::Vector3d s = Eigen::Vector3d::Zero();
  for (const Rgb& q : c.colors) s += Eigen::Vector3d(q[0], q[1], q[2]);
  return s / (255.0 * double(c.size()));
}

TEST(Reidentify, WhatLiesBesideTheObjectInThePieceDoesNotHideItsColour) {
  const TemporalModel m = lostChairModel();
  const Pose at = Pose::floor(2.0, -1.0, 1.0);
  PointCloud piece = sideView(at);
  const std::size_t n = piece.size();
  // Beside the seat, a patch of another paint (as a desk's top under a monitor) with a third as many points as
  // the chair's view, 5 to 16 cm from the chair.
  PointCloud patch;
  for (float x = 0.27f; x < 0.38f; x += 0.005f)
    for (float z = -0.22f; z <= 0.221f; z += 0.005f) patch.positions.push_back({x, 0.3f, z});
  ASSERT_GT(patch.size(), n / 3);
  for (std::size_t k = 0; k < n / 3; ++k) piece.positions.push_back(at.apply(patch.positions[k * patch.size() / (n / 3)]));
  piece.colors.resize(piece.size(), Rgb{20, 20, 120});
  const double explainable = double(n) / double(piece.size());
  ASSERT_GT(explainable, 0.72);
  ASSERT_LT(explainable, 0.8);
  // The whole piece's mean colour is far from the chair's; that of the part the chair explains is not.
  ASSERT_GT((meanOf(piece) - meanOf(m.find(kChair)->geometry)).norm(), ReidentifyParams{}.max_colour_difference + 0.02);
  const std::vector<std::int32_t> chair = {kChair};
  const auto r = reidentifyPiece(m, chair, piece);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->uid, kChair);
  EXPECT_NEAR(r->explained, explainable, 0.02);
  EXPECT_LT(r->pose.floorDistanceTo(at), 0.02);
  // The chair's own points in a paint 0.15 off its model's: close enough for the cheap test on the whole
  // piece, but the explained part shows the other colour.
  PointCloud other = sideView(at);
  paint(other, {205, 83, 38});
  ASSERT_LT((meanOf(other) - meanOf(m.find(kChair)->geometry)).norm(), ReidentifyParams{}.prefilter_colour_difference);
  EXPECT_FALSE(reidentifyPiece(m, chair, other).has_value());
}

TEST(Reidentify, BadInputThrows) {
  const TemporalModel m = lostChairModel();
  const PointCloud piece = sideView(Pose::identity());
  const std::vector<std::int32_t> unknown = {99};
  EXPECT_THROW(reidentifyPiece(m, unknown, piece), InvalidArgument);
  const std::vector<std::int32_t> chair = {kChair};
  ReidentifyParams bad;
  bad.match_distance = 0.f;
  EXPECT_THROW(reidentifyPiece(m, chair, piece, bad), InvalidArgument);
  bad = {};
  bad.prefilter_colour_difference = -1.0;
  EXPECT_THROW(reidentifyPiece(m, chair, piece, bad), InvalidArgument);
  bad = {};
  bad.min_explained = 1.5;
  EXPECT_THROW(reidentifyPiece(m, chair, piece, bad), InvalidArgument);
  EXPECT_FALSE(reidentifyPiece(m, chair, PointCloud{}).has_value());
}

TEST(Reidentify, UpdateModelTakesThePieceBackForTheLostObject) {
  const TemporalModel m = lostChairModel();
  PointCloud scan = sideView(Pose::floor(2.0, -1.0, 1.0));
  scan.class_id.assign(scan.size(), 0);
  scan.instance_id.assign(scan.size(), kNoInstance);
  Arrangement a;  // step 1 places the floor and the tall box only
  a.step = 1;
  a.placements = {{kFloor, Pose::identity(), 1.0}, {kTall, Pose::floor(1.0, 1.0, 0.0), 0.9}};
  const UpdateResult r = updateModel(m, scan, a, {});
  EXPECT_EQ(r.reidentified_uids, (std::vector<std::int32_t>{kChair}));
  EXPECT_TRUE(r.new_uids.empty());
  for (std::size_t i = 0; i < scan.size(); ++i) ASSERT_EQ(r.instance_id[i], kChair) << "point " << i;
  const Placement* p = r.model.arrangements.back().find(kChair);
  ASSERT_NE(p, nullptr);
  EXPECT_LT(p->pose.floorDistanceTo(Pose::floor(2.0, -1.0, 1.0)), 0.03);
  UpdateParams off;
  off.reidentify.enabled = false;
  const UpdateResult n = updateModel(m, scan, a, off);
  EXPECT_TRUE(n.reidentified_uids.empty());
  EXPECT_EQ(n.new_uids.size(), 1u);
}

TEST(Reidentify, AModelThatSawOneSideIsFoundInAPieceShowingMore) {
  // The chair's model holds only what the first scan saw of it (all but the faces towards -x and -z); the
  // later scan shows it whole.
  TemporalModel m = lostChairModel();
  const PointCloud whole = fixtures::seatAndBack(0.01f);
  PointCloud seen;
  for (std::size_t i = 0; i < whole.size(); ++i)
    if (whole.normals[i].x() > -0.5f && whole.normals[i].z() > -0.5f) seen.appendFrom(whole, i);
  paint(seen, {200, 40, 40});
  m.objects[1].geometry = seen;
  const Pose at = Pose::floor(2.0, -1.0, 1.0);
  PointCloud piece = transformed(whole, at);
  paint(piece, {205, 45, 38});
  const std::vector<std::int32_t> chair = {kChair};
  const auto r = reidentifyPiece(m, chair, piece);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->uid, kChair);
  // Less of the piece is explained than min_explained asks, but the model lies on it whole.
  EXPECT_LT(r->explained, ReidentifyParams{}.min_explained);
  EXPECT_LT(r->pose.floorDistanceTo(at), 0.03);
  ReidentifyParams part_only;
  part_only.min_on_piece = 2.0;  // off: the piece must be explained by min_explained
  EXPECT_FALSE(reidentifyPiece(m, chair, piece, part_only).has_value());
  // The part the model saw in one piece with a narrow box just beside its footprint (the piece no longer
  // than the model's footprint diagonal): the rest of the piece is not more of the chair.
  const Pose straight = Pose::floor(2.0, -1.0, 0.0);  // footprint x 1.78..2.22, z -1.22..-0.78
  PointCloud two = transformed(seen, straight);
  paint(two, {205, 45, 38});
  PointCloud slab = fixtures::boxSurface({2.37f, 0.f, -1.2f}, {2.47f, 0.5f, -0.8f}, 0.01f);
  paint(slab, {205, 45, 38});
  for (std::size_t i = 0; i < slab.size(); ++i) two.appendFrom(slab, i);
  EXPECT_FALSE(reidentifyPiece(m, chair, two).has_value());
}

TEST(Reidentify, AnObjectPlacedWhereTheScanShowsNothingOfItIsFoundWhereItMoved) {
  const TemporalModel m = lostChairModel();
  PointCloud scan = sideView(Pose::floor(2.0, -1.0, 1.0));
  scan.class_id.assign(scan.size(), 0);
  scan.instance_id.assign(scan.size(), kNoInstance);
  Arrangement a;  // step 1 keeps the chair at its old place, where no scan point is
  a.step = 1;
  a.placements = {{kFloor, Pose::identity(), 1.0}, {kChair, Pose::floor(-1.0, 0.5, 0.0), 0.9}, {kTall, Pose::floor(1.0, 1.0, 0.0), 0.9}};
  const UpdateResult r = updateModel(m, scan, a, {});
  EXPECT_EQ(r.reidentified_uids, (std::vector<std::int32_t>{kChair}));
  EXPECT_TRUE(r.new_uids.empty());
  for (std::size_t i = 0; i < scan.size(); ++i) ASSERT_EQ(r.instance_id[i], kChair) << "point " << i;
  const Arrangement& next = r.model.arrangements.back();
  EXPECT_EQ(std::count_if(next.placements.begin(), next.placements.end(), [](const Placement& p) { return p.uid == kChair; }), 1);
  EXPECT_LT(next.find(kChair)->pose.floorDistanceTo(Pose::floor(2.0, -1.0, 1.0)), 0.03);
  // Off: the piece is a new object and the chair stays where it was placed.
  UpdateParams off;
  off.reidentify_unexplained = false;
  const UpdateResult n = updateModel(m, scan, a, off);
  EXPECT_TRUE(n.reidentified_uids.empty());
  EXPECT_EQ(n.new_uids.size(), 1u);
  EXPECT_LT(n.model.arrangements.back().find(kChair)->pose.floorDistanceTo(Pose::floor(-1.0, 0.5, 0.0)), 1e-6);
  // A chair placed where scan points are its own is not lost, whatever lies elsewhere.
  PointCloud both = scan;
  PointCloud at_old = sideView(Pose::floor(-1.0, 0.5, 0.0));
  at_old.class_id.assign(at_old.size(), 5);
  at_old.instance_id.assign(at_old.size(), kChair);
  for (std::size_t i = 0; i < at_old.size(); ++i) both.appendFrom(at_old, i);
  const UpdateResult kept = updateModel(m, both, a, {});
  EXPECT_TRUE(kept.reidentified_uids.empty());
  EXPECT_LT(kept.model.arrangements.back().find(kChair)->pose.floorDistanceTo(Pose::floor(-1.0, 0.5, 0.0)), 0.05);
}

// The chair's points where the step placed it on a poor score, labelled the chair's by the transfer.
PointCloud withPoorPlace(const PointCloud& moved, PointCloud at_old) {
  PointCloud both = moved;
  both.class_id.assign(both.size(), 0);
  both.instance_id.assign(both.size(), kNoInstance);
  at_old.class_id.assign(at_old.size(), 5);
  at_old.instance_id.assign(at_old.size(), kChair);
  for (std::size_t i = 0; i < at_old.size(); ++i) both.appendFrom(at_old, i);
  return both;
}

TEST(Reidentify, AnObjectPlacedPoorlyOnWhatItsModelDoesNotExplainIsFoundWhereItMoved) {
  const TemporalModel m = lostChairModel();
  const Pose moved_to = Pose::floor(2.0, -1.0, 1.0), old = Pose::floor(-1.0, 0.5, 0.0);
  const PointCloud moved = sideView(moved_to);
  Arrangement a;  // the chair kept at its old place on a poor score
  a.step = 1;
  a.placements = {{kFloor, Pose::identity(), 1.0}, {kChair, old, 0.3}, {kTall, Pose::floor(1.0, 1.0, 0.0), 0.9}};
  // At its old place now: a chair of another colour (a lookalike of another paint), or clutter of the
  // chair's colour that the chair's model does not explain (a low box).
  PointCloud blue = sideView(old);
  paint(blue, {40, 60, 200});
  PointCloud clutter = fixtures::boxSurface({-1.3f, 0.f, 0.2f}, {-0.7f, 0.15f, 0.8f}, 0.01f);
  paint(clutter, {205, 45, 38});
  for (const PointCloud* at_old : {&blue, &clutter}) {
    const PointCloud scan = withPoorPlace(moved, *at_old);
    const UpdateResult r = updateModel(m, scan, a, {});
    EXPECT_EQ(r.reidentified_uids, (std::vector<std::int32_t>{kChair}));
    EXPECT_TRUE(r.new_uids.empty());
    for (std::size_t i = 0; i < moved.size(); ++i) ASSERT_EQ(r.instance_id[i], kChair) << "point " << i;
    // What stands at the place it left is not the chair's, and did not enter its model.
    for (std::size_t i = moved.size(); i < scan.size(); ++i) ASSERT_EQ(r.instance_id[i], kNoInstance) << "point " << i;
    const ObjectModel* chair = r.model.find(kChair);
    ASSERT_NE(chair, nullptr);
    const auto colour = meanColour(chair->geometry);
    ASSERT_TRUE(colour.has_value());
    EXPECT_NEAR(colour->z(), 40.0 / 255.0, 0.03);
    EXPECT_LT(r.model.arrangements.back().find(kChair)->pose.floorDistanceTo(moved_to), 0.03);
    // Placed there on a fair score, or with the rule off: it stays, and the piece is a new object.
    Arrangement fair = a;
    fair.placements[1].score = 0.7;
    UpdateParams off;
    off.reidentify_poor_score = 0.0;
    for (const UpdateResult& n : {updateModel(m, scan, fair, {}), updateModel(m, scan, a, off)}) {
      EXPECT_TRUE(n.reidentified_uids.empty());
      EXPECT_EQ(n.new_uids.size(), 1u);
      EXPECT_LT(n.model.arrangements.back().find(kChair)->pose.floorDistanceTo(old), 0.05);
    }
  }
  // Its own colour and shape at the old place, seen in part: the poor score is a partial view, not a
  // wrong place, and a lookalike's piece elsewhere does not take it away.
  const UpdateResult own = updateModel(m, withPoorPlace(moved, sideView(old)), a, {});
  EXPECT_TRUE(own.reidentified_uids.empty());
  EXPECT_LT(own.model.arrangements.back().find(kChair)->pose.floorDistanceTo(old), 0.05);
}

TEST(Reidentify, AnObjectWithoutAPlaceTakesAPieceBeforeOnePlacedPoorly) {
  // Two chairs of one model: chair 9 left out, chair 7 placed poorly on clutter. The piece is chair 9's,
  // though chair 7's model explains it as well.
  TemporalModel m = lostChairModel();
  ObjectModel twin = m.objects[1];
  twin.uid = 9;
  m.objects.push_back(twin);
  m.arrangements[0].placements.push_back({9, Pose::floor(-1.0, -1.5, 0.0), 0.9});
  const Pose moved_to = Pose::floor(2.0, -1.0, 1.0);
  PointCloud clutter = fixtures::boxSurface({-1.3f, 0.f, 0.2f}, {-0.7f, 0.15f, 0.8f}, 0.01f);
  paint(clutter, {205, 45, 38});
  const PointCloud scan = withPoorPlace(sideView(moved_to), clutter);
  Arrangement a;
  a.step = 1;
  a.placements = {{kFloor, Pose::identity(), 1.0}, {kChair, Pose::floor(-1.0, 0.5, 0.0), 0.3}, {kTall, Pose::floor(1.0, 1.0, 0.0), 0.9}};
  const UpdateResult r = updateModel(m, scan, a, {});
  EXPECT_EQ(r.reidentified_uids, (std::vector<std::int32_t>{9}));
  EXPECT_LT(r.model.arrangements.back().find(9)->pose.floorDistanceTo(moved_to), 0.03);
  EXPECT_NE(r.model.arrangements.back().find(kChair), nullptr);
}

TEST(Reidentify, ExplainsAtMeasuresThePieceAtAPose) {
  const TemporalModel m = lostChairModel();
  const Pose at = Pose::floor(2.0, -1.0, 1.0);
  const PointCloud piece = sideView(at);
  const PieceFit there = explainsAt(m.objects[1], piece, at);
  EXPECT_GE(there.explained, 0.95);
  ASSERT_TRUE(there.colour_off.has_value());
  EXPECT_LT(*there.colour_off, 0.05);
  EXPECT_LT(explainsAt(m.objects[1], piece, Pose::floor(2.5, -1.0, 1.0)).explained, 0.5);
  PointCloud grey = piece;
  grey.colors.clear();
  EXPECT_FALSE(explainsAt(m.objects[1], grey, at).colour_off.has_value());
  ReidentifyParams bad;
  bad.match_distance = 0.f;
  EXPECT_THROW(explainsAt(m.objects[1], piece, at, bad), InvalidArgument);
}

}  // namespace
}  // namespace rescan::transfer
