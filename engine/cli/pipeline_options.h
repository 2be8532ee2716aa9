#pragma once
// Options of the inductive pipeline shared by `rescan step`, `run`, `batch` and `demo`, and their mapping
// onto pipeline::StepParams. Defaults are the pipeline's; each flag names what it switches.
#include <CLI/CLI.hpp>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "engine/cli/scan_input.h"
#include "engine/core/class_table.h"
#include "engine/pipeline/scene_run.h"
#include "engine/pipeline/step.h"

namespace rescan::gpu {
class Context;
}

namespace rescan::cli {

struct PipelineOptions {
  std::uint64_t seed = 1;
  int iterations = 25000;
  std::string weights = "pipeline";  // pipeline | paper | reference | C,G,I,H
  bool oracle_static = false;     // ORACLE static mask from the scan's GT labels (comparison only)
  bool no_smooth = false, no_fusion = false, no_keep = false;
  bool no_coverage = false, no_geometry = false, no_intersection = false, no_hysteresis = false;
  int yaw_steps = 10;
  bool no_register = false;       // scans already in the model's frame: no registration
  std::string frame = "scan";     // frame of the segmented scans written: scan (as given) | model
  double absent = -2.0;           // hysteresis score of a disappeared object (< -1.5: the pipeline default)
  std::string ply_names = "engine";  // label property names of the segmented scans: engine | input
};

void addPipelineOptions(CLI::App* cmd, PipelineOptions& o);
// "pipeline" (StepParams' default), "paper", "reference" or "C,G,I,H" (finite, >= 0, not all zero) -> the
// weights; nullopt otherwise.
std::optional<arrange::Weights> parseWeights(const std::string& text);

// Pictures of each step (render/step_pictures.h), shared by step, run and batch: --no-pictures, --picture-size.
struct PictureOptions {
  bool none = false;
  int width = 800, height = 600;  // pixels per picture
};
void addPictureOptions(CLI::App* cmd, PictureOptions& o);
// --classes <file>, shared by run, track, batch and ablate: a class table (lines `class <name> <id>`) naming the
// classes in the model, the step records and the reports instead of the dataset's nyu40_classes.txt (or NYU40).
// Names only: which classes are static goes by id, so the results do not depend on it.
void addClassesOption(CLI::App* cmd, std::string& path);
// The table `path` names, or `fallback` when it is empty. Throws IoError naming the file.
ClassTable classesOption(const std::string& path, const ClassTable& fallback);
pipeline::StepParams stepParams(const PipelineOptions& o);
pipeline::OutputFrame outputFrame(const PipelineOptions& o);  // --frame
bool inputLabelNames(const PipelineOptions& o);               // --ply-names input
// Every option as "name=value" words (recorded in step records; a resumed run must match it).
std::string optionsText(const PipelineOptions& o);
// What `run`, `batch` and `ablate` give runScene: the step parameters, the scans' frame, the options text
// (pipeline and frame), resume, and the pictures (nullptr: none).
pipeline::SceneRunParams sceneRunParams(const PipelineOptions& o, const ScanOptions& input, bool resume,
                                        const PictureOptions* pictures);

// The Vulkan context the global --device option asks for (nullptr: CPU kernels), and its name for logs.
std::unique_ptr<gpu::Context> openDevice();
std::string deviceLabel(const gpu::Context* ctx);

}  // namespace rescan::cli
