// Units and up axis of a scan checked before any grid is built (engine/points/room_check.h).
#include "engine/points/room_check.h"

#include <gtest/gtest.h>

#include "engine/core/error.h"
#include "tests/support/fixtures.h"

namespace rescan::points {
namespace {

// A 4 x 4 m room, Y-up: a floor at y = 0 and four 2.5 m walls, no ceiling (what a scanner sees).
PointCloud room() {
  PointCloud c;
  const float s = 0.05f;
  for (float x = -2.f; x <= 2.f; x += s)
    for (float z = -2.f; z <= 2.f; z += s) c.positions.push_back({x, 0.f, z});
  for (float t = -2.f; t <= 2.f; t += s)
    for (float y = s; y <= 2.5f; y += s) {
      c.positions.push_back({-2.f, y, t});
      c.positions.push_back({2.f, y, t});
      c.positions.push_back({t, y, -2.f});
      c.positions.push_back({t, y, 2.f});
    }
  return c;
}

PointCloud mapped(PointCloud c, float scale, bool swap_yz, bool flip_z = false) {
  for (auto& p : c.positions) {
    if (swap_yz) std::swap(p.y(), p.z());
    if (flip_z) p.z() = -p.z();
    p *= scale;
  }
  return c;
}

TEST(RoomCheck, ARoomInMetresYUpPasses) {
  const RoomCheck r = checkRoom(room());
  EXPECT_TRUE(r.ok) << r.problem;
  EXPECT_TRUE(checkRoom(PointCloud{}).ok);
}

TEST(RoomCheck, MillimetresAndCentimetresAreNamed) {
  const RoomCheck mm = checkRoom(mapped(room(), 1000.f, false));
  EXPECT_FALSE(mm.ok);
  EXPECT_TRUE(fixtures::contains(mm.problem, "looks like millimetres: use --scale 0.001")) << mm.problem;
  const RoomCheck cm = checkRoom(mapped(room(), 100.f, false));
  EXPECT_TRUE(fixtures::contains(cm.problem, "looks like centimetres: use --scale 0.01")) << cm.problem;
  const RoomCheck far = checkRoom(mapped(room(), 1e7f, false));
  EXPECT_TRUE(fixtures::contains(far.problem, "wider than any room")) << far.problem;
  const std::string msg = fixtures::ioErrorOf([&] { requireRoom(mapped(room(), 1000.f, false), "t0.ply"); });
  EXPECT_TRUE(fixtures::startsWith(msg, "t0.ply: the scan is 4000 m across")) << msg;
}

TEST(RoomCheck, ZUpAndWronglyRotatedFilesAreNamed) {
  const RoomCheck z = checkRoom(mapped(room(), 1.f, true));
  EXPECT_FALSE(z.ok);
  EXPECT_TRUE(fixtures::contains(z.problem, "looks Z-up: use --up z")) << z.problem;
  const RoomCheck y = checkRoom(mapped(room(), 1.f, true, true));  // a Y-up file read with --up z
  EXPECT_TRUE(fixtures::contains(y.problem, "looks Y-up: use --up y")) << y.problem;
  EXPECT_TRUE(checkRoom(mapped(room(), 1.f, true), {.check_up = false}).ok);
}

}  // namespace
}  // namespace rescan::points
