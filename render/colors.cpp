// Colour modes (docs/render.md): stable instance palette by uid hash, NYU40 legend colours, errors against
// ground truth, and changes between arrangements of the temporal model.
#include "render/colors.h"

#include <algorithm>
#include <cmath>

#include "engine/core/error.h"
#include "engine/core/random.h"

namespace rescan::render {
namespace {

Rgb hsv(double h, double s, double v) {
  h = h - std::floor(h);
  const double c = v * s, hp = h * 6.0, x = c * (1.0 - std::fabs(std::fmod(hp, 2.0) - 1.0)), m = v - c;
  double r = 0, g = 0, b = 0;
  if (hp < 1) r = c, g = x;
  else if (hp < 2) r = x, g = c;
  else if (hp < 3) g = c, b = x;
  else if (hp < 4) g = x, b = c;
  else if (hp < 5) r = x, b = c;
  else r = c, b = x;
  auto q = [&](double u) { return static_cast<std::uint8_t>(std::clamp(std::lround((u + m) * 255.0), 0L, 255L)); };
  return {q(r), q(g), q(b)};
}

constexpr std::uint64_t kPaletteSeed = 0x52455343414E3842ull;  // fixed: colours never change between runs

}  // namespace

ColorMode parseColorMode(std::string_view text) {
  if (text == "rgb") return ColorMode::kRgb;
  if (text == "instance") return ColorMode::kInstance;
  if (text == "semantic") return ColorMode::kSemantic;
  if (text == "error") return ColorMode::kError;
  if (text == "changes") return ColorMode::kChanges;
  throw InvalidArgument("parseColorMode: unknown mode '" + std::string(text) +
                        "' (expected rgb, instance, semantic, error or changes)");
}

std::string_view colorModeName(ColorMode mode) {
  switch (mode) {
    case ColorMode::kRgb: return "rgb";
    case ColorMode::kInstance: return "instance";
    case ColorMode::kSemantic: return "semantic";
    case ColorMode::kError: return "error";
    case ColorMode::kChanges: return "changes";
  }
  return "unknown";
}

Rgb instanceColor(std::int32_t uid) {
  if (uid == kNoInstance || uid == kPlyNoInstance) return kNoLabelColor;
  const std::uint64_t h = hashIndex(kPaletteSeed, static_cast<std::uint64_t>(static_cast<std::uint32_t>(uid)));
  const double hue = toUnit(h);
  const double sat = 0.55 + 0.35 * static_cast<double>((h >> 8) & 0xFF) / 255.0;
  const double val = 0.70 + 0.25 * static_cast<double>((h >> 16) & 0xFF) / 255.0;
  return hsv(hue, sat, val);
}

Rgb paleColor(Rgb c) {
  Rgb out{};
  for (int i = 0; i < 3; ++i) out[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(std::lround(0.25 * c[static_cast<std::size_t>(i)] + 0.75 * 215.0));
  return out;
}

std::vector<Rgb> rgbColors(const PointCloud& cloud) {
  cloud.validate("rgbColors");
  if (cloud.hasColors()) return cloud.colors;
  return std::vector<Rgb>(cloud.size(), kDefaultPointColor);
}

std::vector<Rgb> instanceColors(const PointCloud& cloud, const StaticClassSet* static_classes) {
  cloud.validate("instanceColors");
  std::vector<Rgb> out(cloud.size(), kNoLabelColor);
  if (!cloud.hasInstances()) return out;
  const bool dim = static_classes != nullptr && cloud.hasClasses();
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    out[i] = instanceColor(cloud.instance_id[i]);
    if (dim && cloud.instance_id[i] != kNoInstance && static_classes->count(cloud.class_id[i]) > 0)
      out[i] = paleColor(out[i]);
  }
  return out;
}

std::vector<Rgb> semanticColors(const PointCloud& cloud, const ClassTable& classes) {
  cloud.validate("semanticColors");
  std::vector<Rgb> out(cloud.size(), kNoLabelColor);
  if (!cloud.hasClasses()) return out;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const std::int32_t c = cloud.class_id[i];
    if (c == 0) continue;
    out[i] = classes.contains(c) ? classes.color(c) : instanceColor(c + 100000);
  }
  return out;
}

double ErrorCounts::accuracy() const {
  const std::size_t labelled = correct + wrong_instance + wrong_class + missed;
  return labelled == 0 ? 0.0 : static_cast<double>(correct) / static_cast<double>(labelled);
}

std::vector<ErrorKind> errorKinds(const PointCloud& prediction, const PointCloud& ground_truth) {
  prediction.validate("errorKinds: prediction");
  ground_truth.validate("errorKinds: ground truth");
  if (prediction.size() != ground_truth.size())
    throw InvalidArgument("errorKinds: prediction has " + std::to_string(prediction.size()) +
                          " points, ground truth " + std::to_string(ground_truth.size()));
  if (!prediction.hasClasses() && !prediction.hasInstances())
    throw InvalidArgument("errorKinds: the prediction has neither classes nor instances");
  if (!ground_truth.hasClasses() && !ground_truth.hasInstances())
    throw InvalidArgument("errorKinds: the ground truth has neither classes nor instances");
  std::vector<ErrorKind> out(prediction.size(), ErrorKind::kIgnored);
  for (std::size_t i = 0; i < out.size(); ++i) {
    const std::int32_t gc = ground_truth.hasClasses() ? ground_truth.class_id[i] : 0;
    const std::int32_t gi = ground_truth.hasInstances() ? ground_truth.instance_id[i] : kNoInstance;
    if (gc == 0 && gi == kNoInstance) continue;
    const std::int32_t pc = prediction.hasClasses() ? prediction.class_id[i] : 0;
    const std::int32_t pi = prediction.hasInstances() ? prediction.instance_id[i] : kNoInstance;
    if (pc == 0 && pi == kNoInstance) out[i] = ErrorKind::kMissed;
    else if (ground_truth.hasClasses() && prediction.hasClasses() && pc != gc) out[i] = ErrorKind::kWrongClass;
    else if (ground_truth.hasInstances() && prediction.hasInstances() && pi != gi) out[i] = ErrorKind::kWrongInstance;
    else out[i] = ErrorKind::kCorrect;
  }
  return out;
}

ErrorCounts countErrors(std::span<const ErrorKind> kinds) {
  ErrorCounts c;
  for (ErrorKind k : kinds) switch (k) {
      case ErrorKind::kIgnored: ++c.ignored; break;
      case ErrorKind::kCorrect: ++c.correct; break;
      case ErrorKind::kWrongInstance: ++c.wrong_instance; break;
      case ErrorKind::kWrongClass: ++c.wrong_class; break;
      case ErrorKind::kMissed: ++c.missed; break;
    }
  return c;
}

Rgb errorColor(ErrorKind kind) {
  switch (kind) {
    case ErrorKind::kIgnored: return {205, 205, 205};
    case ErrorKind::kCorrect: return {120, 190, 120};
    case ErrorKind::kWrongInstance: return {170, 80, 220};
    case ErrorKind::kWrongClass: return {225, 45, 45};
    case ErrorKind::kMissed: return {250, 170, 30};
  }
  return kNoLabelColor;
}

std::vector<Rgb> errorColors(std::span<const ErrorKind> kinds) {
  std::vector<Rgb> out(kinds.size());
  for (std::size_t i = 0; i < kinds.size(); ++i) out[i] = errorColor(kinds[i]);
  return out;
}

std::map<std::int32_t, ChangeKind> changesBetween(const Arrangement* previous, const Arrangement& current,
                                                  const ChangeParams& params) {
  if (!(params.moved.distance >= 0.0) || !(params.moved.yaw >= 0.0))
    throw InvalidArgument("changesBetween: thresholds must be >= 0 (distance " + std::to_string(params.moved.distance) +
                          ", yaw " + std::to_string(params.moved.yaw) + ")");
  std::map<std::int32_t, ChangeKind> out;
  for (const Placement& p : current.placements) {
    if (previous == nullptr) {
      out[p.uid] = ChangeKind::kUnchanged;
      continue;
    }
    const Placement* q = previous->find(p.uid);
    if (q == nullptr) out[p.uid] = ChangeKind::kNew;
    else if (params.moved.moved(q->pose, p.pose))
      out[p.uid] = ChangeKind::kMoved;
    else out[p.uid] = ChangeKind::kUnchanged;
  }
  if (previous != nullptr)
    for (const Placement& q : previous->placements)
      if (current.find(q.uid) == nullptr) out[q.uid] = ChangeKind::kRemoved;
  return out;
}

Rgb changeColor(ChangeKind kind) {
  switch (kind) {
    case ChangeKind::kUnchanged: return {185, 195, 210};
    case ChangeKind::kMoved: return {245, 140, 20};
    case ChangeKind::kNew: return {40, 175, 80};
    case ChangeKind::kRemoved: return {220, 40, 60};
  }
  return kNoLabelColor;
}

std::vector<Rgb> changeColors(const PointCloud& cloud, const std::map<std::int32_t, ChangeKind>& changes) {
  cloud.validate("changeColors");
  std::vector<Rgb> out(cloud.size(), kNoLabelColor);
  if (!cloud.hasInstances()) return out;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const auto it = changes.find(cloud.instance_id[i]);
    if (it != changes.end()) out[i] = changeColor(it->second);
  }
  return out;
}

std::string_view errorKindName(ErrorKind kind) {
  switch (kind) {
    case ErrorKind::kIgnored: return "no ground truth";
    case ErrorKind::kCorrect: return "correct";
    case ErrorKind::kWrongInstance: return "wrong instance";
    case ErrorKind::kWrongClass: return "wrong class";
    case ErrorKind::kMissed: return "missed";
  }
  return "unknown";
}

std::string_view changeKindName(ChangeKind kind) {
  switch (kind) {
    case ChangeKind::kUnchanged: return "unchanged";
    case ChangeKind::kMoved: return "moved";
    case ChangeKind::kNew: return "new";
    case ChangeKind::kRemoved: return "removed";
  }
  return "unknown";
}

std::vector<LegendEntry> errorLegend() {
  std::vector<LegendEntry> out;
  for (ErrorKind k : {ErrorKind::kCorrect, ErrorKind::kWrongInstance, ErrorKind::kWrongClass, ErrorKind::kMissed,
                      ErrorKind::kIgnored})
    out.push_back({errorColor(k), std::string(errorKindName(k))});
  return out;
}

Rgb movedGhostColor() {
  const Rgb m = changeColor(ChangeKind::kMoved);
  Rgb g;
  for (int c = 0; c < 3; ++c) g[c] = static_cast<std::uint8_t>(std::lround(0.3 * m[c] + 0.7 * 250.0));
  return g;
}

std::vector<LegendEntry> changesLegend() {
  std::vector<LegendEntry> out;
  for (ChangeKind k : {ChangeKind::kUnchanged, ChangeKind::kMoved, ChangeKind::kNew, ChangeKind::kRemoved}) {
    out.push_back({changeColor(k), std::string(changeKindName(k))});
    if (k == ChangeKind::kMoved) out.push_back({movedGhostColor(), "moved: old place"});
  }
  return out;
}

std::vector<LegendEntry> semanticLegend(const PointCloud& cloud, const ClassTable& classes, std::size_t max_entries) {
  cloud.validate("semanticLegend");
  std::map<std::int32_t, std::size_t> counts;
  for (std::int32_t c : cloud.class_id)
    if (c != 0) ++counts[c];
  std::vector<std::pair<std::int32_t, std::size_t>> v(counts.begin(), counts.end());
  std::stable_sort(v.begin(), v.end(), [](const auto& a, const auto& b) { return a.second > b.second; });
  std::vector<LegendEntry> out;
  for (const auto& [id, n] : v) {
    if (out.size() >= max_entries) break;
    out.push_back({classes.contains(id) ? classes.color(id) : instanceColor(id + 100000), classes.name(id)});
  }
  return out;
}

}  // namespace rescan::render
