#pragma once
// Arrangement optimisation (Rescan section 3.4; docs/arrangement.md): chooses which dynamic
// objects are in the new scan and at which of their proposed poses, by a greedy start and simulated
// annealing on the weighted mean of the coverage, geometry, intersection and hysteresis terms
// (engine/arrange/energy.h). Static objects are carried over from the previous arrangement unchanged.
//
// Cost: every candidate pose's surface voxels (for coverage, as indices of the dynamic scan voxels) and solid
// voxels (for intersection, as pairwise overlaps) are computed once; an annealing move then costs the moved
// object's voxels plus the placed pairs, independent of the scan's size.
// Deterministic for (input, params): chain c draws from Rng(hashIndex(seed, c)), chains run in parallel
// (TBB) and the best objective wins, ties by the lower chain index, so any thread count gives one result.
#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "engine/arrange/energy.h"
#include "engine/core/model.h"
#include "engine/core/point_cloud.h"
#include "engine/core/proposal.h"

namespace rescan::arrange {

struct ArrangeParams {
  Weights weights = Weights::paper();  // paper {2.0, 0.3, 1.0, 1.8}; Weights::referenceAnnealing() {1.8, 0.5, 1.0, 3.0}
  TermSwitches enabled;                // all on; switch one off for the paper's ablation
  HysteresisParams hysteresis;         // novel 0.4, h 0.4, sigma 0.5 m fixed width
  IntersectionParams intersection;     // voxel overlap of solids (kVoxelOverlap) or the paper's kMahalanobis
  float voxel = 0.05f;                 // metres, coverage and intersection voxels (paper: 5 cm)
  int iterations = 25000;              // annealing iterations per chain (paper: 25k); 0 = greedy only
  double t_start = 0.01;               // temperature of the first iteration (objective units; reference 0.01)
  double t_end = 1e-4;                 // temperature of the last (linear cooling; reference 1e-4)
  double restart_probability = 0.005;  // per iteration: return to the best state found so far (paper 0.5%)
  std::uint64_t seed = 1;
  int chains = 1;                      // independent annealing chains from the greedy state, run in parallel
  int max_candidates = 32;             // candidates per object used: its best ones (proposal order)
  bool greedy = true;                  // greedy start; false: annealing starts from no dynamic object
  double swap_max_distance = 0.3;      // metres: a swap puts each object at its candidate nearest the other's
                                       // place, and is refused when that candidate is farther than this
  // Scan voxels occupied by the carried static objects' posed geometry (previous arrangement) are removed
  // from the dynamic voxels too, so cabinets and shelves the RANSAC pass does not find are not asked to be
  // covered. Uses the model only, never the scan's labels.
  bool exclude_static_objects = true;
};

struct ArrangeInput {
  const PointCloud* scan = nullptr;          // the new scan S_i (positions), scan frame
  std::span<const std::uint8_t> dynamic_mask;// per scan point: 1 = dynamic (from detectStaticStructure)
  const TemporalModel* model = nullptr;      // objects (geometry in object frame) and past arrangements
  const ProposalSet* proposals = nullptr;    // candidate poses per dynamic object
  const Arrangement* previous = nullptr;     // A_{i-1}; null: nothing carried, every object novel
  std::int32_t step = 0;                     // k of the new arrangement
};

struct ArrangeResult {
  Arrangement arrangement;     // static placements copied from previous + chosen dynamic ones, sorted by uid;
                               // a dynamic placement's score is its candidate's score; scan left empty
  double objective = 0.0;      // weighted mean of the enabled terms, higher is better
  Terms terms;                 // the four terms of the result (also those disabled)
  int iterations = 0;          // annealing iterations over all chains
  int accepted = 0;            // accepted moves over all chains
  int restarts = 0;            // returns to the best state over all chains
  std::array<int, 4> accepted_moves{};  // accepted add, remove, move, swap moves over all chains
  int best_chain = 0;
  std::size_t dynamic_voxels = 0;  // |V_S|: dynamic scan voxels the coverage term counts
  std::size_t candidates = 0;      // candidate poses used, over all objects
  double seconds_setup = 0.0;      // voxelising candidates, pairwise overlaps
  double seconds_greedy = 0.0;
  double seconds_anneal = 0.0;
};

// Throws InvalidArgument naming the problem: a null scan, model or proposals; a mask whose size differs
// from the scan's; a non-finite scan point; a proposal for a uid the model lacks, a duplicate uid, or a
// candidate with a non-finite pose or a score outside [0, 1]; bad parameters (voxel <= 0, iterations < 0,
// t_end <= 0 or t_start < t_end, restart probability outside [0, 1], chains outside 1..256,
// max_candidates < 1, weights that are negative or sum to zero over the enabled terms).
// Proposals for static objects are ignored. No candidates at all gives the static placements only.
ArrangeResult optimizeArrangement(const ArrangeInput& input, const ArrangeParams& params = {});

// The terms of a given set of dynamic placements (poses and scores as given), computed from scratch with the
// same voxels as optimizeArrangement: for tests, tools and the closed forms of docs/arrangement.md.
// Static placements (and unknown or repeated uids) in `dynamic` throw InvalidArgument.
Terms evaluateArrangement(const ArrangeInput& input, const ArrangeParams& params, std::span<const Placement> dynamic);

}  // namespace rescan::arrange
