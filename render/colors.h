#pragma once
// Colour modes for pictures (docs/render.md). CPU only. Every function returns one colour per point of the cloud
// (index aligned) or a legend; nothing depends on the order in which uids appear, so the same uid has the
// same colour in every step and every picture of a scene.
#include <cstdint>
#include <map>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "engine/core/class_table.h"
#include "engine/core/model.h"
#include "engine/core/motion.h"
#include "engine/core/point_cloud.h"

namespace rescan::render {

enum class ColorMode { kRgb, kInstance, kSemantic, kError, kChanges };
// "rgb", "instance", "semantic", "error", "changes"; throws InvalidArgument otherwise.
ColorMode parseColorMode(std::string_view text);
std::string_view colorModeName(ColorMode mode);

inline constexpr Rgb kNoLabelColor{135, 135, 135};  // points without an instance / class
inline constexpr Rgb kDefaultPointColor{200, 200, 200};  // rgb mode for a cloud without colours

// The colour of instance `uid`: a fixed hash of the uid into a saturated, bright hue (HSV, s 0.55..0.9,
// v 0.7..0.95). kNoInstance (and kPlyNoInstance) give kNoLabelColor.
Rgb instanceColor(std::int32_t uid);
// A pale version (blended 75 % towards light grey 215), used for static structure (walls, floor...).
Rgb paleColor(Rgb c);

// Input colours, or kDefaultPointColor everywhere when the cloud has none.
std::vector<Rgb> rgbColors(const PointCloud& cloud);
// instanceColor(instance_id) per point (kNoLabelColor without instances). When `static_classes` is given
// and the cloud has classes, points of those classes get the pale variant so furniture stands out.
std::vector<Rgb> instanceColors(const PointCloud& cloud, const StaticClassSet* static_classes = nullptr);
// Legend colour of each point's class (kNoLabelColor for class 0 or without classes; unknown ids by hash).
std::vector<Rgb> semanticColors(const PointCloud& cloud, const ClassTable& classes);

// Per-point error against ground truth (index aligned, same point count).
enum class ErrorKind : std::uint8_t {
  kIgnored,        // GT has neither a class nor an instance
  kCorrect,        // same class and same instance id
  kWrongInstance,  // right class, another instance id (instance ids are model uids, stable across steps)
  kWrongClass,     // class differs (instance may be right or wrong)
  kMissed,         // GT labelled, prediction has no instance and no class
};
struct ErrorCounts {
  std::size_t ignored = 0, correct = 0, wrong_instance = 0, wrong_class = 0, missed = 0;
  // correct / (all but ignored), 0 when nothing is labelled.
  double accuracy() const;
};
// Throws InvalidArgument when sizes differ or either cloud lacks both classes and instances.
std::vector<ErrorKind> errorKinds(const PointCloud& prediction, const PointCloud& ground_truth);
ErrorCounts countErrors(std::span<const ErrorKind> kinds);
Rgb errorColor(ErrorKind kind);
std::vector<Rgb> errorColors(std::span<const ErrorKind> kinds);

// What happened to each uid between two arrangements of a TemporalModel.
enum class ChangeKind : std::uint8_t { kUnchanged, kMoved, kNew, kRemoved };
struct ChangeParams {
  // "Moved": the step records' own tolerance (engine/core/motion.h), so the picture shows what they report.
  MotionTolerance moved;
};
// Per uid of `current` or `previous`: kNew (only in current), kRemoved (only in previous), kMoved or
// kUnchanged. `previous` == nullptr (the first step): every uid of current is kUnchanged.
std::map<std::int32_t, ChangeKind> changesBetween(const Arrangement* previous, const Arrangement& current,
                                                  const ChangeParams& params = {});
Rgb changeColor(ChangeKind kind);
Rgb movedGhostColor();  // a moved object's old place: the moved colour faded towards white
// Per point: the change of the point's instance uid (kNoLabelColor when the uid is not in `changes`).
std::vector<Rgb> changeColors(const PointCloud& cloud, const std::map<std::int32_t, ChangeKind>& changes);

std::string_view errorKindName(ErrorKind kind);
std::string_view changeKindName(ChangeKind kind);

// One legend line: a colour swatch and its label.
struct LegendEntry {
  Rgb color{0, 0, 0};
  std::string label;
  bool operator==(const LegendEntry&) const = default;
};
std::vector<LegendEntry> errorLegend();    // correct, wrong instance, wrong class, missed, no GT
std::vector<LegendEntry> changesLegend();  // unchanged, moved, moved: old place, new, removed
// The classes present in `cloud`, most points first (ties by id), at most `max_entries`.
std::vector<LegendEntry> semanticLegend(const PointCloud& cloud, const ClassTable& classes, std::size_t max_entries = 12);

}  // namespace rescan::render
