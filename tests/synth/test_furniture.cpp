// Furniture templates: closed, outward-wound parts, sensible sizes, the NYU40 classes the benchmark needs.
#include <gtest/gtest.h>

#include <map>
#include <set>

#include "engine/synth/furniture.h"

namespace rescan::synth {
namespace {

constexpr Kind kAllKinds[] = {Kind::kChairFourLeg, Kind::kChairSpindle, Kind::kChairOffice, Kind::kTable,     Kind::kCoffeeTable,
                              Kind::kDesk,         Kind::kSofa,         Kind::kBed,         Kind::kNightStand, Kind::kTableLamp,
                              Kind::kFloorLamp,    Kind::kBox,          Kind::kBooks,       Kind::kOtherFurniture, Kind::kCabinet,
                              Kind::kBookshelf,    Kind::kCounter,      Kind::kDoor,        Kind::kWindow,     Kind::kPicture};
// The props and fittings of the cluttered presets (kWallBlock is made by makeWallBlock).
constexpr Kind kClutterKinds[] = {Kind::kBottle, Kind::kCup,        Kind::kMonitor,    Kind::kKeyboard, Kind::kPillow,
                                  Kind::kBag,    Kind::kTowel,      Kind::kClothes,    Kind::kPlant,    Kind::kBin,
                                  Kind::kTelevision, Kind::kWhiteboard, Kind::kSink, Kind::kToilet, Kind::kBathtub,
                                  Kind::kRefrigerator, Kind::kShelves, Kind::kClutter};

// Every undirected edge used by exactly two faces, in opposite directions: a closed, consistently wound mesh
// (parts are disjoint vertex sets, so this holds per part).
void expectClosed(const TriangleMesh& m, const std::string& what) {
  std::map<std::pair<std::uint32_t, std::uint32_t>, int> directed;
  for (const auto& f : m.faces)
    for (int e = 0; e < 3; ++e) ++directed[{f[e], f[(e + 1) % 3]}];
  for (const auto& [edge, n] : directed) {
    EXPECT_EQ(n, 1) << what << ": edge used twice in one direction";
    EXPECT_EQ(directed.count({edge.second, edge.first}), 1u) << what << ": open edge " << edge.first << "-" << edge.second;
  }
}

// Signed volume by the divergence theorem: positive for outward winding.
double signedVolume(const TriangleMesh& m) {
  double v = 0.0;
  for (const auto& f : m.faces) {
    const Vec3d a = m.vertices.positions[f[0]].cast<double>(), b = m.vertices.positions[f[1]].cast<double>(),
                c = m.vertices.positions[f[2]].cast<double>();
    v += a.dot(b.cross(c)) / 6.0;
  }
  return v;
}

TEST(Furniture, EveryKindIsClosedOutwardAndStandsOnTheFloor) {
  for (std::uint64_t seed = 0; seed < 8; ++seed) {
    Rng rng(seed);
    std::vector<Kind> kinds(std::begin(kAllKinds), std::end(kAllKinds));
    kinds.insert(kinds.end(), std::begin(kClutterKinds), std::end(kClutterKinds));
    for (Kind k : kinds) {
      const Template t = makeTemplate(k, rng, "t");
      const std::string what = std::string(kindName(k)) + " seed " + std::to_string(seed);
      ASSERT_FALSE(t.mesh.empty()) << what;
      t.mesh.validate(what);
      EXPECT_EQ(t.mesh.vertices.colors.size(), t.mesh.vertices.size()) << what;
      expectClosed(t.mesh, what);
      EXPECT_GT(signedVolume(t.mesh), 1e-5) << what;
      EXPECT_EQ(t.class_id, classOf(k));
      EXPECT_EQ(t.is_static, isStaticKind(k));
      const Aabb& b = t.bounds;
      EXPECT_TRUE(b.min == boundsOf(t.mesh.vertices.positions).min && b.max == boundsOf(t.mesh.vertices.positions).max) << what;
      // floor-standing kinds rest on y = 0; wall-mounted ones start at their own origin
      if (k != Kind::kWindow && k != Kind::kWhiteboard) {  // a sill or a pen tray below the origin
        EXPECT_NEAR(b.min.y(), 0.f, 1e-6f) << what;
      }
      EXPECT_LT(b.size().maxCoeff(), 2.7f) << what;
      EXPECT_GT(b.size().minCoeff(), 0.005f) << what;
      if (t.support_height > 0.f) {
        if (k == Kind::kSofa || k == Kind::kBed || k == Kind::kShelves)  // the seat, the mattress, the top board
          EXPECT_LE(t.support_height, b.max.y()) << what;
        else
          EXPECT_NEAR(t.support_height, b.max.y(), 0.01f) << what << ": things rest on the top";
        EXPECT_LE(t.support_half.x(), 0.5f * b.size().x());
        EXPECT_LE(t.support_half.y(), 0.5f * b.size().z());
      }
    }
  }
}

TEST(Furniture, CoversTwelveNyu40ClassesAndVaries) {
  std::set<std::int32_t> classes;
  for (Kind k : kAllKinds) classes.insert(classOf(k));
  classes.insert(1);  // wall
  classes.insert(2);  // floor
  EXPECT_GE(classes.size(), 14u);
  for (std::int32_t c : {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 12, 14, 29, 32, 35, 39}) EXPECT_TRUE(classes.count(c)) << c;
  // parametric variation: the same kind drawn twice differs
  Rng rng(1);
  const Template a = makeTemplate(Kind::kChairSpindle, rng, "a"), b = makeTemplate(Kind::kChairSpindle, rng, "b");
  EXPECT_FALSE(a.bounds.max.isApprox(b.bounds.max, 1e-4f));
  // the same generator state gives the same template
  Rng r1(9), r2(9);
  EXPECT_EQ(makeTemplate(Kind::kBed, r1, "x").mesh.vertices.positions, makeTemplate(Kind::kBed, r2, "x").mesh.vertices.positions);
}

TEST(Furniture, StructureAndPrimitives) {
  const Template w = makeWall(4.f, 2.5f, 0.1f, {200, 200, 200}, "wall.0");
  EXPECT_EQ(w.class_id, 1);
  EXPECT_TRUE(w.bounds.max.isApprox(Vec3f(2.f, 2.5f, 0.f)));
  EXPECT_TRUE(w.bounds.min.isApprox(Vec3f(-2.f, 0.f, -0.1f)));
  const Template f = makeFloor(2.f, 3.f, 0.05f, {100, 100, 100}, "floor.0");
  EXPECT_EQ(f.class_id, 2);
  EXPECT_NEAR(f.bounds.max.y(), 0.f, 1e-7f);
  TriangleMesh m;
  appendCylinder(m, {1, 0, 1}, 0.5f, 2.f, 64, {1, 2, 3});
  expectClosed(m, "cylinder");
  EXPECT_NEAR(signedVolume(m), 3.14159 * 0.25 * 2.0, 0.01);
  TriangleMesh yb;
  appendYawedBox(yb, {0, 1, 0}, {0.5f, 0.25f, 0.1f}, 0.7f, {0, 0, 0});
  expectClosed(yb, "yawed box");
  EXPECT_NEAR(signedVolume(yb), 1.0 * 0.5 * 0.2, 1e-5);
  EXPECT_THROW(appendBox(m, {0, 0, 0}, {0, 1, 1}, {0, 0, 0}), std::exception);
}

}  // namespace
}  // namespace rescan::synth
