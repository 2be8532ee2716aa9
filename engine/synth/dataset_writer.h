#pragma once
// Presets and the on-disk benchmark: the Rescan dataset layout (engine/store/dataset.h, README "Formats")
// plus <scene>/truth.json (docs/truth_format.md). Every file is written atomically.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "engine/synth/scanner.h"

namespace rescan::synth {

enum class Preset {
  kTiny,   // 1 scene, 3 steps, ~4 x 4 m room, 320x240 camera, 2 cm spacing: seconds (tests, demo)
  kPaper,  // 13 scenes, 45 scans (3 to 5 steps), rooms and object counts like the paper's, 640x480, 1 cm
  kLarge,  // 2 scenes of 8-10 m rooms with 40+ objects, 4 steps each, 640x480, 1 cm
  // Rooms like real annotated rescans (docs/truth_format.md "Cluttered presets"): 40-65 objects in 20+
  // classes, props on every support, 5 % unannotated clutter, 2.5 cm spacing, partial noisy rescans.
  kCluttered,      // 8 scenes, 4 steps each
  kClutteredLong,  // the same rooms, one 10-step sequence each (its first 4 steps are kCluttered's)
};
// "tiny" | "paper" | "large" | "cluttered" | "cluttered-long"; InvalidArgument otherwise
Preset parsePreset(const std::string& name);
const char* presetName(Preset preset);

int presetSceneCount(Preset preset);
// Steps of scene `index` (the paper preset cycles 3,4,3,5,3,3,4,3,5,3,3,3,3: 45 scans over 13 scenes).
int presetSteps(Preset preset, int index);
// Scene parameters of scene `index` (room kinds vary with the index: bedroom, living room, office, ...).
SceneParams presetSceneParams(Preset preset, int index);
ScanParams presetScanParams(Preset preset);
// The preset's scan parameters with `spacing` (metres, > 0) instead of its own; for a finer spacing than
// the preset's the fusion voxel shrinks to at most 0.7 x spacing, so the fused cloud stays denser. The
// point budget of the scan variation (points_min, points_max) scales with the density, (preset spacing /
// spacing) squared, so that the same room at another spacing is walked and cut the same way.
ScanParams scanParamsWithSpacing(Preset preset, float spacing);

// How the scans are laid out on disk. kRescan: the Rescan dataset's layout with truth.json (README
// "Formats"). The others write the same scans as a user's own captures would come (README "Your own
// scans"): Z-up, no normals or radii, every later scan turned about the vertical and shifted as a new
// capture starts wherever the scanner did, labels under the dataset's own property names, no truth.json.
//   kScanNet: <out>/scene<ssss>_<kk>/scene<ssss>_<kk>_vh_clean_2.labels.ply, class `label` (NYU40 ids, as
//             ScanNet's labels.ply), instance `objectId` (0 = none; ScanNet keeps instances in its
//             aggregation files, here they ride on the vertices).
//   k3RScan:  <out>/<scene>/scan_<k>/labels.instances.annotated.v2.ply, class `NYU40`, instance `objectId`.
enum class FileLayout { kRescan, kScanNet, k3RScan };
// "rescan" | "scannet" | "3rscan"; InvalidArgument otherwise
FileLayout parseLayout(const std::string& name);
// The capture of scan k >= 1 of scene `scene` (its index) in an own-scan layout: scan frame -> written frame
// (before the Z-up write), a yaw in [-180, 180) degrees about +Y and a shift of up to 1 m along x and z;
// the identity for k = 0. From the dataset's seed.
Pose captureOffset(std::uint64_t dataset_seed, int scene, int k);

struct DatasetParams {
  std::filesystem::path out;   // dataset root (created; existing files of the same names are replaced)
  Preset preset = Preset::kTiny;
  std::uint64_t seed = 1;      // everything derives from it: same seed, same bytes, on any thread count
  int scenes = 0;              // 0: the preset's count
  int steps = 0;               // steps of every scene, 2..12; 0: the preset's
  float spacing = 0.f;         // Poisson-disk spacing of the scans, metres, 0.002..0.2; 0: the preset's
                               // (tiny 2 cm, paper and large 1 cm, cluttered 2.5 cm)
  bool still = false;          // nothing moves, appears or disappears: every step is the same room scanned
                               // again (the scans' paths and coverage vary as always), to show false changes
  FileLayout layout = FileLayout::kRescan;  // the files written (above)
  // Called after each written scan with a one-line message (the CLI prints it to stderr). Optional.
  std::function<void(const std::string&)> progress;
};

struct SceneSummary {
  std::string name;
  int steps = 0;
  std::size_t objects = 0;            // distinct instances over all steps
  std::size_t changes = 0;            // change records over all steps
  std::vector<std::size_t> points;    // per step
};

struct DatasetSummary {
  std::filesystem::path root;
  std::vector<SceneSummary> scenes;
  std::size_t scans = 0, points = 0, objects = 0, changes = 0;
  double seconds = 0.0;               // wall time
};

// Generates, scans and writes every scene; scene_list.txt is written last, so a dataset interrupted
// half-way is not listed as complete. Throws IoError naming the path on write failures.
DatasetSummary writeDataset(const DatasetParams& params);

// Scene name of scene `index`: "synth_<preset>_<index, 3 digits>".
std::string sceneName(Preset preset, int index);
// The equivalence file of step k: lines `base | eq1 eq2 ...` for instances with identical partners.
std::string equivalenceText(const SyntheticScene& scene, int k);
// truth.json (docs/truth_format.md); `points` per step (may be empty), `dataset_seed` and `preset` as given.
std::string truthJson(const SyntheticScene& scene, const std::string& preset, std::uint64_t dataset_seed,
                      const std::vector<std::size_t>& points);
// nyu40_classes.txt: `class <name> <id>` for every NYU40 entry.
std::string classListText();

}  // namespace rescan::synth
