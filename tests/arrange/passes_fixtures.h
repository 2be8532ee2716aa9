#pragma once
// The scene the passes after the arrangement are tested on (test_carry, test_rescue): a table (1.0 x 0.75
// x 0.7 m box, uid 5) with books (0.3 x 0.12 x 0.22 m, uid 6) on its top, a chair-sized box (uid 7) on the
// floor beside it, and the floor (uid 0, static). Object frames: x-z centred, y up from 0.
#include <cmath>
#include <cstdint>

#include "engine/arrange/placements.h"
#include "engine/core/model.h"
#include "tests/support/fixtures.h"

namespace rescan::passes_fixtures {

inline constexpr std::int32_t kFloor = 0, kTable = 5, kBooks = 6, kChair = 7;

inline PointCloud posed(const PointCloud& c, const Pose& p) { return transformed(c, p); }

// A 6 x 6 m floor at y = 0, a point every 5 cm, normals up.
inline PointCloud floorCloud() { return fixtures::floorGrid(3.f, 0.05f); }

struct Fixture {
  TemporalModel model;
  Arrangement previous;
  Pose table_new = Pose::floor(1.4, 0.9, 1.2);
  Pose books_truth;  // where the books are when they travel with the table
};

inline Fixture fixture() {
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
inline PointCloud newScan(const Fixture& f, bool with_books) {
  PointCloud s = floorCloud();
  s = concatenate(s, posed(f.model.find(kChair)->geometry, f.previous.find(kChair)->pose));
  s = concatenate(s, posed(f.model.find(kTable)->geometry, f.table_new));
  if (with_books) s = concatenate(s, posed(f.model.find(kBooks)->geometry, f.books_truth));
  return s;
}


// What the arrangement chose: table and chair right, the books left at their old place (or left out).
inline Arrangement chosenWithBooksAtOldPlace(const Fixture& f, bool books_placed) {
  Arrangement a;
  a.step = 1;
  a.placements = {{.uid = kFloor, .pose = Pose::identity(), .score = 1.0},
                  {.uid = kTable, .pose = f.table_new, .score = 0.9}};
  if (books_placed) a.placements.push_back({.uid = kBooks, .pose = f.previous.find(kBooks)->pose, .score = 0.05});
  a.placements.push_back({.uid = kChair, .pose = f.previous.find(kChair)->pose, .score = 0.9});
  return a;
}

inline double yawBetween(const Pose& a, const Pose& b) { return std::abs(arrange::yawDelta(a, b)); }

// Appends `g` at `pose` to `c` in one colour, every point of class `class_id` and instance `uid` (the
// scans of the colour tests: a previous segmented scan, or a new one with uid kNoInstance).
inline void addPainted(PointCloud& c, const PointCloud& g, const Pose& pose, Rgb colour, std::int32_t class_id, std::int32_t uid) {
  const PointCloud at = transformed(g, pose);
  for (std::size_t i = 0; i < at.size(); ++i) {
    c.positions.push_back(at.positions[i]);
    c.normals.push_back(at.normals[i]);
    c.colors.push_back(colour);
    c.class_id.push_back(class_id);
    c.instance_id.push_back(uid);
  }
}

}  // namespace rescan::passes_fixtures
