// Rescan evaluation metrics (paper section 5; docs/eval_format.md).
// Semantic Label and Semantic Instance follow the ScanNet benchmark scripts as the Rescan authors ran
// them (evaluate_semantic_label.py, evaluate_semantic_instance.py, 40 NYU classes); Instance Transfer
// follows their evaluate_instance_transfer.py with the equivalence swap as docs/eval_format.md states it
// (the base itself is a candidate, so a correct id is never swapped away) and without its limits
// (instance ids of any size, no 256 cap).
#include "engine/eval/metrics.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <unordered_map>
#include <unordered_set>

#include "engine/core/error.h"

namespace rescan::eval {
namespace {

// ---- Histograms keyed by small label tuples. ----
struct Key3 {
  std::int32_t a, b, c;
  bool operator==(const Key3&) const = default;
};
struct Key3Hash {
  std::size_t operator()(const Key3& k) const {
    std::uint64_t h = static_cast<std::uint32_t>(k.a);
    h = h * 0x9E3779B97F4A7C15ull ^ static_cast<std::uint32_t>(k.b);
    h = h * 0x9E3779B97F4A7C15ull ^ static_cast<std::uint32_t>(k.c);
    return static_cast<std::size_t>(h ^ (h >> 29));
  }
};
using Hist3 = std::unordered_map<Key3, std::uint64_t, Key3Hash>;

// Adds one to hist[key]; consecutive points usually share labels, so runs are counted before hashing.
class RunCounter {
 public:
  explicit RunCounter(Hist3& hist) : hist_(hist) {}
  ~RunCounter() = default;
  void add(const Key3& k) {
    if (n_ > 0 && k == last_) {
      ++n_;
      return;
    }
    flush();
    last_ = k;
    n_ = 1;
  }
  void flush() {
    if (n_ > 0) hist_[last_] += n_;
    n_ = 0;
  }

 private:
  Hist3& hist_;
  Key3 last_{0, 0, 0};
  std::uint64_t n_ = 0;
};

bool contains(const std::vector<std::int32_t>& sorted, std::int32_t v) {
  return std::binary_search(sorted.begin(), sorted.end(), v);
}

double ratio(std::uint64_t num, std::uint64_t den) {
  return den == 0 ? kUndefined : static_cast<double>(num) / static_cast<double>(den);
}

// Mean of the defined values, kUndefined when there is none.
double nanMean(const std::vector<double>& v) {
  double s = 0.0;
  std::size_t n = 0;
  for (double x : v)
    if (!std::isnan(x)) s += x, ++n;
  return n ? s / static_cast<double>(n) : kUndefined;
}

// Instance Transfer of one scan (evaluate_instance_transfer.py; docs/eval_format.md, "Metrics").
// rows[g][p]: points with GT value g and predicted value p, values = instance + 1 (0 = none).
std::vector<InstanceIoU> instanceTransfer(std::map<std::int64_t, std::map<std::int64_t, std::uint64_t>> rows,
                                          const std::map<std::int64_t, std::int32_t>& gt_class,
                                          const store::Equivalences* equivalences,
                                          const std::optional<std::vector<std::int32_t>>& changed) {
  std::map<std::int64_t, std::int64_t> credited;  // GT value -> predicted value counted as TP
  if (equivalences) {
    for (const auto& [base, eqs] : equivalences->groups) {
      const std::int64_t b = static_cast<std::int64_t>(base) + 1;
      auto row_it = rows.find(b);
      if (row_it == rows.end()) continue;  // base not in this scan's GT
      auto& row = row_it->second;
      auto at = [&](std::int64_t v) {
        auto it = row.find(v);
        return it == row.end() ? std::uint64_t{0} : it->second;
      };
      // The candidate with the largest overlap in row b; the base wins ties, then list order.
      std::int64_t best = b;
      std::uint64_t best_count = at(b);
      for (std::int32_t e : eqs) {
        const std::int64_t v = static_cast<std::int64_t>(e) + 1;
        if (at(v) > best_count) best = v, best_count = at(v);
      }
      if (best != b) {
        const std::uint64_t own = at(b);
        row[b] = best_count;
        row[best] = own;
        credited[b] = best;
      }
    }
  }
  std::map<std::int64_t, std::uint64_t> col_sum;
  for (const auto& [g, row] : rows)
    for (const auto& [p, n] : row) col_sum[p] += n;

  std::set<std::int32_t> changed_set;
  if (changed) changed_set.insert(changed->begin(), changed->end());

  std::vector<InstanceIoU> out;
  for (const auto& [g, row] : rows) {
    if (g == 0) continue;  // "no instance" is not an instance
    InstanceIoU r;
    r.instance = static_cast<std::int32_t>(g - 1);
    r.class_id = gt_class.at(g);
    auto cr = credited.find(g);
    r.credited = static_cast<std::int32_t>((cr == credited.end() ? g : cr->second) - 1);
    std::uint64_t row_total = 0;
    for (const auto& [p, n] : row) row_total += n;
    auto tp_it = row.find(g);
    r.tp = tp_it == row.end() ? 0 : tp_it->second;
    r.gt_points = row_total;
    r.fn = row_total - r.tp;
    auto none = row.find(0);  // predicted without an instance (the swaps never move column 0)
    r.unlabelled = none == row.end() ? 0 : none->second;
    auto cs = col_sum.find(g);
    r.fp = (cs == col_sum.end() ? 0 : cs->second) - r.tp;
    r.iou = static_cast<double>(r.tp) / static_cast<double>(r.tp + r.fp + r.fn);
    r.changed = changed_set.count(r.instance) > 0;
    out.push_back(r);
  }
  return out;
}

// ---- Semantic Label over a scope. ----
SemanticLabelResult semanticLabel(std::span<const StepCounts* const> steps, const ClassVariant& variant,
                                  const ClassTable& names) {
  const auto& cls = variant.semantic;
  std::map<std::int32_t, ClassIoU> by_class;
  for (std::int32_t c : cls) by_class[c] = ClassIoU{c, names.name(c), 0, 0, 0, kUndefined};
  for (const StepCounts* s : steps) {
    for (const auto& e : s->classes) {
      if (!contains(cls, e.gt_class)) continue;  // GT outside the variant: ignored
      if (e.pred_class == e.gt_class) {
        by_class[e.gt_class].tp += e.count;
        continue;
      }
      by_class[e.gt_class].fn += e.count;  // a miss, whatever was predicted
      if (contains(cls, e.pred_class)) by_class[e.pred_class].fp += e.count;
    }
  }
  SemanticLabelResult r;
  std::vector<double> ious;
  for (auto& [c, v] : by_class) {
    v.iou = ratio(v.tp, v.tp + v.fp + v.fn);
    ious.push_back(v.iou);
    r.classes.push_back(v);
  }
  r.mean_iou = nanMean(ious);
  for (double x : ious) r.classes_counted += std::isnan(x) ? 0 : 1;
  return r;
}

// ---- Semantic Instance over a scope (evaluate_semantic_instance.py). ----

// One scan's instances and masks for one variant, as ScanNet's assign_instances_for_scan builds them.
struct ScanMatches {
  struct Gt {
    std::int32_t class_id;
    std::uint64_t points;
    std::vector<std::pair<std::size_t, std::uint64_t>> matched_pred;  // (pred index, intersection)
  };
  struct Pred {
    std::int32_t class_id;
    std::uint64_t points;
    double confidence;
    std::uint64_t void_intersection;                                // points on GT outside the variant
    std::vector<std::pair<std::size_t, std::uint64_t>> matched_gt;  // (gt index, intersection)
  };
  std::vector<Gt> gts;      // every GT instance of a variant class, in export-id order
  std::vector<Pred> preds;  // every mask of a variant class with >= min_region_size points, in id order
};

ScanMatches assignInstances(const StepCounts& s, const std::vector<std::int32_t>& cls, std::uint64_t min_size) {
  ScanMatches m;
  std::vector<std::ptrdiff_t> gt_of_segment(s.segments.size(), -1);
  for (std::size_t i = 0; i < s.segments.size(); ++i) {
    if (!contains(cls, s.segments[i].class_id)) continue;
    gt_of_segment[i] = static_cast<std::ptrdiff_t>(m.gts.size());
    m.gts.push_back({s.segments[i].class_id, s.segments[i].points, {}});
  }
  std::vector<std::ptrdiff_t> pred_of_mask(s.masks.size(), -1);
  for (std::size_t i = 0; i < s.masks.size(); ++i) {
    const PredMask& pm = s.masks[i];
    if (!contains(cls, pm.class_id) || pm.points < min_size) continue;
    pred_of_mask[i] = static_cast<std::ptrdiff_t>(m.preds.size());
    m.preds.push_back({pm.class_id, pm.points, pm.confidence, 0, {}});
  }
  // Overlaps are sorted by (mask, segment), so matched lists come out in ScanNet's iteration order.
  for (const MaskOverlap& o : s.overlaps) {
    const std::ptrdiff_t p = pred_of_mask[o.mask];
    if (p < 0) continue;
    auto& pred = m.preds[static_cast<std::size_t>(p)];
    const std::ptrdiff_t g = gt_of_segment[o.segment];
    if (g < 0) {
      pred.void_intersection += o.count;
      continue;
    }
    auto& gt = m.gts[static_cast<std::size_t>(g)];
    if (gt.class_id != pred.class_id) continue;
    pred.matched_gt.emplace_back(static_cast<std::size_t>(g), o.count);
    gt.matched_pred.emplace_back(static_cast<std::size_t>(p), o.count);
  }
  return m;
}

double iouOf(std::uint64_t a, std::uint64_t b, std::uint64_t inter) {
  return static_cast<double>(inter) / static_cast<double>(a + b - inter);
}

SemanticInstanceResult semanticInstance(std::span<const StepCounts* const> steps, const ClassVariant& variant,
                                        const MetricParams& params) {
  const auto& cls = variant.instance;
  const std::uint64_t min_size = params.min_region_size;
  std::vector<ScanMatches> scans;
  scans.reserve(steps.size());
  for (const StepCounts* s : steps) scans.push_back(assignInstances(*s, cls, min_size));

  SemanticInstanceResult r;
  r.overlaps = scannetApOverlaps();
  const std::size_t n_main = r.overlaps.size();
  r.overlaps.push_back(kAp25Overlap);

  for (std::int32_t c : cls) {
    ClassAp ca;
    ca.class_id = c;
    ca.name = params.classes.name(c);
    for (const auto& sm : scans) {
      for (const auto& g : sm.gts) ca.gt_instances += (g.class_id == c && g.points >= min_size) ? 1 : 0;
      for (const auto& p : sm.preds) ca.pred_instances += p.class_id == c ? 1 : 0;
    }
    r.classes.push_back(std::move(ca));
  }

  for (std::size_t oi = 0; oi < r.overlaps.size(); ++oi) {
    const double th = r.overlaps[oi];
    // pred_visited: a prediction matched to one GT instance cannot match another (reset per threshold).
    std::vector<std::vector<char>> visited(scans.size());
    for (std::size_t si = 0; si < scans.size(); ++si) visited[si].assign(scans[si].preds.size(), 0);

    for (ClassAp& ca : r.classes) {
      const std::int32_t c = ca.class_id;
      std::vector<Detection> dets;
      std::uint64_t hard_fn = 0;
      for (std::size_t si = 0; si < scans.size(); ++si) {
        const ScanMatches& sm = scans[si];
        // Matched GT instances: one TP each at the best score; extra matches become FPs.
        for (const auto& gt : sm.gts) {
          if (gt.class_id != c || gt.points < min_size) continue;
          bool found = false;
          double score = -std::numeric_limits<double>::infinity();
          for (const auto& [pi, inter] : gt.matched_pred) {
            if (visited[si][pi]) continue;
            const auto& pred = sm.preds[pi];
            if (iouOf(gt.points, pred.points, inter) <= th) continue;
            if (found) {
              // Already matched: the lower-scored one is a false positive (and, as in ScanNet, this
              // prediction is not marked visited).
              dets.push_back({std::min(score, pred.confidence), false});
              score = std::max(score, pred.confidence);
            } else {
              found = true;
              score = pred.confidence;
              visited[si][pi] = 1;
            }
          }
          if (found)
            dets.push_back({score, true});
          else
            ++hard_fn;
        }
        // Unmatched predictions are false positives unless they lie mostly on ignored points
        // (GT outside the variant, or GT instances too small to count).
        for (const auto& pred : sm.preds) {
          if (pred.class_id != c) continue;
          bool found_gt = false;
          for (const auto& [gi, inter] : pred.matched_gt)
            if (iouOf(sm.gts[gi].points, pred.points, inter) > th) {
              found_gt = true;
              break;
            }
          if (found_gt) continue;
          std::uint64_t ignored = pred.void_intersection;
          for (const auto& [gi, inter] : pred.matched_gt)
            if (sm.gts[gi].points < min_size) ignored += inter;
          const double proportion = static_cast<double>(ignored) / static_cast<double>(pred.points);
          if (proportion <= th) dets.push_back({pred.confidence, false});
        }
      }
      const bool has_gt = ca.gt_instances > 0;
      const bool has_pred = ca.pred_instances > 0;
      const double ap = has_gt && has_pred ? averagePrecision(dets, hard_fn) : has_gt ? 0.0 : kUndefined;
      ca.ap_at.push_back(ap);
    }
  }

  std::vector<double> ap, ap50, ap25;
  for (ClassAp& ca : r.classes) {
    double s = 0.0;
    for (std::size_t i = 0; i < n_main; ++i) s += ca.ap_at[i];
    ca.ap = s / static_cast<double>(n_main);  // NaN stays NaN
    ca.ap50 = ca.ap_at[0];
    ca.ap25 = ca.ap_at[n_main];
    ap.push_back(ca.ap);
    ap50.push_back(ca.ap50);
    ap25.push_back(ca.ap25);
    r.classes_counted += std::isnan(ca.ap) ? 0 : 1;
  }
  r.ap = nanMean(ap);
  r.ap50 = nanMean(ap50);
  r.ap25 = nanMean(ap25);
  return r;
}

InstanceTransferResult instanceTransferScope(std::span<const StepCounts* const> steps) {
  InstanceTransferResult r;
  double scan_sum = 0.0, moved_sum = 0.0;
  double bin_sum[3] = {0.0, 0.0, 0.0};
  for (int b = 0; b < 3; ++b) r.moved_by_size.push_back({kSizeBinEdges[b], kSizeBinEdges[b + 1], kUndefined, 0});
  for (const StepCounts* s : steps) {
    if (s->has_changed) ++r.scans_with_truth;
    if (s->instances.empty()) continue;
    double sum = 0.0;
    for (const auto& i : s->instances) {
      sum += i.iou;
      r.labelled_points += i.gt_points;
      r.unlabelled_points += i.unlabelled;
      r.wrong_points += i.gt_points - i.tp - i.unlabelled;
      if (i.changed) {
        moved_sum += i.iou, ++r.moved_instances;
        for (int b = 0; b < 3; ++b)
          if (i.gt_points >= kSizeBinEdges[b] && i.gt_points < kSizeBinEdges[b + 1]) bin_sum[b] += i.iou, ++r.moved_by_size[b].moved_instances;
      }
    }
    scan_sum += sum / static_cast<double>(s->instances.size());
    ++r.scans;
    r.instances += s->instances.size();
  }
  if (r.scans) r.mean = scan_sum / static_cast<double>(r.scans);
  if (r.moved_instances) r.moved_mean = moved_sum / static_cast<double>(r.moved_instances);
  for (int b = 0; b < 3; ++b)
    if (r.moved_by_size[b].moved_instances) r.moved_by_size[b].moved_mean = bin_sum[b] / static_cast<double>(r.moved_by_size[b].moved_instances);
  r.unlabelled_rate = ratio(r.unlabelled_points, r.labelled_points);
  r.wrong_instance_rate = ratio(r.wrong_points, r.labelled_points);
  return r;
}

ChangeScore changeScore(const ChangeCounts& c) {
  return {c, ratio(c.correct, c.reported), ratio(c.correct, c.truth)};
}

ChangeReportResult changeReportScope(std::span<const StepCounts* const> steps) {
  ChangeReportResult r;
  StepChangeCounts sum;
  for (const StepCounts* s : steps)
    if (s->changes) sum += *s->changes, ++r.scans;
  if (r.scans == 0) return r;
  ChangeCounts all = sum.moved;
  all += sum.disappeared;
  all += sum.appeared;
  r.moved = changeScore(sum.moved);
  r.disappeared = changeScore(sum.disappeared);
  r.appeared = changeScore(sum.appeared);
  r.all = changeScore(all);
  return r;
}

ScopeResult scope(std::span<const StepCounts* const> steps, const MetricParams& params) {
  ScopeResult r;
  r.scans = steps.size();
  for (const StepCounts* s : steps) r.points += s->points;
  for (const ClassVariant& v : params.variants)
    r.variants.push_back({v.name, semanticLabel(steps, v, params.classes), semanticInstance(steps, v, params)});
  r.instance_transfer = instanceTransferScope(steps);
  r.change_report = changeReportScope(steps);
  return r;
}

ClassVariant checked(ClassVariant v) {
  std::sort(v.semantic.begin(), v.semantic.end());
  v.semantic.erase(std::unique(v.semantic.begin(), v.semantic.end()), v.semantic.end());
  std::sort(v.instance.begin(), v.instance.end());
  v.instance.erase(std::unique(v.instance.begin(), v.instance.end()), v.instance.end());
  return v;
}

}  // namespace

ClassVariant nyu40Variant() {
  ClassVariant v{"nyu40", {}, {}};
  for (std::int32_t c = 1; c <= 40; ++c) v.semantic.push_back(c);
  v.instance = v.semantic;
  return v;
}

ClassVariant scannetVariant() {
  ClassVariant v{"scannet", {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 14, 16, 24, 28, 33, 34, 36, 39}, {}};
  for (std::int32_t c : v.semantic)
    if (c != 1 && c != 2) v.instance.push_back(c);
  return v;
}

std::vector<ClassVariant> variantsByName(std::string_view name) {
  if (name == "nyu40") return {nyu40Variant()};
  if (name == "scannet") return {scannetVariant()};
  if (name == "all") return {nyu40Variant(), scannetVariant()};
  throw InvalidArgument("variantsByName: unknown variant '" + std::string(name) + "' (nyu40, scannet or all)");
}

std::vector<double> scannetApOverlaps() {
  // numpy's arange fills start + i * ((start + step) - start).
  const double start = 0.5, step = 0.05, stop = 0.95;
  const double delta = (start + step) - start;
  const auto n = static_cast<std::size_t>(std::ceil((stop - start) / step));
  std::vector<double> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = i == 0 ? start : start + static_cast<double>(i) * delta;
  return v;
}

StepCounts countStep(const StepLabels& in, std::string scene, int k) {
  const std::size_t n = in.gt_class.size();
  if (in.gt_instance.size() != n || in.pred_class.size() != n || in.pred_instance.size() != n)
    throw InvalidArgument("countStep: label arrays differ in size (GT class " + std::to_string(n) + ", GT instance " +
                          std::to_string(in.gt_instance.size()) + ", predicted class " +
                          std::to_string(in.pred_class.size()) + ", predicted instance " +
                          std::to_string(in.pred_instance.size()) + ")");
  StepCounts s;
  s.scene = std::move(scene);
  s.k = k;
  s.points = n;
  s.has_changed = in.changed.has_value();

  Hist3 joint;    // (GT class, GT instance, predicted instance)
  Hist3 classes;  // (GT class, predicted class, 0)
  Hist3 votes;    // (predicted instance, predicted class, 0)
  {
    RunCounter cj(joint), cc(classes), cv(votes);
    for (std::size_t i = 0; i < n; ++i) {
      const std::int32_t gc = in.gt_class[i], gi = in.gt_instance[i];
      const std::int32_t pc = in.pred_class[i], pi = in.pred_instance[i];
      if (gi < kNoInstance || pi < kNoInstance)
        throw InvalidArgument("countStep: point " + std::to_string(i) + " has instance id " +
                              std::to_string(std::min(gi, pi)) + " (ids are >= 0, or -1 for none)");
      cj.add({gc, gi, pi});
      cc.add({gc, pc, 0});
      if (pi != kNoInstance) cv.add({pi, pc, 0});
    }
    cj.flush();
    cc.flush();
    cv.flush();
  }

  for (const auto& [key, count] : classes) s.classes.push_back({key.a, key.b, count});
  std::sort(s.classes.begin(), s.classes.end(), [](const ClassPairCount& a, const ClassPairCount& b) {
    return std::pair(a.gt_class, a.pred_class) < std::pair(b.gt_class, b.pred_class);
  });

  // Predicted masks: majority class per predicted instance.
  std::map<std::int32_t, std::map<std::int32_t, std::uint64_t>> mask_votes;
  for (const auto& [key, count] : votes) mask_votes[key.a][key.b] += count;
  std::map<std::int32_t, std::uint32_t> mask_index;
  for (const auto& [inst, by_class] : mask_votes) {
    PredMask m;
    m.instance = inst;
    std::uint64_t best = 0;
    for (const auto& [c, v] : by_class) {
      m.points += v;
      if (v > best) best = v, m.class_id = c;  // ascending class order: ties keep the smaller id
    }
    mask_index[inst] = static_cast<std::uint32_t>(s.masks.size());
    s.masks.push_back(m);
  }

  // GT segments (class, instance), overlaps with masks, and the instance-value confusion.
  std::map<std::pair<std::int32_t, std::int32_t>, std::uint64_t> segment_points;
  for (const auto& [key, count] : joint) segment_points[{key.a, key.b}] += count;
  std::map<std::pair<std::int32_t, std::int32_t>, std::uint32_t> segment_index;
  for (const auto& [key, count] : segment_points) {
    segment_index[key] = static_cast<std::uint32_t>(s.segments.size());
    s.segments.push_back({key.first, key.second, count});
  }
  std::map<std::int64_t, std::map<std::int64_t, std::uint64_t>> rows;
  std::map<std::int64_t, std::map<std::int32_t, std::uint64_t>> gt_class_votes;
  for (const auto& [key, count] : joint) {
    if (key.c != kNoInstance) s.overlaps.push_back({mask_index.at(key.c), segment_index.at({key.a, key.b}), count});
    rows[std::int64_t{key.b} + 1][std::int64_t{key.c} + 1] += count;
    gt_class_votes[std::int64_t{key.b} + 1][key.a] += count;
  }
  std::sort(s.overlaps.begin(), s.overlaps.end(), [](const MaskOverlap& a, const MaskOverlap& b) {
    return std::pair(a.mask, a.segment) < std::pair(b.mask, b.segment);
  });
  std::map<std::int64_t, std::int32_t> gt_class;
  for (const auto& [g, by_class] : gt_class_votes) {
    std::uint64_t best = 0;
    for (const auto& [c, v] : by_class)
      if (v > best) best = v, gt_class[g] = c;
  }
  s.instances = instanceTransfer(std::move(rows), gt_class, in.equivalences, in.changed);
  return s;
}

double averagePrecision(std::span<const Detection> detections, std::uint64_t hard_false_negatives) {
  // Sort by ascending score; each distinct score is a threshold: detections at or above it are kept.
  std::vector<Detection> d(detections.begin(), detections.end());
  std::stable_sort(d.begin(), d.end(), [](const Detection& a, const Detection& b) { return a.score < b.score; });
  const std::size_t n = d.size();
  std::vector<std::uint64_t> cumsum(n);
  std::uint64_t acc = 0;
  for (std::size_t i = 0; i < n; ++i) cumsum[i] = acc += d[i].true_positive ? 1 : 0;
  const std::uint64_t num_true = acc;

  std::vector<double> precision, recall;
  for (std::size_t i = 0; i < n; ++i) {
    if (i > 0 && d[i].score == d[i - 1].score) continue;  // not the first index of its score
    const std::uint64_t below = i == 0 ? 0 : cumsum[i - 1];
    const std::uint64_t tp = num_true - below;
    const std::uint64_t fp = (n - i) - tp;
    const std::uint64_t fn = below + hard_false_negatives;
    precision.push_back(static_cast<double>(tp) / static_cast<double>(tp + fp));
    recall.push_back(tp + fn == 0 ? 0.0 : static_cast<double>(tp) / static_cast<double>(tp + fn));
  }
  precision.push_back(1.0);  // the artificial first point of the curve
  recall.push_back(0.0);

  // Step widths: np.convolve([r0, r0, r1, ..., r_m, 0], [-0.5, 0, 0.5], 'valid').
  std::vector<double> padded;
  padded.push_back(recall.front());
  padded.insert(padded.end(), recall.begin(), recall.end());
  padded.push_back(0.0);
  double ap = 0.0;
  for (std::size_t j = 0; j < precision.size(); ++j) ap += precision[j] * (0.5 * padded[j] - 0.5 * padded[j + 2]);
  return ap;
}

ScopeResult computeScope(std::span<const StepCounts> steps, const MetricParams& params_in) {
  MetricParams params = params_in;
  for (auto& v : params.variants) v = checked(std::move(v));
  std::vector<const StepCounts*> ptrs;
  for (const auto& s : steps) ptrs.push_back(&s);
  return scope(ptrs, params);
}

EvalReport computeReport(std::span<const StepCounts> steps, const MetricParams& params_in) {
  MetricParams params = params_in;
  for (auto& v : params.variants) v = checked(std::move(v));
  EvalReport report;
  report.min_region_size = params.min_region_size;

  std::vector<const StepCounts*> all;
  std::vector<std::string> scene_order;
  std::map<std::string, std::vector<const StepCounts*>> by_scene;
  for (const auto& s : steps) {
    all.push_back(&s);
    auto [it, inserted] = by_scene.try_emplace(s.scene);
    if (inserted) scene_order.push_back(s.scene);
    it->second.push_back(&s);
  }
  report.overall = scope(all, params);
  for (const auto& name : scene_order) {
    ScopeResult r = scope(by_scene[name], params);
    r.scene = name;
    report.scenes.push_back(std::move(r));
  }
  for (const StepCounts* s : all) {
    StepResult sr;
    const StepCounts* one[] = {s};
    sr.metrics = scope(one, params);
    sr.metrics.scene = s->scene;
    sr.metrics.k = s->k;
    sr.instances = s->instances;
    if (s->changes) sr.change_checks = s->changes->checks;
    report.steps.push_back(std::move(sr));
  }
  std::map<int, std::vector<const StepCounts*>> by_k;
  for (const StepCounts* s : all) by_k[s->k].push_back(s);
  for (const auto& [k, list] : by_k) {
    ScopeResult r = scope(list, params);
    r.k = k;
    report.by_step.push_back(std::move(r));
  }
  return report;
}

// ---- JSON ----
namespace {

nlohmann::json num(double v) { return std::isnan(v) ? nlohmann::json(nullptr) : nlohmann::json(v); }

nlohmann::json scopeJson(const ScopeResult& s) {
  nlohmann::json j;
  if (!s.scene.empty()) j["scene"] = s.scene;
  if (s.k >= 0) j["k"] = s.k;
  j["scans"] = s.scans;
  j["points"] = s.points;
  const auto& it = s.instance_transfer;
  j["instance_transfer"] = {{"mean", num(it.mean)},
                            {"scans", it.scans},
                            {"instances", it.instances},
                            {"moved_mean", num(it.moved_mean)},
                            {"moved_instances", it.moved_instances},
                            {"scans_with_truth", it.scans_with_truth},
                            {"labelled_points", it.labelled_points},
                            {"unlabelled_points", it.unlabelled_points},
                            {"wrong_points", it.wrong_points},
                            {"unlabelled_rate", num(it.unlabelled_rate)},
                            {"wrong_instance_rate", num(it.wrong_instance_rate)}};
  nlohmann::json bins = nlohmann::json::array();
  for (const auto& b : it.moved_by_size) {
    nlohmann::json jb{{"min_points", b.min_points}, {"moved_mean", num(b.moved_mean)}, {"moved_instances", b.moved_instances}};
    if (b.max_points != std::numeric_limits<std::uint64_t>::max()) jb["max_points"] = b.max_points;  // exclusive
    bins.push_back(jb);
  }
  j["instance_transfer"]["moved_by_size"] = bins;
  const auto& cr = s.change_report;
  if (cr.scans > 0) {
    auto score = [](const ChangeScore& c) {
      return nlohmann::json{{"precision", num(c.precision)}, {"recall", num(c.recall)}, {"reported", c.counts.reported},
                            {"correct", c.counts.correct}, {"truth", c.counts.truth}};
    };
    j["change_report"] = {{"scans", cr.scans}, {"moved", score(cr.moved)}, {"disappeared", score(cr.disappeared)},
                          {"appeared", score(cr.appeared)}, {"all", score(cr.all)}};
  }
  for (const auto& v : s.variants) {
    nlohmann::json jv;
    jv["semantic_label"] = {{"mean_iou", num(v.semantic_label.mean_iou)},
                            {"classes_counted", v.semantic_label.classes_counted}};
    for (const auto& c : v.semantic_label.classes) {
      if (c.tp + c.fp + c.fn == 0) continue;  // neither in GT nor predicted: nothing to say
      jv["semantic_label"]["classes"].push_back(
          {{"id", c.class_id}, {"name", c.name}, {"iou", num(c.iou)}, {"tp", c.tp}, {"fp", c.fp}, {"fn", c.fn}});
    }
    const auto& si = v.semantic_instance;
    jv["semantic_instance"] = {{"ap", num(si.ap)},
                               {"ap50", num(si.ap50)},
                               {"ap25", num(si.ap25)},
                               {"classes_counted", si.classes_counted},
                               {"overlaps", si.overlaps}};
    for (const auto& c : si.classes) {
      if (c.gt_instances == 0 && c.pred_instances == 0) continue;
      nlohmann::json at = nlohmann::json::array();
      for (double x : c.ap_at) at.push_back(num(x));
      jv["semantic_instance"]["classes"].push_back({{"id", c.class_id},
                                                    {"name", c.name},
                                                    {"gt_instances", c.gt_instances},
                                                    {"pred_instances", c.pred_instances},
                                                    {"ap", num(c.ap)},
                                                    {"ap50", num(c.ap50)},
                                                    {"ap25", num(c.ap25)},
                                                    {"ap_at", at}});
    }
    j["variants"][v.variant] = jv;
  }
  return j;
}

}  // namespace

std::string toJson(const EvalReport& report, int indent) {
  nlohmann::json j;
  j["format"] = "rescan-eval";
  j["version"] = 1;
  j["min_region_size"] = report.min_region_size;
  j["equivalences"] = report.sequence_equivalences ? "sequence" : "step";
  j["notes"] = {
      {"semantic_label", "one confusion matrix over all points of all scans; mean over classes with defined IoU"},
      {"semantic_instance", "ScanNet AP pooled over all scans; ap = mean over IoU 0.50..0.90 (ScanNet's nine)"},
      {"instance_transfer", "mean over scans of the per-scan mean IoU over GT instances"},
      {"moved_mean", "mean over all GT instances in changed_since_0, pooled over the scope's steps"},
      {"moved_by_size", "moved_mean of the changed instances with min_points <= GT points in that scan < max_points"},
      {"unlabelled_rate", "GT points with an instance predicted without one, over all GT points with an instance (lower is better)"},
      {"wrong_instance_rate", "GT points with an instance predicted with another instance's id (lower is better)"},
      {"change_report", "the step records' moved/disappeared/appeared against truth.json, relative to the previous step"},
      {"by_step", "each step index k pooled over every scene"}};
  j["overall"] = scopeJson(report.overall);
  j["scenes"] = nlohmann::json::array();
  for (const auto& s : report.scenes) j["scenes"].push_back(scopeJson(s));
  j["steps"] = nlohmann::json::array();
  for (const auto& s : report.steps) {
    nlohmann::json js = scopeJson(s.metrics);
    js["instances"] = nlohmann::json::array();
    for (const auto& i : s.instances)
      js["instances"].push_back({{"instance", i.instance},
                                 {"class", i.class_id},
                                 {"credited", i.credited},
                                 {"gt_points", i.gt_points},
                                 {"tp", i.tp},
                                 {"fp", i.fp},
                                 {"fn", i.fn},
                                 {"unlabelled", i.unlabelled},
                                 {"iou", i.iou},
                                 {"changed", i.changed}});
    if (!s.change_checks.empty()) {
      js["change_checks"] = nlohmann::json::array();
      for (const auto& c : s.change_checks) js["change_checks"].push_back(changeCheckJson(c));
    }
    j["steps"].push_back(js);
  }
  j["by_step"] = nlohmann::json::array();
  for (const auto& s : report.by_step) j["by_step"].push_back(scopeJson(s));
  return j.dump(indent);
}

}  // namespace rescan::eval
