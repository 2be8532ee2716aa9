// How hard the synthetic rooms are, beside real annotated rescans: for one seed, every scan of the first
// scenes of a cluttered preset (cluttered or cluttered-long) and of the paper preset is generated in
// memory and measured (points a scan,
// median point spacing, annotated objects, classes, share of objects under 300 points, median points an
// object, unannotated share; engine/synth/scan_stats.h). Prints one table: the real-room range (the
// ScanNet rescans the cluttered preset is modelled on), then the range (min-max over scans) of each preset.
//   bench_room_stats [--preset cluttered|cluttered-long] [--seed N] [--scenes N] [--paper-scenes N] [--steps N]
// (--scenes defaults to the preset's count; --paper-scenes 0 leaves the paper column out). Every scan's
// statistics also go to stderr, one line each.
// Not a timing benchmark: a plain program beside the others (it defines its own main).
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "engine/synth/dataset_writer.h"
#include "engine/synth/scan_stats.h"

namespace {

using namespace rescan;

struct Range {
  double lo = 1e300, hi = -1e300;
  void add(double v) { lo = std::min(lo, v), hi = std::max(hi, v); }
};

struct PresetStats {
  Range points, spacing_cm, objects, classes, small_pct, median_object, unannotated_pct;
  std::size_t scans = 0;
};

PresetStats measure(synth::Preset preset, std::uint64_t seed, int scenes, int steps) {
  PresetStats out;
  const synth::ScanParams scan = synth::presetScanParams(preset);
  for (int s = 0; s < scenes; ++s) {
    const std::uint64_t scene_seed = hashIndex(seed, static_cast<std::uint64_t>(s));  // as writeDataset
    synth::SceneParams sp = synth::presetSceneParams(preset, s);
    if (steps > 0) sp.steps = steps;
    const synth::SyntheticScene scene = synth::generateScene(sp, scene_seed, synth::sceneName(preset, s));
    for (int k = 0; k < static_cast<int>(scene.steps.size()); ++k) {
      const synth::ScanResult r = synth::scanScene(scene, k, scan, scene_seed);
      synth::ScanStatsParams p;
      p.spacing_stride = r.cloud.size() > 200000 ? 4 : 1;
      const synth::ScanStats st = synth::scanStatistics(r.cloud, p);
      out.points.add(static_cast<double>(st.points));
      out.spacing_cm.add(100.0 * st.median_spacing);
      out.objects.add(static_cast<double>(st.objects));
      out.classes.add(static_cast<double>(st.classes));
      out.small_pct.add(100.0 * st.small_object_share);
      out.median_object.add(st.median_object_points);
      out.unannotated_pct.add(100.0 * st.unannotated_share);
      ++out.scans;
      std::fprintf(stderr,
                   "bench_room_stats: %s step %d: %zu points, spacing %.2f cm, %zu objects, %zu classes, %.0f %% under 300 points, "
                   "median %.0f points an object, %.1f %% unannotated (room %.2f x %.2f x %.2f m)\n",
                   scene.name.c_str(), k, st.points, 100.0 * st.median_spacing, st.objects, st.classes, 100.0 * st.small_object_share,
                   st.median_object_points, 100.0 * st.unannotated_share, scene.room.width, scene.room.depth, scene.room.height);
    }
  }
  return out;
}

std::string cell(const Range& r, const char* f) {
  if (r.lo > r.hi) return "-";  // no scans
  char a[32], b[32];
  std::snprintf(a, sizeof a, f, r.lo);
  std::snprintf(b, sizeof b, f, r.hi);
  return std::string(a) + "-" + b;
}

}  // namespace

int main(int argc, char** argv) {
  std::uint64_t seed = 1;
  int scenes = 0, paper_scenes = 2, steps = 0;
  std::string preset_name = "cluttered";
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--seed") seed = std::strtoull(argv[i + 1], nullptr, 10);
    else if (a == "--scenes") scenes = std::atoi(argv[i + 1]);
    else if (a == "--paper-scenes") paper_scenes = std::atoi(argv[i + 1]);
    else if (a == "--steps") steps = std::atoi(argv[i + 1]);
    else if (a == "--preset") preset_name = argv[i + 1];
    else {
      std::fprintf(stderr, "bench_room_stats: unknown option '%s' (--preset, --seed, --scenes, --paper-scenes, --steps)\n", a.c_str());
      return 2;
    }
  }
  if (preset_name != "cluttered" && preset_name != "cluttered-long") {
    std::fprintf(stderr, "bench_room_stats: --preset must be cluttered or cluttered-long, not '%s'\n", preset_name.c_str());
    return 2;
  }
  const synth::Preset preset = synth::parsePreset(preset_name);
  if (scenes <= 0) scenes = synth::presetSceneCount(preset);
  const PresetStats c = measure(preset, seed, scenes, steps);
  const PresetStats p = measure(synth::Preset::kPaper, seed, paper_scenes, 0);
  std::printf("Room statistics, seed %llu (min-max over scans; %s: %zu scans of %d scenes, paper: %zu scans of %d scenes)\n\n",
              static_cast<unsigned long long>(seed), preset_name.c_str(), c.scans, scenes, p.scans, paper_scenes);
  std::printf("| %-36s | %-16s | %-16s | %-16s |\n", "statistic", "real rooms", preset_name.c_str(), "paper");
  std::printf("| %-36s | %-16s | %-16s | %-16s |\n", "---", "---", "---", "---");
  auto row = [](const char* name, const char* real, const std::string& a, const std::string& b) {
    std::printf("| %-36s | %-16s | %-16s | %-16s |\n", name, real, a.c_str(), b.c_str());
  };
  row("points a scan", "65-106 k", cell(c.points, "%.0f"), cell(p.points, "%.0f"));
  row("median point spacing, cm", "2.3-2.9", cell(c.spacing_cm, "%.2f"), cell(p.spacing_cm, "%.2f"));
  row("annotated objects (not floor, walls)", "41-62", cell(c.objects, "%.0f"), cell(p.objects, "%.0f"));
  row("classes present", "13-24", cell(c.classes, "%.0f"), cell(p.classes, "%.0f"));
  row("objects under 300 points, %", "15-40", cell(c.small_pct, "%.0f"), cell(p.small_pct, "%.0f"));
  row("median points an object", "380-940", cell(c.median_object, "%.0f"), cell(p.median_object, "%.0f"));
  row("unannotated points, %", "4-5", cell(c.unannotated_pct, "%.1f"), cell(p.unannotated_pct, "%.1f"));
  return 0;
}
