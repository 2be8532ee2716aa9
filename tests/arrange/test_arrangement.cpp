// optimizeArrangement (engine/arrange/arrangement.h) on small problems with a known optimum, for several
// seeds, with and without the greedy start; determinism over seeds, chains and thread counts; edge cases.
#include "engine/arrange/arrangement.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include "engine/core/error.h"
#include "tests/arrange/arrange_fixtures.h"

namespace rescan::arrange {
namespace {

using arrange_fixtures::kChair;
using arrange_fixtures::kSofa;
using arrange_fixtures::kTable;
using arrange_fixtures::kWall;
using arrange_fixtures::Scenario;

ArrangeParams fast(std::uint64_t seed, bool greedy = true) {
  ArrangeParams p;
  p.seed = seed;
  p.greedy = greedy;
  p.iterations = 6000;
  return p;
}

void expectAt(const ArrangeResult& r, std::int32_t uid, const Pose& pose, const char* what) {
  const Placement* p = r.arrangement.find(uid);
  ASSERT_NE(p, nullptr) << what << ": uid " << uid << " missing";
  EXPECT_LT(p->pose.floorDistanceTo(pose), 1e-6) << what << ": uid " << uid << " at " << p->pose.t.transpose();
}

void expectUniqueSorted(const Arrangement& a) {
  for (std::size_t i = 1; i < a.placements.size(); ++i) EXPECT_LT(a.placements[i - 1].uid, a.placements[i].uid);
}

// A room with a static wall (uid 0), a table (1) and two identical chairs (2, 3) at their previous places.
// Each chair's proposals hold both chair places (identical geometry scores alike; the other chair's place
// a little higher), plus distractors.
struct Base {
  Scenario sc;
  Pose table = Pose::floor(3.012, 2.537, 0.0);
  Pose chair_a = Pose::floor(1.212, 1.037, 0.3);
  Pose chair_b = Pose::floor(4.812, 3.937, -0.2);
  Base() {
    PointCloud wall;
    for (int i = 0; i <= 50; ++i)
      for (int j = 0; j <= 100; ++j) wall.positions.emplace_back(-0.01f, 0.05f * static_cast<float>(i), 0.05f * static_cast<float>(j));
    sc.addObject(0, kWall, wall);
    sc.addObject(1, kTable, arrange_fixtures::tableGeometry());
    sc.addObject(2, kChair, arrange_fixtures::chairGeometry());
    sc.addObject(3, kChair, arrange_fixtures::chairGeometry());
    sc.place(0, Pose::identity());
    sc.place(1, table);
    sc.place(2, chair_a);
    sc.place(3, chair_b);
  }
  std::vector<Vec3d> occupied() const { return {table.t, chair_a.t, chair_b.t}; }
  void scanAll() {
    sc.addToScan(1.2f, 0.75f, 0.7f, table);
    sc.addToScan(0.5f, 0.9f, 0.5f, chair_a);
    sc.addToScan(0.5f, 0.9f, 0.5f, chair_b);
  }
  void standardProposals() {
    sc.candidate(1, table, 0.9, true);
    sc.candidate(2, chair_a, 0.88, true);
    sc.candidate(2, chair_b, 0.9);
    sc.candidate(3, chair_b, 0.88, true);
    sc.candidate(3, chair_a, 0.9);
    sc.distractors(1, 8, 0.3, 0.6, 11, occupied());
    sc.distractors(2, 10, 0.3, 0.6, 12, occupied());
    sc.distractors(3, 10, 0.3, 0.6, 13, occupied());
  }
};

TEST(OptimizeArrangement, IdenticalChairsKeepTheirIdentities) {
  Base b;
  b.scanAll();
  b.standardProposals();
  for (const bool greedy : {true, false})
    for (std::uint64_t seed = 1; seed <= 4; ++seed) {
      const ArrangeResult r = optimizeArrangement(b.sc.input(), fast(seed, greedy));
      expectAt(r, 1, b.table, "table");
      expectAt(r, 2, b.chair_a, "chair a");
      expectAt(r, 3, b.chair_b, "chair b");
      ASSERT_NE(r.arrangement.find(0), nullptr);  // static wall carried over
      EXPECT_TRUE(r.arrangement.find(0)->pose.isApprox(Pose::identity()));
      EXPECT_EQ(r.arrangement.placements.size(), 4u);
      expectUniqueSorted(r.arrangement);
      EXPECT_GT(r.terms.coverage, 0.9);
      EXPECT_DOUBLE_EQ(r.terms.intersection, 1.0);
    }
}

TEST(OptimizeArrangement, TurnedChairKeepsItsIdentity) {
  // Chair 3's place now holds a chair turned by 90 degrees (square chairs: the same shape), which chair 2's
  // proposals also explain: identity comes from hysteresis, each chair stays at its previous place.
  Base b;
  const Pose a_now = Pose::floor(4.812, 3.937, -0.2 + 1.5708);
  b.sc.addToScan(1.2f, 0.75f, 0.7f, b.table);
  b.sc.addToScan(0.5f, 0.9f, 0.5f, b.chair_a);
  b.sc.addToScan(0.5f, 0.9f, 0.5f, a_now);
  b.sc.candidate(1, b.table, 0.9, true);
  b.sc.candidate(2, b.chair_a, 0.9, true);
  b.sc.candidate(2, a_now, 0.9);
  b.sc.candidate(3, b.chair_b, 0.9, true);  // a square chair turned 90 degrees looks the same: both fit
  b.sc.candidate(3, b.chair_a, 0.9);
  b.sc.distractors(2, 6, 0.3, 0.5, 21, b.occupied());
  b.sc.distractors(3, 6, 0.3, 0.5, 22, b.occupied());
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    const ArrangeResult r = optimizeArrangement(b.sc.input(), fast(seed));
    // Identity by hysteresis: each chair stays at (one of) its previous place(s).
    ASSERT_NE(r.arrangement.find(2), nullptr);
    ASSERT_NE(r.arrangement.find(3), nullptr);
    EXPECT_LT(r.arrangement.find(2)->pose.floorDistanceTo(b.chair_a), 1e-6);
    EXPECT_LT(r.arrangement.find(3)->pose.floorDistanceTo(b.chair_b), 1e-6);
  }
}

TEST(OptimizeArrangement, SwapMovesExchangeSameClassObjects) {
  // Without the greedy start the chains wander through states where the chairs hold each other's places;
  // swaps (same class only) are accepted on the way, and the result is the right permutation.
  Base b;
  b.scanAll();
  b.standardProposals();
  int swaps = 0;
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    ArrangeParams p = fast(seed, false);
    p.t_start = 0.05;  // hotter start: more of the space visited
    const ArrangeResult r = optimizeArrangement(b.sc.input(), p);
    swaps += r.accepted_moves[3];
    expectAt(r, 2, b.chair_a, "chair a");
    expectAt(r, 3, b.chair_b, "chair b");
    EXPECT_EQ(r.accepted_moves[0] + r.accepted_moves[1] + r.accepted_moves[2] + r.accepted_moves[3], r.accepted);
  }
  EXPECT_GT(swaps, 0);
}

TEST(OptimizeArrangement, RemovedObjectIsLeftOut) {
  Base b;
  b.sc.addToScan(1.2f, 0.75f, 0.7f, b.table);
  b.sc.addToScan(0.5f, 0.9f, 0.5f, b.chair_a);  // chair 3 is gone
  b.sc.candidate(1, b.table, 0.9, true);
  b.sc.candidate(2, b.chair_a, 0.9, true);
  b.sc.candidate(3, b.chair_b, 0.1, true);  // its old place: empty now
  b.sc.candidate(3, b.chair_a, 0.9);        // where chair 2 stands
  b.sc.distractors(3, 10, 0.2, 0.45, 31, b.occupied());
  for (const bool greedy : {true, false})
    for (std::uint64_t seed = 1; seed <= 4; ++seed) {
      const ArrangeResult r = optimizeArrangement(b.sc.input(), fast(seed, greedy));
      expectAt(r, 1, b.table, "table");
      expectAt(r, 2, b.chair_a, "chair a");
      EXPECT_EQ(r.arrangement.find(3), nullptr) << "seed " << seed << " greedy " << greedy;
    }
}

TEST(OptimizeArrangement, NovelObjectIsAdded) {
  Base b;
  b.scanAll();
  b.standardProposals();
  const Pose sofa = Pose::floor(1.512, 3.837, 0.0);
  b.sc.addObject(4, kSofa, arrange_fixtures::sofaGeometry());  // in the model, never placed: novel
  b.sc.addToScan(1.8f, 0.8f, 0.8f, sofa);
  b.sc.candidate(4, sofa, 0.85);
  auto avoid = b.occupied();
  avoid.push_back(sofa.t);
  b.sc.distractors(4, 8, 0.3, 0.5, 41, avoid);
  for (const bool greedy : {true, false})
    for (std::uint64_t seed = 1; seed <= 3; ++seed) {
      const ArrangeResult r = optimizeArrangement(b.sc.input(), fast(seed, greedy));
      expectAt(r, 4, sofa, "sofa");
      expectAt(r, 2, b.chair_a, "chair a");
      expectAt(r, 3, b.chair_b, "chair b");
    }
}

TEST(OptimizeArrangement, ObjectMovedBesideItsOldPlace) {
  Base b;
  const Pose moved = Pose::floor(1.212 + 0.7, 1.037 + 0.1, 0.9);
  b.sc.addToScan(1.2f, 0.75f, 0.7f, b.table);
  b.sc.addToScan(0.5f, 0.9f, 0.5f, moved);
  b.sc.addToScan(0.5f, 0.9f, 0.5f, b.chair_b);
  b.sc.candidate(1, b.table, 0.9, true);
  b.sc.candidate(2, b.chair_a, 0.15, true);  // the old place, empty now
  b.sc.candidate(2, moved, 0.88);
  b.sc.candidate(3, b.chair_b, 0.9, true);
  b.sc.candidate(3, moved, 0.88);
  auto avoid = b.occupied();
  avoid.push_back(moved.t);
  b.sc.distractors(2, 8, 0.3, 0.5, 51, avoid);
  b.sc.distractors(3, 8, 0.3, 0.5, 52, avoid);
  for (const bool greedy : {true, false})
    for (std::uint64_t seed = 1; seed <= 4; ++seed) {
      const ArrangeResult r = optimizeArrangement(b.sc.input(), fast(seed, greedy));
      expectAt(r, 2, moved, "moved chair");
      expectAt(r, 3, b.chair_b, "chair b");
      expectAt(r, 1, b.table, "table");
    }
}

TEST(OptimizeArrangement, IntersectionKeepsObjectsApart) {
  // Chair 3's best-scoring proposal overlaps the table; its true place scores lower. Coverage is the same
  // either way only if the table is also absent, so the intersection term must reject the overlap.
  Base b;
  b.scanAll();
  b.sc.candidate(1, b.table, 0.9, true);
  b.sc.candidate(2, b.chair_a, 0.9, true);
  b.sc.candidate(3, Pose::floor(3.012, 2.537, 0.0), 0.97);  // inside the table
  b.sc.candidate(3, b.chair_b, 0.8, true);
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    const ArrangeResult r = optimizeArrangement(b.sc.input(), fast(seed));
    expectAt(r, 3, b.chair_b, "chair b");
    expectAt(r, 1, b.table, "table");
    EXPECT_DOUBLE_EQ(r.terms.intersection, 1.0);
  }
}

TEST(OptimizeArrangement, TermsMatchADirectEvaluation) {
  Base b;
  b.scanAll();
  b.standardProposals();
  for (const auto variant : {IntersectionVariant::kVoxelOverlap, IntersectionVariant::kMahalanobis}) {
    ArrangeParams p = fast(3);
    p.intersection.variant = variant;
    const ArrangeResult r = optimizeArrangement(b.sc.input(), p);
    std::vector<Placement> dyn;
    for (const auto& pl : r.arrangement.placements)
      if (pl.uid != 0) dyn.push_back(pl);
    const Terms t = evaluateArrangement(b.sc.input(), p, dyn);
    EXPECT_NEAR(t.coverage, r.terms.coverage, 1e-12);
    EXPECT_NEAR(t.geometry, r.terms.geometry, 1e-9);
    EXPECT_NEAR(t.intersection, r.terms.intersection, 1e-6);
    EXPECT_NEAR(t.hysteresis, r.terms.hysteresis, 1e-9);
    EXPECT_NEAR(r.objective, combineTerms(r.terms, p.weights, p.enabled), 1e-12);
    EXPECT_EQ(r.iterations, p.iterations);
    EXPECT_LE(r.accepted, r.iterations);
    EXPECT_GT(r.dynamic_voxels, 0u);
  }
}

TEST(OptimizeArrangement, ReferenceWeightsAndAblationsRun) {
  Base b;
  b.scanAll();
  b.standardProposals();
  ArrangeParams p = fast(2);
  p.weights = Weights::referenceAnnealing();
  const ArrangeResult r = optimizeArrangement(b.sc.input(), p);
  expectAt(r, 2, b.chair_a, "chair a");
  expectAt(r, 3, b.chair_b, "chair b");
  // Without coverage nothing rewards adding more objects (the paper's ablation: a single object).
  ArrangeParams nc = fast(2);
  nc.enabled.coverage = false;
  const ArrangeResult rn = optimizeArrangement(b.sc.input(), nc);
  EXPECT_LT(rn.arrangement.placements.size(), r.arrangement.placements.size());
  for (const int term : {1, 2, 3}) {
    ArrangeParams q = fast(2);
    if (term == 1) q.enabled.geometry = false;
    if (term == 2) q.enabled.intersection = false;
    if (term == 3) q.enabled.hysteresis = false;
    const ArrangeResult rq = optimizeArrangement(b.sc.input(), q);
    EXPECT_GE(rq.terms.coverage, 0.9) << "term " << term;
  }
  ArrangeParams hv = fast(2);
  hv.hysteresis.variant = HysteresisVariant::kReference;
  EXPECT_NO_THROW(optimizeArrangement(b.sc.input(), hv));
}

TEST(OptimizeArrangement, DeterministicForASeedOnAnyThreadCount) {
  Base b;
  b.scanAll();
  b.standardProposals();
  ArrangeParams p = fast(7, false);
  p.iterations = 3000;
  p.chains = 3;
  const ArrangeResult one = [&] {
    tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 1);
    return optimizeArrangement(b.sc.input(), p);
  }();
  const ArrangeResult two = [&] {
    tbb::task_arena arena(2);
    ArrangeResult r;
    arena.execute([&] { r = optimizeArrangement(b.sc.input(), p); });
    return r;
  }();
  const ArrangeResult again = optimizeArrangement(b.sc.input(), p);
  for (const ArrangeResult* r : {&two, &again}) {
    EXPECT_EQ(r->objective, one.objective);
    EXPECT_EQ(r->accepted, one.accepted);
    EXPECT_EQ(r->restarts, one.restarts);
    EXPECT_EQ(r->best_chain, one.best_chain);
    ASSERT_EQ(r->arrangement.placements.size(), one.arrangement.placements.size());
    for (std::size_t i = 0; i < one.arrangement.placements.size(); ++i) {
      EXPECT_EQ(r->arrangement.placements[i].uid, one.arrangement.placements[i].uid);
      EXPECT_TRUE(r->arrangement.placements[i].pose.isApprox(one.arrangement.placements[i].pose, 0.0));
    }
  }
  EXPECT_EQ(one.iterations, 3 * 3000);
  // Another seed explores differently (same optimum here, different path).
  ArrangeParams q = p;
  q.seed = 8;
  EXPECT_NE(optimizeArrangement(b.sc.input(), q).accepted, one.accepted);
}

TEST(OptimizeArrangement, EmptyAndSingleProposalAreOrdinary) {
  Base b;
  b.scanAll();
  // No proposals at all: the static wall only.
  ArrangeResult r = optimizeArrangement(b.sc.input(), fast(1));
  ASSERT_EQ(r.arrangement.placements.size(), 1u);
  EXPECT_EQ(r.arrangement.placements[0].uid, 0);
  EXPECT_EQ(r.terms.coverage, 0.0);
  EXPECT_EQ(r.terms.intersection, 1.0);
  EXPECT_TRUE(std::isfinite(r.objective));
  // Objects with empty candidate lists.
  b.sc.proposals.objects.push_back({2, kChair, {}});
  r = optimizeArrangement(b.sc.input(), fast(1));
  EXPECT_EQ(r.arrangement.placements.size(), 1u);
  // A single proposal.
  b.sc.candidate(3, b.chair_b, 0.9, true);
  for (const bool greedy : {true, false}) {
    r = optimizeArrangement(b.sc.input(), fast(1, greedy));
    expectAt(r, 3, b.chair_b, "chair b");
    EXPECT_EQ(r.arrangement.placements.size(), 2u);
  }
  // Greedy only (0 iterations), and no previous arrangement: nothing carried, everything novel.
  ArrangeParams g = fast(1);
  g.iterations = 0;
  b.sc.has_previous = false;
  r = optimizeArrangement(b.sc.input(), g);
  EXPECT_EQ(r.iterations, 0);
  EXPECT_EQ(r.arrangement.find(0), nullptr);
  expectAt(r, 3, b.chair_b, "chair b");
  EXPECT_NEAR(r.terms.hysteresis, 0.4, 1e-9);
  // An empty scan.
  Scenario empty;
  empty.scan = {};
  empty.mask.clear();
  empty.addObject(1, kChair, arrange_fixtures::chairGeometry());
  empty.candidate(1, Pose::floor(1, 1, 0), 0.5);
  r = optimizeArrangement(empty.input(), fast(1));
  EXPECT_EQ(r.dynamic_voxels, 0u);
  EXPECT_TRUE(std::isfinite(r.objective));
}

TEST(OptimizeArrangement, StaticObjectsAreCarriedAndNeverSearched) {
  Base b;
  b.scanAll();
  b.standardProposals();
  b.sc.candidate(0, Pose::floor(2, 2, 0), 1.0);  // a proposal for the static wall: ignored
  const ArrangeResult r = optimizeArrangement(b.sc.input(), fast(1));
  ASSERT_NE(r.arrangement.find(0), nullptr);
  EXPECT_TRUE(r.arrangement.find(0)->pose.isApprox(Pose::identity()));
  EXPECT_EQ(r.arrangement.find(0)->score, 1.0);
  EXPECT_EQ(r.arrangement.step, 1);
}

TEST(OptimizeArrangement, BadInputThrows) {
  Base b;
  b.scanAll();
  b.standardProposals();
  ArrangeInput in = b.sc.input();
  const ArrangeParams p = fast(1);
  ArrangeInput bad = in;
  bad.scan = nullptr;
  EXPECT_THROW(optimizeArrangement(bad, p), InvalidArgument);
  bad = in;
  bad.model = nullptr;
  EXPECT_THROW(optimizeArrangement(bad, p), InvalidArgument);
  bad = in;
  bad.proposals = nullptr;
  EXPECT_THROW(optimizeArrangement(bad, p), InvalidArgument);
  bad = in;
  bad.dynamic_mask = bad.dynamic_mask.subspan(1);
  EXPECT_THROW(optimizeArrangement(bad, p), InvalidArgument);
  for (int k = 0; k < 9; ++k) {
    ArrangeParams q = p;
    if (k == 0) q.voxel = 0.f;
    if (k == 1) q.iterations = -1;
    if (k == 2) q.t_end = 0.0;
    if (k == 3) q.t_start = 1e-5;
    if (k == 4) q.restart_probability = 1.5;
    if (k == 5) q.chains = 0;
    if (k == 6) q.max_candidates = 0;
    if (k == 7) q.weights = {0, 0, 0, 0};
    if (k == 8) q.hysteresis.sigma = -1.0;
    EXPECT_THROW(optimizeArrangement(in, q), InvalidArgument) << "case " << k;
  }
  Scenario s2 = b.sc;
  s2.candidate(9, Pose::floor(1, 1, 0), 0.5);  // unknown uid
  EXPECT_THROW(optimizeArrangement(s2.input(), p), InvalidArgument);
  s2 = b.sc;
  s2.proposals.objects[0].candidates[0].score = 1.5;
  EXPECT_THROW(optimizeArrangement(s2.input(), p), InvalidArgument);
  s2 = b.sc;
  s2.proposals.objects.push_back(s2.proposals.objects[0]);  // duplicate uid
  EXPECT_THROW(optimizeArrangement(s2.input(), p), InvalidArgument);
  s2 = b.sc;
  s2.scan.positions[5].x() = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(optimizeArrangement(s2.input(), p), InvalidArgument);
}

}  // namespace
}  // namespace rescan::arrange
