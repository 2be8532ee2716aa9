#pragma once
// Multi-label graph-cut smoothing of transferred labels (Rescan section 3.5; docs/transfer.md "Smoothing"):
// a Potts energy over a k-nearest-neighbour graph of the scan, minimised by alpha-expansion with a real
// max-flow solver (Boykov-Kolmogorov, Debian's libmaxflow).
//
//   E(L) = sum_p data_cost * c_p * [L_p != L0_p]  +  sum_{(p,q)} potts_weight * max(0, n_p.n_q)^normal_exponent * [L_p != L_q]
//
// L0 = the input labels, c_p = per-point confidence (1 when not given), edges = the k nearest neighbours
// within `radius` of every point (symmetrised, each pair once). Without scan normals the edge weight is
// potts_weight. Labels are arbitrary int32 values (instance uids, kNoInstance included, which is a label
// like any other: "unlabelled" competes on equal terms).
#include <cstdint>
#include <span>
#include <vector>

#include "engine/core/point_cloud.h"

namespace rescan::transfer {

struct SmoothParams {
  std::size_t k = 8;             // neighbours per point (reference: 8)
  float radius = 0.05f;          // metres: neighbours farther than this are not connected (reference: 5 cm)
  double data_cost = 30.0;       // cost of leaving a point's input label, times its confidence (reference: 30)
  double potts_weight = 10.0;    // Potts weight lambda (reference: 10)
  int normal_exponent = 16;      // edge weight lambda * max(0, n.n')^exponent (reference: 16)
  int sweeps = 2;                // fixed number of passes over all labels (fewer when a pass changes nothing)
  // Each expansion of label a is restricted to points within this many graph hops of points that carry
  // a (now or in the input): points farther away cannot gain by taking a in one move, and the restriction
  // keeps 500 k-point scans fast. Every restricted move is still an exact optimum over its variables,
  // so the energy never increases.
  int expansion_hops = 2;
  // Cell of the k-NN search's grid, metres, used within [radius / 8, radius]; 0: `radius`. The neighbours
  // found are the same for any cell; a cell of a few point spacings keeps a dense scan's queries from
  // visiting hundreds of points each (the step sets it from the scan's measured spacing).
  float index_cell = 0.f;
};

struct SmoothResult {
  std::vector<std::int32_t> labels;   // per scan point
  double energy_before = 0.0;         // E(L0)
  double energy_after = 0.0;          // E(labels) <= energy_before
  std::vector<double> energy_trace;   // energy after every accepted expansion (non-increasing)
  int iterations = 0;                 // sweeps run
  std::size_t expansions = 0;         // accepted moves (one per connected piece of an expansion that lowered the energy)
  std::size_t changed = 0;            // points whose label differs from the input
  std::size_t edges = 0;              // graph edges
  std::size_t label_count = 0;        // distinct labels
};

// `labels`: one per scan point. `confidence`: empty (all 1) or one finite value >= 0 per point (e.g.
// TransferResult::confidence). Throws InvalidArgument for mismatched sizes, an empty or non-finite scan,
// bad confidences or parameters (k = 0, non-positive radius, negative costs, sweeps < 0, hops < 1,
// exponent < 0). Deterministic: labels expanded in ascending order, fixed sweeps, serial graph cuts.
SmoothResult smoothLabels(const PointCloud& scan, std::span<const std::int32_t> labels,
                          std::span<const float> confidence, const SmoothParams& params = {});

}  // namespace rescan::transfer
