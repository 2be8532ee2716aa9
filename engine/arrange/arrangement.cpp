#include "engine/arrange/arrangement.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <unordered_map>

#include "engine/core/error.h"
#include "engine/core/log.h"
#include "engine/core/random.h"
#include "vdb/arrange/occupancy.h"

namespace rescan::arrange {
namespace {

using Clock = std::chrono::steady_clock;
double secondsSince(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// Scores and hysteresis values are summed in fixed point (2^-40 units), so adding and removing an object
// restores the sum exactly and the objective never drifts along a chain.
constexpr double kFixed = 1099511627776.0;  // 2^40: exact sums for up to 2^23 objects
std::int64_t toFixed(double v) { return static_cast<std::int64_t>(std::llround(v * kFixed)); }

struct Candidate {
  std::int32_t object = 0;             // index into Problem::objects
  Pose pose;
  double score = 0.0;
  std::int64_t score_fx = 0;
  std::int64_t hyst_fx = 0;
  std::vector<std::uint32_t> cover;    // dynamic scan voxels (ranks) its surface voxels hit, ascending
  Vec3d centroid = Vec3d::Zero();      // posed geometry centroid, scan frame
  std::vector<std::pair<std::uint32_t, float>> overlap;  // (other candidate, interpenetration), by other
};

struct Object {
  std::int32_t uid = 0;
  std::int32_t class_id = 0;
  std::vector<std::uint32_t> cands;    // indices into Problem::cands
  std::vector<std::int32_t> same_class;// other objects of the same class
  ShapeStats stats;
  bool had_previous = false;           // placed in the previous arrangement
};

struct Problem {
  std::vector<Object> objects;
  std::vector<Candidate> cands;
  std::size_t scan_voxels = 0;
  double absent_score = -1.0;          // HysteresisParams::absent (< 0: absent objects not counted)
  Weights weights;
  TermSwitches on;
  IntersectionParams ip;
  double swap_max_distance = 0.3;
};

void checkParams(const ArrangeParams& p) {
  const auto bad = [](const char* name, double v) {
    std::ostringstream os;
    os << "optimizeArrangement: " << name << " out of range: " << v;
    throw InvalidArgument(os.str());
  };
  if (!(p.voxel > 0.f) || !std::isfinite(p.voxel)) bad("voxel", p.voxel);
  if (p.iterations < 0) bad("iterations", p.iterations);
  if (!(p.t_end > 0.0) || !std::isfinite(p.t_end)) bad("t_end", p.t_end);
  if (!(p.t_start >= p.t_end) || !std::isfinite(p.t_start)) bad("t_start", p.t_start);
  if (!(p.restart_probability >= 0.0 && p.restart_probability <= 1.0)) bad("restart_probability", p.restart_probability);
  if (p.chains < 1 || p.chains > 256) bad("chains", p.chains);
  if (p.max_candidates < 1) bad("max_candidates", p.max_candidates);
  if (!(p.swap_max_distance >= 0.0)) bad("swap_max_distance", p.swap_max_distance);
  combineTerms(Terms{}, p.weights, p.enabled);  // throws on bad weights
  hysteresisScore(Vec3d::Zero(), nullptr, 1.0, p.hysteresis);
  if (!(p.hysteresis.sigma > 0.0)) bad("hysteresis.sigma", p.hysteresis.sigma);
  if (p.intersection.variant == IntersectionVariant::kMahalanobis &&
      (!(p.intersection.mahalanobis_sigma > 0.0) || !(p.intersection.covariance_floor > 0.0)))
    bad("intersection.mahalanobis_sigma", p.intersection.mahalanobis_sigma);
}

void checkInput(const ArrangeInput& in) {
  if (!in.scan) throw InvalidArgument("optimizeArrangement: scan is null");
  if (!in.model) throw InvalidArgument("optimizeArrangement: model is null");
  if (!in.proposals) throw InvalidArgument("optimizeArrangement: proposals is null");
  if (in.dynamic_mask.size() != in.scan->size()) {
    std::ostringstream os;
    os << "optimizeArrangement: dynamic_mask has " << in.dynamic_mask.size() << " entries for " << in.scan->size()
       << " scan points";
    throw InvalidArgument(os.str());
  }
  if (const auto bad = firstNonFinite(*in.scan); bad >= 0) {
    std::ostringstream os;
    os << "optimizeArrangement: scan point " << bad << " is not finite";
    throw InvalidArgument(os.str());
  }
}

// The object's geometry reduced to one of its own points per half-voxel cell (the lowest index in each,
// object frame): posing a few thousand representatives per candidate instead of every 1 cm point. Actual
// points, not cell centres, so the posed surface lands in the same 5 cm voxels as the full geometry would.
std::vector<Vec3f> reducedGeometry(const PointCloud& g, float voxel) {
  const double inv = 2.0 / static_cast<double>(voxel);
  std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed;
  keyed.reserve(g.size());
  for (std::size_t i = 0; i < g.size(); ++i) {
    const Vec3f& p = g.positions[i];
    if (!p.allFinite() || p.cwiseAbs().maxCoeff() > 1e4f) {
      std::ostringstream os;
      os << "optimizeArrangement: object geometry point " << i << " is not finite or beyond 10 km";
      throw InvalidArgument(os.str());
    }
    const vdb::VoxelCoord c{static_cast<std::int32_t>(std::floor(p.x() * inv)), static_cast<std::int32_t>(std::floor(p.y() * inv)),
                            static_cast<std::int32_t>(std::floor(p.z() * inv))};
    keyed.emplace_back(vdb::packVoxel(c), static_cast<std::uint32_t>(i));
  }
  std::sort(keyed.begin(), keyed.end());
  std::vector<Vec3f> out;
  for (std::size_t k = 0; k < keyed.size(); ++k)
    if (k == 0 || keyed[k].first != keyed[k - 1].first) out.push_back(g.positions[keyed[k].second]);
  return out;
}

// The previous pose of `uid`: in `previous`, else in the latest past arrangement of the model before `step`.
const Placement* previousPlacement(const ArrangeInput& in, std::int32_t uid) {
  if (!in.previous) return nullptr;
  if (const Placement* p = in.previous->find(uid)) return p;
  for (auto it = in.model->arrangements.rbegin(); it != in.model->arrangements.rend(); ++it)
    if (it->step < in.step)
      if (const Placement* p = it->find(uid)) return p;
  return nullptr;
}

// Dynamic scan voxels: voxels of dynamic points, minus those of the carried static objects (when asked).
vdb::VoxelSet dynamicVoxels(const ArrangeInput& in, const ArrangeParams& params, const std::vector<Placement>& statics) {
  std::vector<Vec3f> pts;
  pts.reserve(in.scan->size());
  for (std::size_t i = 0; i < in.scan->size(); ++i)
    if (in.dynamic_mask[i]) pts.push_back(in.scan->positions[i]);
  vdb::VoxelSet v = vdb::VoxelSet::fromPoints(pts, params.voxel);
  if (params.exclude_static_objects && !statics.empty() && !v.empty()) {
    std::vector<Vec3f> occupied;
    for (const Placement& p : statics) {
      const ObjectModel* o = in.model->find(p.uid);
      if (!o) continue;
      for (const auto& q : o->geometry.positions) occupied.push_back(p.pose.apply(q));
    }
    v = v.minus(vdb::VoxelSet::fromPoints(occupied, params.voxel));
  }
  return v;
}

std::vector<Placement> staticPlacements(const ArrangeInput& in) {
  std::vector<Placement> out;
  if (!in.previous) return out;
  for (const Placement& p : in.previous->placements) {
    const ObjectModel* o = in.model->find(p.uid);
    if (o && in.model->isStatic(*o)) out.push_back(p);
  }
  std::sort(out.begin(), out.end(), [](const Placement& a, const Placement& b) { return a.uid < b.uid; });
  return out;
}

// Builds the precomputed problem from per-object candidate lists (already cut to max_candidates).
Problem buildProblem(const ArrangeInput& in, const ArrangeParams& params, const std::vector<ObjectProposals>& props,
                     const vdb::VoxelSet& scan_voxels) {
  Problem pb;
  pb.scan_voxels = scan_voxels.count();
  pb.weights = params.weights;
  pb.absent_score = params.hysteresis.absent;
  pb.on = params.enabled;
  pb.ip = params.intersection;
  pb.swap_max_distance = params.swap_max_distance;
  std::vector<std::vector<Vec3f>> reduced;
  for (const ObjectProposals& op : props) {
    const ObjectModel* o = in.model->find(op.uid);
    Object ob;
    ob.uid = op.uid;
    ob.class_id = o->class_id;
    ob.stats = shapeStats(o->geometry);
    reduced.push_back(reducedGeometry(o->geometry, params.voxel));
    const Placement* prev = previousPlacement(in, op.uid);
    ob.had_previous = prev != nullptr;
    Vec3d prev_centroid = Vec3d::Zero();
    if (prev) prev_centroid = prev->pose.R * ob.stats.centroid + prev->pose.t;
    const auto oi = static_cast<std::int32_t>(pb.objects.size());
    for (const PoseCandidate& pc : op.candidates) {
      Candidate c;
      c.object = oi;
      c.pose = pc.pose;
      c.score = std::clamp(pc.score, 0.0, 1.0);
      c.score_fx = toFixed(c.score);
      c.centroid = pc.pose.R * ob.stats.centroid + pc.pose.t;
      const double diag = ob.stats.diagonal > 0.0 ? ob.stats.diagonal : 1.0;
      c.hyst_fx = toFixed(hysteresisScore(c.centroid, prev ? &prev_centroid : nullptr, diag, params.hysteresis));
      ob.cands.push_back(static_cast<std::uint32_t>(pb.cands.size()));
      pb.cands.push_back(std::move(c));
    }
    pb.objects.push_back(std::move(ob));
  }
  for (std::size_t a = 0; a < pb.objects.size(); ++a)
    for (std::size_t b = 0; b < pb.objects.size(); ++b)
      if (a != b && pb.objects[a].class_id == pb.objects[b].class_id)
        pb.objects[a].same_class.push_back(static_cast<std::int32_t>(b));

  // Voxels of every candidate, once, in parallel (each slot written by one task): surface voxels as ranks
  // of the dynamic scan voxels; solids and their one-voxel erosions for the intersection term.
  const std::size_t nc = pb.cands.size();
  const bool voxel_overlap = params.intersection.variant == IntersectionVariant::kVoxelOverlap;
  std::vector<vdb::VoxelSet> solids(voxel_overlap ? 2 * nc : 0, vdb::VoxelSet(params.voxel));
  tbb::parallel_for(std::size_t{0}, nc, [&](std::size_t i) {
    Candidate& c = pb.cands[i];
    const auto& pts = reduced[static_cast<std::size_t>(c.object)];
    c.cover = scan_voxels.ranksOfPoints(pts, c.pose);
    if (voxel_overlap) {
      solids[i] = vdb::VoxelSet::solidFromPoints(pts, params.voxel, c.pose);
      solids[nc + i] = solids[i].eroded(1);
    }
  });
  if (voxel_overlap && nc > 0) {
    // |S(a) and E(b)| for candidates a, b of different objects: solids on one side, erosions on the other.
    std::vector<std::int32_t> groups(2 * nc);
    std::vector<std::uint8_t> sides(2 * nc);
    for (std::size_t i = 0; i < nc; ++i) {
      groups[i] = groups[nc + i] = pb.cands[i].object;
      sides[i] = 0;
      sides[nc + i] = 1;
    }
    std::unordered_map<std::uint64_t, std::uint32_t> se;  // (a << 32 | b) -> |S(a) and E(b)|
    std::vector<std::pair<std::uint32_t, std::uint32_t>> pairs;
    for (const vdb::PairOverlap& po : vdb::pairwiseOverlaps(solids, groups, sides)) {
      const std::uint32_t a = po.a, b = po.b - static_cast<std::uint32_t>(nc);  // a < nc <= po.b
      se[(static_cast<std::uint64_t>(a) << 32) | b] = po.count;
      pairs.emplace_back(std::min(a, b), std::max(a, b));
    }
    std::sort(pairs.begin(), pairs.end());
    pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
    const auto count = [&](std::uint32_t a, std::uint32_t b) -> std::size_t {
      const auto it = se.find((static_cast<std::uint64_t>(a) << 32) | b);
      return it == se.end() ? 0 : it->second;
    };
    for (const auto& [a, b] : pairs) {
      const std::size_t sa = solids[a].count(), sb = solids[b].count(), ea = solids[nc + a].count(), eb = solids[nc + b].count();
      const double into_b = interpenetration(count(b, a), ea, count(a, b), sa);
      const double into_a = interpenetration(count(a, b), eb, count(b, a), sb);
      const auto v = static_cast<float>(std::max(into_a, into_b));
      if (v <= 0.f) continue;
      pb.cands[a].overlap.emplace_back(b, v);
      pb.cands[b].overlap.emplace_back(a, v);
    }
    for (Candidate& c : pb.cands) std::sort(c.overlap.begin(), c.overlap.end());
  }
  return pb;
}

double pairValue(const Problem& pb, std::uint32_t a, std::uint32_t b) {
  const Candidate& ca = pb.cands[a];
  if (pb.ip.variant == IntersectionVariant::kMahalanobis) {
    const Candidate& cb = pb.cands[b];
    return mahalanobisOverlap(pb.objects[static_cast<std::size_t>(ca.object)].stats, ca.pose,
                              pb.objects[static_cast<std::size_t>(cb.object)].stats, cb.pose, pb.ip);
  }
  const auto it = std::lower_bound(ca.overlap.begin(), ca.overlap.end(), std::pair<std::uint32_t, float>(b, -1.f));
  return (it != ca.overlap.end() && it->first == b) ? static_cast<double>(it->second) : 0.0;
}

// One arrangement of the dynamic objects with its incremental coverage counts.
struct State {
  std::vector<std::int32_t> choice;   // per object: candidate index, or -1 when absent
  std::vector<std::uint16_t> counts;  // per dynamic scan voxel: placed objects covering it
  std::size_t covered = 0;
  std::int64_t score_fx = 0, hyst_fx = 0;
  int placed = 0;
  int absent_previous = 0;  // objects of the previous arrangement not placed now
};

State emptyState(const Problem& pb) {
  State s;
  s.choice.assign(pb.objects.size(), -1);
  s.counts.assign(pb.scan_voxels, 0);
  for (const Object& o : pb.objects) s.absent_previous += o.had_previous ? 1 : 0;
  return s;
}

void add(const Problem& pb, State& s, std::size_t obj, std::uint32_t cand) {
  const Candidate& c = pb.cands[cand];
  for (const std::uint32_t v : c.cover)
    if (s.counts[v]++ == 0) ++s.covered;
  s.score_fx += c.score_fx;
  s.hyst_fx += c.hyst_fx;
  ++s.placed;
  if (pb.objects[obj].had_previous) --s.absent_previous;
  s.choice[obj] = static_cast<std::int32_t>(cand);
}

void remove(const Problem& pb, State& s, std::size_t obj) {
  const auto cand = static_cast<std::uint32_t>(s.choice[obj]);
  const Candidate& c = pb.cands[cand];
  for (const std::uint32_t v : c.cover)
    if (--s.counts[v] == 0) --s.covered;
  s.score_fx -= c.score_fx;
  s.hyst_fx -= c.hyst_fx;
  --s.placed;
  if (pb.objects[obj].had_previous) ++s.absent_previous;
  s.choice[obj] = -1;
}

// Sets `obj` to `cand` (-1: absent), whatever it was.
void assign(const Problem& pb, State& s, std::size_t obj, std::int32_t cand) {
  if (s.choice[obj] == cand) return;
  if (s.choice[obj] >= 0) remove(pb, s, obj);
  if (cand >= 0) add(pb, s, obj, static_cast<std::uint32_t>(cand));
}

Terms terms(const Problem& pb, const State& s) {
  Terms t;
  t.coverage = pb.scan_voxels ? static_cast<double>(s.covered) / static_cast<double>(pb.scan_voxels) : 0.0;
  if (s.placed > 0) {
    t.geometry = static_cast<double>(s.score_fx) / kFixed / s.placed;
    t.hysteresis = static_cast<double>(s.hyst_fx) / kFixed / s.placed;
  }
  if (pb.absent_score >= 0.0 && s.placed + s.absent_previous > 0)  // a disappearance costs like a long move
    t.hysteresis = (static_cast<double>(s.hyst_fx) / kFixed + pb.absent_score * s.absent_previous) /
                   (s.placed + s.absent_previous);
  double worst = 0.0;
  if (s.placed > 1) {
    std::uint32_t placed[1024];
    std::vector<std::uint32_t> heap;
    std::uint32_t* list = placed;
    if (s.placed > 1024) {
      heap.resize(static_cast<std::size_t>(s.placed));
      list = heap.data();
    }
    int n = 0;
    for (const std::int32_t c : s.choice)
      if (c >= 0) list[n++] = static_cast<std::uint32_t>(c);
    for (int i = 0; i < n; ++i)
      for (int j = i + 1; j < n; ++j) worst = std::max(worst, pairValue(pb, list[i], list[j]));
  }
  t.intersection = 1.0 - worst;
  return t;
}

double objective(const Problem& pb, const State& s) { return combineTerms(terms(pb, s), pb.weights, pb.on); }

// Greedy start: add the best (object, candidate) while the objective improves (ties: lower object, then
// lower candidate index). Bounded by the number of objects.
void greedy(const Problem& pb, State& s) {
  double f = objective(pb, s);
  for (std::size_t round = 0; round < pb.objects.size(); ++round) {
    double best = f;
    std::int32_t best_obj = -1, best_cand = -1;
    for (std::size_t o = 0; o < pb.objects.size(); ++o) {
      if (s.choice[o] >= 0) continue;
      for (const std::uint32_t c : pb.objects[o].cands) {
        add(pb, s, o, c);
        const double g = objective(pb, s);
        remove(pb, s, o);
        if (g > best) {
          best = g;
          best_obj = static_cast<std::int32_t>(o);
          best_cand = static_cast<std::int32_t>(c);
        }
      }
    }
    if (best_obj < 0) break;
    add(pb, s, static_cast<std::size_t>(best_obj), static_cast<std::uint32_t>(best_cand));
    f = best;
  }
}

// The candidate of `obj` whose centroid is nearest `where` (ties: lower index), or -1 beyond max_distance.
std::int32_t nearestCandidate(const Problem& pb, std::size_t obj, const Vec3d& where) {
  std::int32_t best = -1;
  double bd = std::numeric_limits<double>::infinity();
  for (const std::uint32_t c : pb.objects[obj].cands) {
    const double d = (pb.cands[c].centroid - where).norm();
    if (d < bd) {
      bd = d;
      best = static_cast<std::int32_t>(c);
    }
  }
  return bd <= pb.swap_max_distance ? best : -1;
}

struct ChainResult {
  std::vector<std::int32_t> best;
  double best_f = 0.0;
  int iterations = 0, accepted = 0, restarts = 0;
  std::array<int, 4> accepted_moves{};
};

ChainResult anneal(const Problem& pb, const State& start, const ArrangeParams& params, std::uint64_t chain_seed) {
  Rng rng(chain_seed);
  State cur = start;
  double f_cur = objective(pb, cur);
  ChainResult r;
  r.best = cur.choice;
  r.best_f = f_cur;
  const std::size_t no = pb.objects.size();
  if (pb.cands.empty()) return r;
  std::vector<std::size_t> absent, placed, movable, swappable;
  enum Move { kAdd, kRemove, kMove, kSwap };
  const int iters = params.iterations;
  for (int it = 0; it < iters; ++it) {
    ++r.iterations;
    const double T = iters > 1 ? params.t_start + (params.t_end - params.t_start) * it / (iters - 1) : params.t_start;
    if (rng.uniform() < params.restart_probability) {
      for (std::size_t o = 0; o < no; ++o) assign(pb, cur, o, r.best[o]);
      f_cur = r.best_f;
      ++r.restarts;
      continue;
    }
    absent.clear();
    placed.clear();
    movable.clear();
    swappable.clear();
    for (std::size_t o = 0; o < no; ++o) {
      if (cur.choice[o] < 0) {
        if (!pb.objects[o].cands.empty()) absent.push_back(o);
        continue;
      }
      placed.push_back(o);
      if (pb.objects[o].cands.size() > 1) movable.push_back(o);
      if (!pb.objects[o].same_class.empty()) swappable.push_back(o);
    }
    Move kinds[4];
    int nk = 0;
    if (!absent.empty()) kinds[nk++] = kAdd;
    if (!placed.empty()) kinds[nk++] = kRemove;
    if (!movable.empty()) kinds[nk++] = kMove;
    if (!swappable.empty()) kinds[nk++] = kSwap;
    if (nk == 0) continue;
    const Move m = kinds[rng.index(static_cast<std::uint64_t>(nk))];
    // Undo record: up to three (object, previous choice), replayed backwards.
    std::size_t uo[3] = {0, 0, 0};
    std::int32_t uc[3] = {-1, -1, -1};
    int nu = 0;
    auto set = [&](std::size_t o, std::int32_t c) {
      uo[nu] = o;
      uc[nu] = cur.choice[o];
      ++nu;
      assign(pb, cur, o, c);
    };
    if (m == kAdd) {
      const std::size_t o = absent[rng.index(absent.size())];
      const auto& cs = pb.objects[o].cands;
      set(o, static_cast<std::int32_t>(cs[rng.index(cs.size())]));
    } else if (m == kRemove) {
      set(placed[rng.index(placed.size())], -1);
    } else if (m == kMove) {
      const std::size_t o = movable[rng.index(movable.size())];
      const auto& cs = pb.objects[o].cands;
      // Another candidate than the current one: draw among the n - 1 others.
      std::size_t k = rng.index(cs.size() - 1);
      const auto cur_c = static_cast<std::uint32_t>(cur.choice[o]);
      const auto pos = static_cast<std::size_t>(std::find(cs.begin(), cs.end(), cur_c) - cs.begin());
      if (k >= pos) ++k;
      set(o, static_cast<std::int32_t>(cs[k]));
    } else {
      const std::size_t a = swappable[rng.index(swappable.size())];
      const auto& partners = pb.objects[a].same_class;
      const auto b = static_cast<std::size_t>(partners[rng.index(partners.size())]);
      const Vec3d where_a = pb.cands[static_cast<std::size_t>(cur.choice[a])].centroid;
      if (cur.choice[b] >= 0) {
        const Vec3d where_b = pb.cands[static_cast<std::size_t>(cur.choice[b])].centroid;
        const std::int32_t na = nearestCandidate(pb, a, where_b), nb = nearestCandidate(pb, b, where_a);
        if (na < 0 || nb < 0) continue;  // no candidate at the other's place: nothing to try
        set(a, -1);  // free a's voxels first so assign never holds both at once
        set(b, nb);
        set(a, na);
      } else {
        const std::int32_t nb = nearestCandidate(pb, b, where_a);
        if (nb < 0) continue;
        set(a, -1);
        set(b, nb);
      }
    }
    const double f_new = objective(pb, cur);
    const double delta = f_new - f_cur;
    if (delta >= 0.0 || rng.uniform() < std::exp(delta / T)) {
      f_cur = f_new;
      ++r.accepted;
      ++r.accepted_moves[static_cast<std::size_t>(m)];
      if (f_cur > r.best_f) {
        r.best_f = f_cur;
        r.best = cur.choice;
      }
    } else {
      for (int u = nu - 1; u >= 0; --u) assign(pb, cur, uo[u], uc[u]);
    }
  }
  return r;
}

struct Cut {
  std::vector<ObjectProposals> props;
  std::size_t candidates = 0;
};

// Validated, dynamic-only proposals cut to max_candidates, in uid order.
Cut cutProposals(const ArrangeInput& in, const ArrangeParams& params) {
  Cut cut;
  std::vector<std::int32_t> seen;
  for (const ObjectProposals& op : in.proposals->objects) {
    const ObjectModel* o = in.model->find(op.uid);
    if (!o) {
      std::ostringstream os;
      os << "optimizeArrangement: proposals for uid " << op.uid << ", which the model does not have";
      throw InvalidArgument(os.str());
    }
    seen.push_back(op.uid);
    if (in.model->isStatic(*o)) {
      log::debug("optimizeArrangement: ignoring proposals for static object ", op.uid);
      continue;
    }
    ObjectProposals c;
    c.uid = op.uid;
    c.class_id = o->class_id;
    for (std::size_t k = 0; k < op.candidates.size(); ++k) {
      const PoseCandidate& pc = op.candidates[k];
      if (!pc.pose.R.allFinite() || !pc.pose.t.allFinite() || !std::isfinite(pc.score) || pc.score < -1e-6 ||
          pc.score > 1.0 + 1e-6) {
        std::ostringstream os;
        os << "optimizeArrangement: uid " << op.uid << " candidate " << k << " has a non-finite pose or a score outside [0, 1] ("
           << pc.score << ")";
        throw InvalidArgument(os.str());
      }
      if (static_cast<int>(c.candidates.size()) < params.max_candidates) c.candidates.push_back(pc);
    }
    cut.candidates += c.candidates.size();
    cut.props.push_back(std::move(c));
  }
  std::sort(seen.begin(), seen.end());
  if (const auto d = std::adjacent_find(seen.begin(), seen.end()); d != seen.end()) {
    std::ostringstream os;
    os << "optimizeArrangement: uid " << *d << " appears twice in the proposals";
    throw InvalidArgument(os.str());
  }
  std::sort(cut.props.begin(), cut.props.end(), [](const ObjectProposals& a, const ObjectProposals& b) { return a.uid < b.uid; });
  if (cut.props.size() >= 65535) throw InvalidArgument("optimizeArrangement: more than 65534 dynamic objects");
  return cut;
}

}  // namespace

ArrangeResult optimizeArrangement(const ArrangeInput& in, const ArrangeParams& params) {
  checkParams(params);
  checkInput(in);
  const auto t0 = Clock::now();
  ArrangeResult res;
  const std::vector<Placement> statics = staticPlacements(in);
  const Cut cut = cutProposals(in, params);
  const vdb::VoxelSet scan_voxels = dynamicVoxels(in, params, statics);
  const Problem pb = buildProblem(in, params, cut.props, scan_voxels);
  res.dynamic_voxels = pb.scan_voxels;
  res.candidates = pb.cands.size();
  res.seconds_setup = secondsSince(t0);

  const auto t1 = Clock::now();
  State start = emptyState(pb);
  if (params.greedy) greedy(pb, start);
  res.seconds_greedy = secondsSince(t1);

  const auto t2 = Clock::now();
  std::vector<ChainResult> chains(static_cast<std::size_t>(params.chains));
  tbb::parallel_for(0, params.chains, [&](int c) {
    chains[static_cast<std::size_t>(c)] = anneal(pb, start, params, hashIndex(params.seed, static_cast<std::uint64_t>(c)));
  });
  std::size_t best = 0;
  for (std::size_t c = 0; c < chains.size(); ++c) {
    res.iterations += chains[c].iterations;
    res.accepted += chains[c].accepted;
    res.restarts += chains[c].restarts;
    for (std::size_t k = 0; k < 4; ++k) res.accepted_moves[k] += chains[c].accepted_moves[k];
    if (chains[c].best_f > chains[best].best_f) best = c;
  }
  res.best_chain = static_cast<int>(best);
  State fin = emptyState(pb);
  for (std::size_t o = 0; o < pb.objects.size(); ++o) assign(pb, fin, o, chains[best].best[o]);
  res.terms = terms(pb, fin);
  res.objective = combineTerms(res.terms, pb.weights, pb.on);
  res.seconds_anneal = secondsSince(t2);

  res.arrangement.step = in.step;
  res.arrangement.placements = statics;
  for (std::size_t o = 0; o < pb.objects.size(); ++o)
    if (fin.choice[o] >= 0) {
      const Candidate& c = pb.cands[static_cast<std::size_t>(fin.choice[o])];
      res.arrangement.placements.push_back({pb.objects[o].uid, c.pose, c.score});
    }
  std::sort(res.arrangement.placements.begin(), res.arrangement.placements.end(),
            [](const Placement& a, const Placement& b) { return a.uid < b.uid; });
  log::debug("optimizeArrangement: step ", in.step, ": ", fin.placed, " dynamic objects of ", pb.objects.size(), ", ",
             pb.cands.size(), " candidates, ", pb.scan_voxels, " dynamic voxels, objective ", res.objective,
             " (coverage ", res.terms.coverage, ", geometry ", res.terms.geometry, ", intersection ", res.terms.intersection,
             ", hysteresis ", res.terms.hysteresis, "), ", res.accepted, "/", res.iterations, " accepted; ",
             res.seconds_setup, " s setup, ", res.seconds_greedy, " s greedy, ", res.seconds_anneal, " s annealing");
  return res;
}

Terms evaluateArrangement(const ArrangeInput& in, const ArrangeParams& params, std::span<const Placement> dynamic) {
  checkParams(params);
  checkInput(in);
  std::vector<ObjectProposals> props;
  for (const Placement& p : dynamic) {
    const ObjectModel* o = in.model->find(p.uid);
    if (!o || in.model->isStatic(*o)) {
      std::ostringstream os;
      os << "evaluateArrangement: uid " << p.uid << (o ? " is static" : " is not in the model");
      throw InvalidArgument(os.str());
    }
    for (const auto& q : props)
      if (q.uid == p.uid) {
        std::ostringstream os;
        os << "evaluateArrangement: uid " << p.uid << " placed twice";
        throw InvalidArgument(os.str());
      }
    props.push_back({p.uid, o->class_id, {PoseCandidate{p.pose, p.score, false}}});
  }
  std::sort(props.begin(), props.end(), [](const ObjectProposals& a, const ObjectProposals& b) { return a.uid < b.uid; });
  const vdb::VoxelSet scan_voxels = dynamicVoxels(in, params, staticPlacements(in));
  const Problem pb = buildProblem(in, params, props, scan_voxels);
  State s = emptyState(pb);
  for (std::size_t o = 0; o < pb.objects.size(); ++o) add(pb, s, o, pb.objects[o].cands[0]);
  return terms(pb, s);
}

}  // namespace rescan::arrange
