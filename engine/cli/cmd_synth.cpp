// rescan synth --preset tiny|paper|large|cluttered|cluttered-long [--seed N] [--scenes N] [--steps N]
// [--spacing M] [--still] --out <dir>: the synthetic rescan benchmark.
#include <cstdio>
#include <iostream>
#include <memory>

#include "engine/cli/commands.h"
#include "engine/synth/dataset_writer.h"

namespace rescan::cli {
namespace {

struct SynthOptions {
  std::string preset = "tiny", out, layout = "rescan";
  std::uint64_t seed = 1;
  int scenes = 0;
  int steps = 0;
  float spacing = 0.f;
  bool still = false;
};

void runSynth(const SynthOptions& o) {
  synth::DatasetParams p;
  p.out = o.out;
  p.preset = synth::parsePreset(o.preset);
  p.seed = o.seed;
  p.scenes = o.scenes;
  p.steps = o.steps;
  p.spacing = o.spacing;
  p.still = o.still;
  p.layout = synth::parseLayout(o.layout);
  // progress for the larger presets on stderr (results go to stdout)
  if (p.preset != synth::Preset::kTiny && !globalOptions().quiet)
    p.progress = [](const std::string& line) { std::fprintf(stderr, "%s\n", line.c_str()); };
  const synth::DatasetSummary s = synth::writeDataset(p);
  std::printf("dataset     %s (preset %s, seed %llu)\n", s.root.string().c_str(), o.preset.c_str(), static_cast<unsigned long long>(o.seed));
  std::printf("scenes      %zu\n", s.scenes.size());
  std::printf("scans       %zu\n", s.scans);
  std::printf("points      %zu (%.0f per scan)\n", s.points, s.scans ? static_cast<double>(s.points) / static_cast<double>(s.scans) : 0.0);
  std::printf("objects     %zu\n", s.objects);
  std::printf("changes     %zu\n", s.changes);
  std::printf("time        %.2f s\n", s.seconds);
  for (const auto& sc : s.scenes) {
    std::printf("  %-20s %d steps, %3zu objects, %3zu changes, points:", sc.name.c_str(), sc.steps, sc.objects, sc.changes);
    for (std::size_t n : sc.points) std::printf(" %zu", n);
    std::printf("\n");
  }
}

}  // namespace

void addSynthCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("synth", "Write a synthetic rescan benchmark (rooms scanned again and again while furniture moves)");
  auto o = std::make_shared<SynthOptions>();
  cmd->add_option("--preset", o->preset,
                  "tiny (1 scene, seconds), paper (13 scenes, 45 scans), large (big rooms, 40+ objects), cluttered (8 rooms "
                  "like real annotated rescans: 40-65 objects, props, unannotated clutter, 2.5 cm, 4 steps), "
                  "cluttered-long (3 of those rooms, 10 steps each)")
      ->check(CLI::IsMember({"tiny", "paper", "large", "cluttered", "cluttered-long"}))
      ->capture_default_str();
  cmd->add_option("--seed", o->seed, "Random seed: same seed, same bytes")->capture_default_str();
  cmd->add_option("--scenes", o->scenes, "Number of scenes (default: the preset's)")->check(CLI::Range(1, 1000));
  cmd->add_option("--steps", o->steps, "Steps of every scene, 2..12 (default: the preset's)")->check(CLI::Range(2, 12));
  cmd->add_option("--spacing", o->spacing,
                  "Point spacing of the scans in metres (default: the preset's: tiny 0.02, paper and large 0.01, cluttered "
                  "0.025)")
      ->check(CLI::Range(0.002f, 0.2f));
  cmd->add_flag("--still", o->still,
               "Nothing moves, appears or disappears: the same room scanned again at every step (the scans vary as "
               "always), to show false changes");
  cmd->add_option("--as", o->layout,
                  "Files to write: rescan (the Rescan dataset layout with truth.json), or a user's own captures as "
                  "they come: scannet (scene<ssss>_<kk>/scene<ssss>_<kk>_vh_clean_2.labels.ply, label + objectId) or "
                  "3rscan (<scene>/scan_<k>/labels.instances.annotated.v2.ply, NYU40 + objectId); these two Z-up, "
                  "without normals, every later scan turned and shifted as a new capture is")
      ->check(CLI::IsMember({"rescan", "scannet", "3rscan"}))
      ->capture_default_str();
  cmd->add_option("--out", o->out, "Dataset folder to write")->required();
  cmd->callback([o] { runSynth(*o); });
}

}  // namespace rescan::cli
