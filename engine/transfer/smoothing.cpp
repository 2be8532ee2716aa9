// Alpha-expansion (Boykov, Veksler, Zabih 2001) over a Potts energy on a k-NN graph (Rescan section 3.5;
// the reference's parameters: 8 neighbours within 5 cm, data cost 30, weight 10 (n.n')^16). Each move
// "some points switch to alpha" is a binary submodular problem, cut exactly by Boykov-Kolmogorov max-flow
// (Kolmogorov-Zabih construction). Moves are accepted only when they lower the energy, evaluated exactly,
// so rounding in the flow can never make it rise.
#include "engine/transfer/smoothing.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#if defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wshadow"
#pragma GCC diagnostic ignored "-Wpedantic"
#pragma GCC diagnostic ignored "-Wunused-parameter"
#endif
#include <maxflow/graph.h>
#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "engine/core/error.h"
#include "engine/points/grid_index.h"

namespace rescan::transfer {
namespace {

using FlowGraph = maxflow::Graph<double, double, double>;

struct Edge {
  std::uint32_t a = 0, b = 0;  // a < b
  double w = 0.0;
};

void checkInput(const PointCloud& scan, std::span<const std::int32_t> labels, std::span<const float> conf, const SmoothParams& p) {
  scan.validate("smoothLabels scan");
  if (scan.empty()) throw InvalidArgument("smoothLabels: empty scan");
  if (labels.size() != scan.size())
    throw InvalidArgument("smoothLabels: " + std::to_string(labels.size()) + " labels for " + std::to_string(scan.size()) + " points");
  if (!conf.empty() && conf.size() != scan.size())
    throw InvalidArgument("smoothLabels: " + std::to_string(conf.size()) + " confidences for " + std::to_string(scan.size()) + " points");
  for (std::size_t i = 0; i < conf.size(); ++i)
    if (!std::isfinite(conf[i]) || conf[i] < 0.f) throw InvalidArgument("smoothLabels: confidence " + std::to_string(i) + " is " + std::to_string(conf[i]));
  if (const auto bad = firstNonFinite(scan); bad >= 0) throw InvalidArgument("smoothLabels: scan point " + std::to_string(bad) + " is not finite");
  if (p.k == 0 || p.k > 64) throw InvalidArgument("smoothLabels: k must be in 1..64, got " + std::to_string(p.k));
  if (!(p.radius > 0.f) || !std::isfinite(p.radius)) throw InvalidArgument("smoothLabels: radius must be finite and > 0, got " + std::to_string(p.radius));
  if (!(p.data_cost >= 0.0) || !std::isfinite(p.data_cost)) throw InvalidArgument("smoothLabels: data_cost must be finite and >= 0");
  if (!(p.potts_weight >= 0.0) || !std::isfinite(p.potts_weight)) throw InvalidArgument("smoothLabels: potts_weight must be finite and >= 0");
  if (p.normal_exponent < 0 || p.normal_exponent > 256) throw InvalidArgument("smoothLabels: normal_exponent must be in 0..256, got " + std::to_string(p.normal_exponent));
  if (p.sweeps < 0 || p.sweeps > 100) throw InvalidArgument("smoothLabels: sweeps must be in 0..100, got " + std::to_string(p.sweeps));
  if (p.expansion_hops < 1 || p.expansion_hops > 100) throw InvalidArgument("smoothLabels: expansion_hops must be in 1..100, got " + std::to_string(p.expansion_hops));
}

// Symmetrised k-NN edges, each unordered pair once, sorted by (a, b).
std::vector<Edge> buildEdges(const PointCloud& scan, const SmoothParams& p) {
  const std::size_t n = scan.size();
  // index_cell within [radius / 8, radius]: a degenerate spacing cannot make the grid absurdly fine.
  const float cell = p.index_cell > 0.f ? std::clamp(p.index_cell, 0.125f * p.radius, p.radius) : p.radius;
  const points::GridIndex index(scan.positions, cell);
  // Each point's up to k neighbours in a flat table (k slots a point, `count` of them used).
  std::vector<std::uint32_t> nbrs(n * p.k);
  std::vector<std::uint8_t> count(n, 0);
  // Queries in the index's cell order (spatially coherent: several times faster than input order); each
  // point's answer lands in its own slot, so the order does not change the result.
  const auto order = index.cellOrder();
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1024), [&](const tbb::blocked_range<std::size_t>& r) {
    std::vector<points::Neighbor> nb;
    for (std::size_t t = r.begin(); t != r.end(); ++t) {
      const std::size_t i = order[t];
      index.knn(scan.positions[i], p.k + 1, p.radius, nb);
      std::uint32_t* out = &nbrs[i * p.k];
      std::size_t c = 0;
      for (const auto& q : nb)
        if (q.index != i && c < p.k) out[c++] = q.index;
      count[i] = static_cast<std::uint8_t>(c);
    }
  });
  // The symmetrised edges sorted by (a, b), each pair once: point a's edges go to its neighbours above it
  // and to the points above it that have a as a neighbour. The latter are gathered per point (the
  // reversed lists, CSR), then each point's few candidates sorted and made unique: no sort over all n k
  // pairs.
  std::vector<std::uint32_t> rev_start(n + 1, 0);
  for (std::size_t j = 0; j < n; ++j)
    for (std::size_t c = 0; c < count[j]; ++c)
      if (nbrs[j * p.k + c] < j) ++rev_start[nbrs[j * p.k + c] + 1];
  for (std::size_t i = 0; i < n; ++i) rev_start[i + 1] += rev_start[i];
  std::vector<std::uint32_t> rev(rev_start[n]);
  {
    std::vector<std::uint32_t> fill(rev_start.begin(), rev_start.end() - 1);
    for (std::size_t j = 0; j < n; ++j)  // ascending j: each point's reversed list comes out sorted
      for (std::size_t c = 0; c < count[j]; ++c)
        if (const std::uint32_t a = nbrs[j * p.k + c]; a < j) rev[fill[a]++] = static_cast<std::uint32_t>(j);
  }
  // Per point: its edges to higher points, sorted and unique; counted, then written at their offsets.
  const auto upper = [&](std::size_t a, std::vector<std::uint32_t>& out) {
    out.assign(rev.begin() + rev_start[a], rev.begin() + rev_start[a + 1]);
    for (std::size_t c = 0; c < count[a]; ++c)
      if (nbrs[a * p.k + c] > a) out.push_back(nbrs[a * p.k + c]);
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
  };
  std::vector<std::uint32_t> edge_start(n + 1, 0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const tbb::blocked_range<std::size_t>& r) {
    std::vector<std::uint32_t> up;
    for (std::size_t a = r.begin(); a != r.end(); ++a) {
      upper(a, up);
      edge_start[a + 1] = static_cast<std::uint32_t>(up.size());
    }
  });
  for (std::size_t i = 0; i < n; ++i) edge_start[i + 1] += edge_start[i];
  std::vector<Edge> edges(edge_start[n]);
  const bool normals = scan.hasNormals();
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const tbb::blocked_range<std::size_t>& r) {
    std::vector<std::uint32_t> up;
    for (std::size_t a = r.begin(); a != r.end(); ++a) {
      upper(a, up);
      for (std::size_t c = 0; c < up.size(); ++c) {
        const std::uint32_t b = up[c];
        double w = p.potts_weight;
        if (normals) {
          const double d = std::max(0.0, static_cast<double>(scan.normals[a].dot(scan.normals[b])));
          w *= std::pow(std::min(1.0, d), p.normal_exponent);
        }
        edges[edge_start[a] + c] = Edge{static_cast<std::uint32_t>(a), b, w};
      }
    }
  });
  return edges;
}

// The k-NN graph with the edge numbers of every point (CSR: point i's edges are adj[start[i] .. start[i+1])).
struct Graph {
  std::vector<Edge> edges;
  std::vector<std::uint32_t> start, adj;

  // Calls visit(j, edge) for every edge (i, j) of point i, in adjacency order.
  template <class Visit>
  void forEachNeighbour(std::uint32_t i, Visit&& visit) const {
    for (std::uint32_t k = start[i]; k < start[i + 1]; ++k) {
      const Edge& e = edges[adj[k]];
      visit(e.a == i ? e.b : e.a, e);
    }
  }
};

Graph buildGraph(const PointCloud& scan, const SmoothParams& p) {
  const std::size_t n = scan.size();
  Graph g;
  g.edges = buildEdges(scan, p);
  g.start.assign(n + 1, 0);
  g.adj.resize(2 * g.edges.size());
  for (const auto& e : g.edges) {
    ++g.start[e.a + 1];
    ++g.start[e.b + 1];
  }
  for (std::size_t i = 0; i < n; ++i) g.start[i + 1] += g.start[i];
  std::vector<std::uint32_t> fill(g.start.begin(), g.start.end() - 1);
  for (std::uint32_t e = 0; e < g.edges.size(); ++e) {
    g.adj[fill[g.edges[e].a]++] = e;
    g.adj[fill[g.edges[e].b]++] = e;
  }
  return g;
}

// Labels as dense numbers in ascending label order (the fixed expansion order), the input labelling L0,
// the current labelling L and each point's cost of leaving its input label.
struct Labelling {
  std::vector<std::int32_t> values;  // dense number -> label
  std::vector<std::uint32_t> L0, L;
  std::vector<double> cost;

  double D(std::size_t i, std::uint32_t l) const { return l == L0[i] ? 0.0 : cost[i]; }
};

Labelling denseLabels(std::span<const std::int32_t> labels, std::span<const float> confidence, const SmoothParams& p) {
  const std::size_t n = labels.size();
  Labelling lab;
  lab.values.assign(labels.begin(), labels.end());
  std::sort(lab.values.begin(), lab.values.end());
  lab.values.erase(std::unique(lab.values.begin(), lab.values.end()), lab.values.end());
  const auto dense = [&](std::int32_t v) {
    return static_cast<std::uint32_t>(std::lower_bound(lab.values.begin(), lab.values.end(), v) - lab.values.begin());
  };
  lab.L0.resize(n);
  lab.L.resize(n);
  for (std::size_t i = 0; i < n; ++i) lab.L0[i] = lab.L[i] = dense(labels[i]);
  lab.cost.resize(n);
  for (std::size_t i = 0; i < n; ++i) lab.cost[i] = p.data_cost * (confidence.empty() ? 1.0 : static_cast<double>(confidence[i]));
  return lab;
}

double energy(const Graph& g, const Labelling& lab) {
  double s = 0.0;
  for (std::size_t i = 0; i < lab.L.size(); ++i) s += lab.D(i, lab.L[i]);
  for (const auto& e : g.edges) s += lab.L[e.a] != lab.L[e.b] ? e.w : 0.0;
  return s;
}

// Per-point scratch of one expansion, reset to -1 after it.
struct Workspace {
  std::vector<std::int32_t> node;  // point -> local variable number in its piece (kVar: not numbered yet)
  std::vector<std::int32_t> hop;   // BFS depth from the expanded label's points
  std::vector<std::uint32_t> region, frontier, next, vars, comp;
  explicit Workspace(std::size_t n) : node(n, -1), hop(n, -1) {}
};

constexpr std::int32_t kVar = std::numeric_limits<std::int32_t>::max();  // a variable not yet numbered

// Region of an expansion: `seeds` (the points labelled alpha now or in the input) and every point within
// `hops` graph hops of them, in BFS order; ws.hop holds their depth.
void growRegion(const Graph& g, const std::vector<std::uint32_t>& seeds, int hops, Workspace& ws) {
  ws.region.clear();
  ws.frontier.clear();
  for (const std::uint32_t i : seeds) {
    if (ws.hop[i] >= 0) continue;
    ws.hop[i] = 0;
    ws.region.push_back(i);
    ws.frontier.push_back(i);
  }
  for (int h = 1; h <= hops && !ws.frontier.empty(); ++h) {
    ws.next.clear();
    for (const std::uint32_t i : ws.frontier)
      g.forEachNeighbour(i, [&](std::uint32_t j, const Edge&) {
        if (ws.hop[j] >= 0) return;
        ws.hop[j] = h;
        ws.region.push_back(j);
        ws.next.push_back(j);
      });
    ws.frontier.swap(ws.next);
  }
}

// The connected piece of the move's variables that contains `seed` (pieces share no edge), into ws.comp,
// with ws.node holding each member's local number.
void collectPiece(const Graph& g, std::uint32_t seed, Workspace& ws) {
  ws.comp.clear();
  ws.comp.push_back(seed);
  ws.node[seed] = 0;
  for (std::size_t head = 0; head < ws.comp.size(); ++head)
    g.forEachNeighbour(ws.comp[head], [&](std::uint32_t j, const Edge&) {
      if (ws.node[j] != kVar) return;
      ws.node[j] = static_cast<std::int32_t>(ws.comp.size());
      ws.comp.push_back(j);
    });
}

// Cuts one connected piece ws.comp of the move "switch to alpha" and applies the result when it lowers the
// energy E (updated). Returns whether it was applied.
bool solvePiece(const Graph& g, std::uint32_t alpha, Workspace& ws, Labelling& lab, double& E) {
  const std::vector<std::uint32_t>& comp = ws.comp;
  std::vector<std::uint32_t>& L = lab.L;
  // Binary move: x_p = 1 takes alpha (sink side), x_p = 0 keeps L_p (source side).
  std::vector<double> e0(comp.size(), 0.0), e1(comp.size(), 0.0);
  std::size_t pair_edges = 0;
  for (std::size_t v = 0; v < comp.size(); ++v) {
    const std::uint32_t i = comp[v];
    e0[v] = lab.D(i, L[i]);
    e1[v] = lab.D(i, alpha);
    g.forEachNeighbour(i, [&](std::uint32_t j, const Edge& e) {
      if (ws.node[j] >= 0) {
        pair_edges += j > i ? 1 : 0;
        return;
      }
      e0[v] += L[i] != L[j] ? e.w : 0.0;  // j fixed at L[j]
      e1[v] += alpha != L[j] ? e.w : 0.0;
    });
  }
  FlowGraph flow(static_cast<int>(comp.size()), static_cast<int>(std::max<std::size_t>(1, pair_edges)));
  flow.add_node(static_cast<int>(comp.size()));
  for (std::size_t v = 0; v < comp.size(); ++v) {
    const std::uint32_t i = comp[v];
    g.forEachNeighbour(i, [&](std::uint32_t j, const Edge& e) {
      if (ws.node[j] < 0 || j < i) return;
      // E(0,0) = w[L_i != L_j], E(0,1) = E(1,0) = w, E(1,1) = 0 (both differ from alpha):
      // E = A + (C - A) x_i + (D - C) x_j + (B + C - A - D)(1 - x_i) x_j.
      const double A = L[i] != L[j] ? e.w : 0.0, B = e.w, C = e.w;
      const std::size_t vj = static_cast<std::size_t>(ws.node[j]);
      e1[v] += C - A;   // >= 0
      e0[vj] += C;      // (D - C) x_j with D = 0: -C x_j, i.e. +C on x_j = 0 (constant shift)
      flow.add_edge(static_cast<int>(v), static_cast<int>(vj), B + C - A, 0.0);
    });
  }
  for (std::size_t v = 0; v < comp.size(); ++v) {
    const double m = std::min(e0[v], e1[v]);
    flow.add_tweights(static_cast<int>(v), e1[v] - m, e0[v] - m);  // source cap paid on the sink side
  }
  flow.maxflow();
  // Exact energy change of the proposed move, over the variables and their edges.
  std::vector<std::uint32_t> proposed;
  for (std::size_t v = 0; v < comp.size(); ++v)
    if (flow.what_segment(static_cast<int>(v)) == FlowGraph::SINK) proposed.push_back(comp[v]);
  if (proposed.empty()) return false;
  double before = 0.0, after = 0.0;
  for (const std::uint32_t i : proposed) {
    before += lab.D(i, L[i]);
    after += lab.D(i, alpha);
  }
  // Edge terms: every edge with at least one proposed endpoint, counted once (L is still the old labelling).
  for (const std::uint32_t i : proposed) ws.hop[i] = -2;  // mark "switching" (hop reset below anyway)
  for (const std::uint32_t i : proposed)
    g.forEachNeighbour(i, [&](std::uint32_t j, const Edge& e) {
      const bool j_switch = ws.hop[j] == -2;
      if (j_switch && j < i) return;  // counted from the other end
      before += L[i] != L[j] ? e.w : 0.0;
      after += alpha != (j_switch ? alpha : L[j]) ? e.w : 0.0;
    });
  for (const std::uint32_t i : proposed) ws.hop[i] = 0;  // back to "in the region"
  const double delta = after - before;
  if (delta < -1e-9 * std::max(1.0, std::abs(E))) {
    for (const std::uint32_t i : proposed) L[i] = alpha;
    E += delta;
    return true;
  }
  return false;
}

// One expansion of label alpha over its region (`seeds`: the points labelled alpha now or in the input).
// Every accepted piece appends the energy to res.energy_trace and counts in res.expansions. Returns the
// number of accepted pieces.
std::size_t expand(const Graph& g, std::uint32_t alpha, const std::vector<std::uint32_t>& seeds, const SmoothParams& p,
                   Workspace& ws, Labelling& lab, double& E, SmoothResult& res) {
  growRegion(g, seeds, p.expansion_hops, ws);
  ws.vars.clear();
  for (const std::uint32_t i : ws.region)
    if (lab.L[i] != alpha) ws.vars.push_back(i);
  std::sort(ws.vars.begin(), ws.vars.end());
  for (const std::uint32_t i : ws.vars) ws.node[i] = kVar;
  // The variables split into connected pieces that do not interact (no edge joins two pieces), so each
  // piece is cut on its own: many small flow graphs instead of one large one, the same optimum.
  std::size_t accepted = 0;
  for (const std::uint32_t seed : ws.vars) {
    if (ws.node[seed] != kVar) continue;
    collectPiece(g, seed, ws);
    if (solvePiece(g, alpha, ws, lab, E)) {
      res.energy_trace.push_back(E);
      ++res.expansions;
      ++accepted;
    }
  }
  for (const std::uint32_t i : ws.vars) ws.node[i] = -1;
  for (const std::uint32_t i : ws.region) ws.hop[i] = -1;
  return accepted;
}

}  // namespace

SmoothResult smoothLabels(const PointCloud& scan, std::span<const std::int32_t> labels, std::span<const float> confidence,
                          const SmoothParams& p) {
  checkInput(scan, labels, confidence, p);
  const std::size_t n = scan.size();
  Labelling lab = denseLabels(labels, confidence, p);
  const Graph g = buildGraph(scan, p);

  SmoothResult res;
  res.edges = g.edges.size();
  res.label_count = lab.values.size();
  res.energy_before = energy(g, lab);
  double E = res.energy_before;

  Workspace ws(n);
  for (int sweep = 0; sweep < p.sweeps; ++sweep) {
    std::size_t accepted_this_sweep = 0;
    std::vector<std::vector<std::uint32_t>> members(lab.values.size());
    for (std::uint32_t i = 0; i < n; ++i) {
      members[lab.L[i]].push_back(i);
      if (lab.L0[i] != lab.L[i]) members[lab.L0[i]].push_back(i);
    }
    for (std::uint32_t alpha = 0; alpha < lab.values.size(); ++alpha)
      accepted_this_sweep += expand(g, alpha, members[alpha], p, ws, lab, E, res);
    res.iterations = sweep + 1;
    if (accepted_this_sweep == 0) break;
  }

  res.energy_after = energy(g, lab);
  res.labels.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    res.labels[i] = lab.values[lab.L[i]];
    res.changed += lab.L[i] != lab.L0[i] ? 1 : 0;
  }
  return res;
}

}  // namespace rescan::transfer
