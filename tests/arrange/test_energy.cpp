// The four arrangement terms (engine/arrange/energy.h) against closed forms, alone and through
// evaluateArrangement on box fixtures.
#include "engine/arrange/energy.h"

#include <gtest/gtest.h>

#include <cmath>

#include "engine/arrange/arrangement.h"
#include "engine/core/error.h"
#include "tests/arrange/arrange_fixtures.h"

namespace rescan::arrange {
namespace {

using arrange_fixtures::Scenario;

TEST(Hysteresis, ClosedForms) {
  HysteresisParams p;  // novel 0.4, h 0.4, sigma 0.5 m
  const Vec3d a(1, 0.4, 1);
  EXPECT_DOUBLE_EQ(hysteresisScore(a, nullptr, 1.0, p), 0.4);
  EXPECT_DOUBLE_EQ(hysteresisScore(a, &a, 1.0, p), 1.0);
  const Vec3d b = a + Vec3d(0.3, 0, 0.4);  // 0.5 m away
  EXPECT_NEAR(hysteresisScore(b, &a, 1.0, p), 0.4 + 0.6 * std::exp(-0.5), 1e-12);
  const Vec3d far = a + Vec3d(5, 0, 0);
  EXPECT_NEAR(hysteresisScore(far, &a, 1.0, p), 0.4, 1e-12);
  // The width does not depend on the object's size.
  EXPECT_DOUBLE_EQ(hysteresisScore(b, &a, 0.2, p), hysteresisScore(b, &a, 3.0, p));
  // The reference variant: sigma = 7 m^2 / diagonal, so a 1 m chair moved 2 m keeps almost everything.
  p.variant = HysteresisVariant::kReference;
  const Vec3d two = a + Vec3d(2, 0, 0);
  EXPECT_NEAR(hysteresisScore(two, &a, 1.0, p), 0.4 + 0.6 * std::exp(-4.0 / (2 * 49.0)), 1e-12);
  EXPECT_GT(hysteresisScore(two, &a, 0.5, p), hysteresisScore(two, &a, 2.0, p));  // grows for small objects
  EXPECT_THROW(hysteresisScore(two, &a, 0.0, p), InvalidArgument);
  p = {};
  p.sigma = 0.0;
  EXPECT_THROW(hysteresisScore(two, &a, 1.0, p), InvalidArgument);
  p = {};
  p.h = 1.5;
  EXPECT_THROW(hysteresisScore(two, &a, 1.0, p), InvalidArgument);
}

TEST(Intersection, OverlapFractionOfTheSmaller) {
  EXPECT_DOUBLE_EQ(overlapFraction(4000, 8000, 8000), 0.5);
  EXPECT_DOUBLE_EQ(overlapFraction(100, 8000, 200), 0.5);
  EXPECT_DOUBLE_EQ(overlapFraction(0, 10, 10), 0.0);
  EXPECT_DOUBLE_EQ(overlapFraction(5, 0, 10), 0.0);
  EXPECT_DOUBLE_EQ(overlapFraction(200, 200, 300), 1.0);
}

TEST(Intersection, InterpenetrationWithContactTolerance) {
  // Unit cubes (20^3 voxels) overlapping by half: E(A) = 18^3, E(A) and B = 9 x 18 x 18.
  EXPECT_DOUBLE_EQ(interpenetration(9 * 18 * 18, 18 * 18 * 18, 0, 8000), 0.5);
  EXPECT_DOUBLE_EQ(interpenetration(0, 100, 50, 200), 0.0);     // touching only
  EXPECT_DOUBLE_EQ(interpenetration(0, 0, 10, 20), 0.5);        // too thin for an interior: half inside B's
  EXPECT_DOUBLE_EQ(interpenetration(0, 0, 0, 0), 0.0);
}

TEST(Intersection, MahalanobisClosedForm) {
  const PointCloud cube = arrange_fixtures::boxObject(1, 1, 1);
  const ShapeStats s = shapeStats(cube);
  EXPECT_NEAR(s.centroid.y(), 0.5, 1e-3);
  EXPECT_NEAR(s.diagonal, std::sqrt(3.0), 1e-6);
  IntersectionParams p;
  const Pose at = Pose::floor(1, 1, 0);
  EXPECT_NEAR(mahalanobisOverlap(s, at, s, at, p), 1.0, 1e-12);  // coincident
  // Displaced by d along x: both D_M are (d/2) / sqrt(var_x + floor), SD the same.
  const double d = 0.6;
  const double var = s.covariance(0, 0) + p.covariance_floor;
  const double sd = 0.5 * d / std::sqrt(var);
  EXPECT_NEAR(mahalanobisOverlap(s, at, s, Pose::floor(1 + d, 1, 0), p), std::exp(-sd * sd / 2), 1e-9);
  EXPECT_NEAR(mahalanobisOverlap(s, at, s, Pose::floor(1 + d, 1, 0), p),
              mahalanobisOverlap(s, Pose::floor(1 + d, 1, 0), s, at, p), 1e-12);
  EXPECT_LT(mahalanobisOverlap(s, at, s, Pose::floor(4, 1, 0), p), 1e-3);
}

TEST(Objective, WeightedMeanOfEnabledTerms) {
  const Terms t{0.5, 0.8, 0.9, 0.4};
  const Weights w = Weights::paper();
  EXPECT_NEAR(combineTerms(t, w, {}), (2.0 * 0.5 + 0.3 * 0.8 + 1.0 * 0.9 + 1.8 * 0.4) / 5.1, 1e-12);
  TermSwitches no_cov;
  no_cov.coverage = false;
  EXPECT_NEAR(combineTerms(t, w, no_cov), (0.3 * 0.8 + 1.0 * 0.9 + 1.8 * 0.4) / 3.1, 1e-12);
  const Weights r = Weights::referenceAnnealing();
  EXPECT_NEAR(combineTerms(t, r, {}), (1.8 * 0.5 + 0.5 * 0.8 + 1.0 * 0.9 + 3.0 * 0.4) / 6.3, 1e-12);
  EXPECT_THROW(combineTerms(t, Weights{0, 0, 0, 0}, {}), InvalidArgument);
  EXPECT_THROW(combineTerms(t, Weights{-1, 1, 1, 1}, {}), InvalidArgument);
  TermSwitches none{false, false, false, false};
  EXPECT_THROW(combineTerms(t, w, none), InvalidArgument);
}

// Two unit cubes at voxel-aligned places of the scan; the model's objects 1 and 2 are the same cube.
Scenario twoCubes() {
  Scenario sc;
  sc.addObject(1, arrange_fixtures::kChair, arrange_fixtures::boxObject(1, 1, 1));
  sc.addObject(2, arrange_fixtures::kTable, arrange_fixtures::boxObject(1, 1, 1));
  sc.addToScan(1, 1, 1, Pose::floor(1.512, 1.537, 0));
  sc.addToScan(1, 1, 1, Pose::floor(4.013, 3.021, 0));
  sc.place(1, Pose::floor(1.512, 1.537, 0));  // uid 2 has no previous pose: novel
  return sc;
}

TEST(EvaluateArrangement, CoverageOfOneOfTwoEqualObjects) {
  const Scenario sc = twoCubes();
  const ArrangeParams p;
  const std::vector<Placement> one = {{1, Pose::floor(1.512, 1.537, 0), 0.9}};
  const Terms t1 = evaluateArrangement(sc.input(), p, one);
  EXPECT_NEAR(t1.coverage, 0.5, 0.02);
  EXPECT_NEAR(t1.geometry, 0.9, 1e-9);
  EXPECT_DOUBLE_EQ(t1.intersection, 1.0);
  EXPECT_NEAR(t1.hysteresis, 1.0, 1e-9);
  const std::vector<Placement> both = {{1, Pose::floor(1.512, 1.537, 0), 0.9}, {2, Pose::floor(4.013, 3.021, 0), 0.5}};
  const Terms t2 = evaluateArrangement(sc.input(), p, both);
  EXPECT_GT(t2.coverage, 0.95);  // slivers of voxels the 2.5 cm model misses and the 2 cm scan hits
  EXPECT_NEAR(t2.geometry, 0.7, 1e-9);
  EXPECT_DOUBLE_EQ(t2.intersection, 1.0);
  EXPECT_NEAR(t2.hysteresis, 0.7, 1e-9);  // (1.0 + novel 0.4) / 2
  const Terms t0 = evaluateArrangement(sc.input(), p, {});
  EXPECT_EQ(t0.coverage, 0.0);
  EXPECT_EQ(t0.geometry, 0.0);
  EXPECT_EQ(t0.intersection, 1.0);
  EXPECT_EQ(t0.hysteresis, 0.0);
}

TEST(EvaluateArrangement, TwoUnitCubesOverlappingByHalf) {
  const Scenario sc = twoCubes();
  ArrangeParams p;
  const std::vector<Placement> both = {{1, Pose::floor(1.512, 1.537, 0), 0.9}, {2, Pose::floor(2.012, 1.537, 0), 0.9}};
  const Terms t = evaluateArrangement(sc.input(), p, both);
  EXPECT_NEAR(t.intersection, 0.5, 0.06);  // 1 - half of the smaller volume, within a voxel layer
  const std::vector<Placement> quarter = {{1, Pose::floor(1.512, 1.537, 0), 0.9}, {2, Pose::floor(2.012, 2.037, 0), 0.9}};
  EXPECT_NEAR(evaluateArrangement(sc.input(), p, quarter).intersection, 0.75, 0.05);
  // Resting on top of the other (a shared voxel layer) or side by side within a voxel: no interpenetration.
  const std::vector<Placement> stacked = {{1, Pose::floor(1.512, 1.537, 0), 0.9}, {2, Pose::floor(1.512, 1.537, 0, 1.0), 0.9}};
  EXPECT_DOUBLE_EQ(evaluateArrangement(sc.input(), p, stacked).intersection, 1.0);
  const std::vector<Placement> touching = {{1, Pose::floor(1.512, 1.537, 0), 0.9}, {2, Pose::floor(2.53, 1.537, 0), 0.9}};
  EXPECT_DOUBLE_EQ(evaluateArrangement(sc.input(), p, touching).intersection, 1.0);
  // Moving 1 by 0.5 m from its previous pose costs hysteresis.
  EXPECT_NEAR(evaluateArrangement(sc.input(), p, std::vector<Placement>{{1, Pose::floor(1.812, 1.937, 0), 0.9}}).hysteresis,
              0.4 + 0.6 * std::exp(-0.5), 1e-9);
  // The paper's Mahalanobis form, selectable.
  p.intersection.variant = IntersectionVariant::kMahalanobis;
  const ShapeStats s = shapeStats(sc.model.find(1)->geometry);
  const double expect = 1.0 - mahalanobisOverlap(s, both[0].pose, s, both[1].pose, p.intersection);
  EXPECT_NEAR(evaluateArrangement(sc.input(), p, both).intersection, expect, 1e-9);
  EXPECT_LT(expect, 0.9);
}

TEST(EvaluateArrangement, RejectsStaticUnknownAndRepeatedUids) {
  Scenario sc = twoCubes();
  sc.addObject(0, arrange_fixtures::kWall, arrange_fixtures::boxObject(0.1f, 2, 5));
  const ArrangeParams p;
  EXPECT_THROW(evaluateArrangement(sc.input(), p, std::vector<Placement>{{0, Pose{}, 1.0}}), InvalidArgument);
  EXPECT_THROW(evaluateArrangement(sc.input(), p, std::vector<Placement>{{9, Pose{}, 1.0}}), InvalidArgument);
  EXPECT_THROW(evaluateArrangement(sc.input(), p, std::vector<Placement>{{1, Pose{}, 1.0}, {1, Pose{}, 1.0}}),
               InvalidArgument);
}

}  // namespace
}  // namespace rescan::arrange
