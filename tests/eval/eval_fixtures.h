#pragma once
// Small on-disk datasets for the evaluation tests: labelled clouds built in code and written in the
// Rescan dataset layout (README, "Formats").
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#include "engine/core/fs.h"
#include "engine/core/point_cloud.h"
#include "engine/io/ply.h"

namespace rescan::eval::testing {

// One labelled part of a cloud: `n` points with GT class/instance.
struct Part {
  std::size_t n;
  std::int32_t class_id;
  std::int32_t instance;
};

// Points on a line along x (1 cm apart, each part starting 1 m after the previous one's start, at
// height `y`), with the parts' labels. Distinct positions, so PLY round trips keep the order testable.
inline PointCloud lineCloud(const std::vector<Part>& parts, float y = 0.f) {
  PointCloud c;
  float x0 = 0.f;
  for (const Part& p : parts) {
    for (std::size_t i = 0; i < p.n; ++i) {
      c.positions.emplace_back(x0 + 0.01f * static_cast<float>(i), y, 0.f);
      c.class_id.push_back(p.class_id);
      c.instance_id.push_back(p.instance);
    }
    x0 += 10.f;
  }
  return c;
}

// The same positions as `gt` with other labels.
inline PointCloud relabelled(const PointCloud& gt, const std::vector<std::int32_t>& cls,
                             const std::vector<std::int32_t>& inst) {
  PointCloud c;
  c.positions = gt.positions;
  c.class_id = cls;
  c.instance_id = inst;
  return c;
}

struct SceneSpec {
  std::string name;
  std::vector<PointCloud> steps;            // GT of k = 0..K-1
  std::map<int, std::string> equivalences;  // k -> text of gt_segmentation/<scene>_<k>.txt
  std::optional<std::string> truth;         // text of truth.json
};

inline void writeDataset(const std::filesystem::path& root, const std::vector<SceneSpec>& scenes) {
  std::string list;
  for (const auto& s : scenes) {
    list += s.name + "\n";
    const auto dir = root / s.name / "gt_segmentation";
    std::filesystem::create_directories(dir);
    for (std::size_t k = 0; k < s.steps.size(); ++k)
      io::writePly((dir / (s.name + "_" + std::to_string(k) + ".ply")).string(), s.steps[k]);
    for (const auto& [k, text] : s.equivalences)
      fs::writeFileAtomic(dir / (s.name + "_" + std::to_string(k) + ".txt"), text);
    if (s.truth) fs::writeFileAtomic(root / s.name / "truth.json", *s.truth);
  }
  fs::writeFileAtomic(root / "scene_list.txt", list);
}

// A truth.json with the given changed_since_0 per step (k = 0 .. size-1).
inline std::string truthJson(const std::string& scene, const std::vector<std::vector<std::int32_t>>& changed) {
  std::string s = "{\"format\": \"rescan-truth\", \"version\": 1, \"scene\": \"" + scene + "\", \"steps\": [";
  for (std::size_t k = 0; k < changed.size(); ++k) {
    s += (k ? ", " : "") + std::string("{\"k\": ") + std::to_string(k) +
         ", \"objects\": [], \"changes\": [], \"changed_since_0\": [";
    for (std::size_t i = 0; i < changed[k].size(); ++i) s += (i ? ", " : "") + std::to_string(changed[k][i]);
    s += "]}";
  }
  return s + "]}";
}

}  // namespace rescan::eval::testing
