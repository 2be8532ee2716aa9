// Objects carried on moved furniture (carry.h): a small box on a table-sized box follows the table when
// the new scan shows it there, and is not invented on the table when it was taken off.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "engine/core/error.h"
#include "engine/arrange/carry.h"
#include "vdb/propose/build_nearest_field.h"
#include "tests/arrange/passes_fixtures.h"
#include "tests/support/fixtures.h"

namespace rescan::arrange {
namespace {

using namespace rescan::passes_fixtures;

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

}  // namespace
}  // namespace rescan::arrange
