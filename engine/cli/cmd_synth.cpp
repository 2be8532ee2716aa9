// rescan synth --preset tiny|paper|large [--seed N] [--scenes N] --out <dir>: the synthetic rescan benchmark.
#include <cstdio>
#include <iostream>
#include <memory>

#include "engine/cli/commands.h"
#include "engine/synth/dataset_writer.h"

namespace rescan::cli {
namespace {

struct SynthOptions {
  std::string preset = "tiny", out;
  std::uint64_t seed = 1;
  int scenes = 0;
};

void runSynth(const SynthOptions& o) {
  synth::DatasetParams p;
  p.out = o.out;
  p.preset = synth::parsePreset(o.preset);
  p.seed = o.seed;
  p.scenes = o.scenes;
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
  cmd->add_option("--preset", o->preset, "tiny (1 scene, seconds), paper (13 scenes, 45 scans), large (big rooms, 40+ objects)")
      ->check(CLI::IsMember({"tiny", "paper", "large"}))
      ->capture_default_str();
  cmd->add_option("--seed", o->seed, "Random seed: same seed, same bytes")->capture_default_str();
  cmd->add_option("--scenes", o->scenes, "Number of scenes (default: the preset's)")->check(CLI::Range(1, 1000));
  cmd->add_option("--out", o->out, "Dataset folder to write")->required();
  cmd->callback([o] { runSynth(*o); });
}

}  // namespace rescan::cli
