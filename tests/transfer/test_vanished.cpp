// Objects gone although the arrangement kept them (vanished.h): books removed from a table the table kept
// are found gone, while books still there, books keeping part of their points, books in a part of the room
// the rescan missed, and the static floor are not.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "engine/core/error.h"
#include "engine/transfer/vanished.h"
#include "tests/arrange/passes_fixtures.h"

namespace rescan::transfer {
namespace {

using namespace rescan::passes_fixtures;

PointCloud labelled(PointCloud c, std::int32_t uid) {
  c.instance_id.assign(c.size(), uid);
  return c;
}

struct Room {
  Fixture f = fixture();
  PointCloud floor = labelled(floorCloud(), kFloor);
  PointCloud table = labelled(posed(f.model.find(kTable)->geometry, f.previous.find(kTable)->pose), kTable);
  PointCloud books = labelled(posed(f.model.find(kBooks)->geometry, f.previous.find(kBooks)->pose), kBooks);
  PointCloud chair = labelled(posed(f.model.find(kChair)->geometry, f.previous.find(kChair)->pose), kChair);
  PointCloud previous = concatenate(concatenate(floor, table), concatenate(books, chair));
  Room() { f.model.static_classes = {2}; }
  // The arrangement kept everything where it was.
  const Arrangement& kept() const { return f.previous; }
};

// `c` without the points within `r` metres of `centre`.
PointCloud without(const PointCloud& c, const Vec3f& centre, float r) {
  std::vector<std::uint32_t> keep;
  for (std::size_t i = 0; i < c.size(); ++i)
    if ((c.positions[i] - centre).norm() > r) keep.push_back(static_cast<std::uint32_t>(i));
  return subset(c, keep);
}

TEST(Vanished, BooksTakenOffTheTableAreGone) {
  const Room r;
  const PointCloud scan = concatenate(concatenate(r.floor, r.table), r.chair);  // no books
  const VanishResult v = findVanished(r.f.model, r.kept(), scan, scan.instance_id, r.previous);
  ASSERT_EQ(v.vanished.size(), 1u);
  EXPECT_EQ(v.vanished[0].uid, kBooks);
  EXPECT_EQ(v.vanished[0].now, 0u);
  EXPECT_EQ(v.vanished[0].before, r.books.size());
  EXPECT_GE(v.vanished[0].around_now, v.vanished[0].around_before);  // the table top they hid is seen now
}

TEST(Vanished, BooksStillThereStay) {
  const Room r;
  EXPECT_TRUE(findVanished(r.f.model, r.kept(), r.previous, r.previous.instance_id, r.previous).vanished.empty());
}

TEST(Vanished, BooksKeepingPartOfTheirPointsStay) {
  const Room r;
  PointCloud scan = r.previous;
  // The new segmentation gives the books a fifth of their points (the rest went to the table).
  std::size_t seen = 0;
  for (auto& id : scan.instance_id)
    if (id == kBooks && seen++ % 5 != 0) id = kTable;
  EXPECT_TRUE(findVanished(r.f.model, r.kept(), scan, scan.instance_id, r.previous).vanished.empty());
  // Under a tenth: gone.
  seen = 0;
  for (auto& id : scan.instance_id)
    if (id == kBooks && seen++ % 3 != 0) id = kTable;
  EXPECT_EQ(findVanished(r.f.model, r.kept(), scan, scan.instance_id, r.previous).vanished.size(), 1u);
}

TEST(Vanished, APlaceTheRescanMissedIsNoEvidence) {
  const Room r;
  const Vec3f centre = r.books.positions.empty() ? Vec3f::Zero() : bounds(r.books).center();
  // The rescan lacks a disc of the room around the books: no books, and no table top or floor there either.
  const PointCloud scan = without(concatenate(concatenate(r.floor, r.table), r.chair), centre, 0.6f);
  EXPECT_TRUE(findVanished(r.f.model, r.kept(), scan, scan.instance_id, r.previous).vanished.empty());
}

TEST(Vanished, StaticObjectsAndOffNeverVanish) {
  const Room r;
  PointCloud scan = concatenate(concatenate(r.floor, r.table), r.chair);
  std::replace(scan.instance_id.begin(), scan.instance_id.end(), kFloor, kNoInstance);  // the floor lost its labels
  const VanishResult v = findVanished(r.f.model, r.kept(), scan, scan.instance_id, r.previous);
  ASSERT_EQ(v.vanished.size(), 1u);
  EXPECT_EQ(v.vanished[0].uid, kBooks);
  EXPECT_TRUE(findVanished(r.f.model, r.kept(), scan, scan.instance_id, r.previous, {.enabled = false}).vanished.empty());
}

TEST(Vanished, BadInputThrows) {
  const Room r;
  const std::vector<std::int32_t> short_labels(3, kTable);
  EXPECT_THROW(findVanished(r.f.model, r.kept(), r.previous, short_labels, r.previous), InvalidArgument);
  PointCloud unlabelled = r.previous;
  unlabelled.instance_id.clear();
  EXPECT_THROW(findVanished(r.f.model, r.kept(), r.previous, r.previous.instance_id, unlabelled), InvalidArgument);
  EXPECT_THROW(findVanished(r.f.model, r.kept(), r.previous, r.previous.instance_id, r.previous, {.shell = 0.f}),
               InvalidArgument);
}

}  // namespace
}  // namespace rescan::transfer
