#pragma once
// The Rescan dataset layout (README, "Formats"):
//   <root>/scene_list.txt               one scene folder name per line (blank lines and '#' comments ignored)
//   <root>/nyu40_classes.txt            optional; lines `class <name> <id>` (default: NYU40)
//   <root>/<scene>/gt_segmentation/<scene>_<k>.ply   k = 0..K-1, ordered numerically
//   <root>/<scene>/gt_segmentation/<scene>_<k>.txt   optional equivalences: `base | eq1 eq2 ...`
//   <root>/<scene>/truth.json           optional synthetic ground truth (see engine/synth)
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "engine/core/class_table.h"

namespace rescan::store {

// Interchangeable instances of one step: for each base instance id, the ids it may be swapped with.
// Raw instance ids as in the PLY files (instance_idx, 0-based).
struct Equivalences {
  std::map<std::int32_t, std::vector<std::int32_t>> groups;  // base -> eq ids (base not repeated)
  bool empty() const { return groups.empty(); }
};

// Parses an equivalence file's text. Throws IoError naming `path` and the line for a malformed line
// (no '|', a non-integer, a negative id, a base listed twice).
Equivalences parseEquivalences(const std::string& text, const std::string& path);
Equivalences loadEquivalences(const std::filesystem::path& path);

struct Step {
  int k = 0;
  std::filesystem::path ply;                           // gt_segmentation/<scene>_<k>.ply
  std::optional<std::filesystem::path> equivalences;   // gt_segmentation/<scene>_<k>.txt when present
};

struct Scene {
  std::string name;
  std::filesystem::path dir;            // <root>/<scene>
  std::vector<Step> steps;              // k = 0, 1, ..., K-1
  std::optional<std::filesystem::path> truth;  // <scene>/truth.json when present
  std::string problem;                  // why the scene cannot be run (SceneProblems::kRecord); empty: fine
};

// What openDataset does with a problem of one listed scene (its folder, gt_segmentation or step files):
// throw (kThrow), or record it in Scene::problem and go on with the other scenes (kRecord: a batch fails
// that scene alone). Problems of the dataset itself (scene_list.txt, nyu40_classes.txt) always throw.
enum class SceneProblems { kThrow, kRecord };

struct Dataset {
  std::filesystem::path root;
  ClassTable classes;
  std::vector<Scene> scenes;            // in scene_list.txt order
  const Scene* find(const std::string& name) const;
};

// Reads the layout (not the PLY files). Throws IoError naming the file or folder for: no
// scene_list.txt, an empty list, a listed scene folder or gt_segmentation folder that is missing,
// a scene without step files, a gap in k (e.g. steps 0, 1, 3), the same k twice (`_01` and `_1`), a k
// too large for an int, a duplicate scene name, or a malformed nyu40_classes.txt. Files that do not
// match `<scene>_<digits>.ply` (e.g. `<scene>_0_vh_clean.ply`) are ignored.
Dataset openDataset(const std::filesystem::path& root, SceneProblems problems = SceneProblems::kThrow);

}  // namespace rescan::store
