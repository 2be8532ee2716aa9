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
  no_colour.max_colour_difference = 10.0;
  EXPECT_TRUE(reidentifyPiece(m, chair_only, blue, no_colour).has_value());
  ReidentifyParams off;
  off.enabled = false;
  EXPECT_FALSE(reidentifyPiece(m, chair_only, sideView(Pose::floor(2.0, -1.0, 1.0)), off).has_value());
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

}  // namespace
}  // namespace rescan::transfer
