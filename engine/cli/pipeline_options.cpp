// Pipeline options shared by the commands that run inductive steps (see pipeline_options.h).
#include "engine/cli/pipeline_options.h"

#include <cmath>
#include <cstdio>

#include "engine/cli/commands.h"
#include "engine/gpu/context.h"

namespace rescan::cli {

std::optional<arrange::Weights> parseWeights(const std::string& text) {
  if (text == "pipeline") return pipeline::StepParams{}.arrange.weights;
  if (text == "paper") return arrange::Weights::paper();
  if (text == "reference") return arrange::Weights::referenceAnnealing();
  arrange::Weights w;
  char tail = 0;
  if (std::sscanf(text.c_str(), "%lf,%lf,%lf,%lf%c", &w.coverage, &w.geometry, &w.intersection, &w.hysteresis, &tail) != 4)
    return std::nullopt;
  for (const double v : {w.coverage, w.geometry, w.intersection, w.hysteresis})
    if (!std::isfinite(v) || v < 0.0) return std::nullopt;
  if (w.coverage + w.geometry + w.intersection + w.hysteresis <= 0.0) return std::nullopt;
  return w;
}

void addPipelineOptions(CLI::App* cmd, PipelineOptions& o) {
  cmd->add_option("--seed", o.seed, "Seed of every randomised stage (annealing, sampling)")->capture_default_str();
  cmd->add_option("--iterations", o.iterations, "Simulated-annealing iterations per step (0 = greedy only)")
      ->check(CLI::Range(0, 10'000'000))
      ->capture_default_str();
  cmd->add_option("--weights", o.weights,
                  "Arrangement weights (coverage, geometry, intersection, hysteresis): pipeline (its default, now the "
                  "paper's), paper {2.0,0.3,1.0,1.8}, reference {1.8,0.5,1.0,3.0}, or four numbers C,G,I,H (each >= 0)")
      ->check([](const std::string& v) {
        return parseWeights(v) ? std::string() : "expected pipeline, paper, reference or C,G,I,H";
      })
      ->capture_default_str();
  cmd->add_option("--yaw-steps", o.yaw_steps, "Yaw samples over 360 degrees in the pose search")
      ->check(CLI::Range(1, 360))
      ->capture_default_str();
  cmd->add_option("--hysteresis-absent", o.absent,
                  "Hysteresis score of an object the new arrangement leaves out (negative: not counted, as the paper)");
  cmd->add_flag("--no-register", o.no_register,
                "Take every scan as already in the model's frame (the first scan's: Y up, metres): no registration");
  cmd->add_option("--frame", o.frame,
                  "Frame of the segmented scans written: scan (each scan's own coordinates, as given) or model (moved "
                  "into the model's frame by the registration)")
      ->check(CLI::IsMember({"scan", "model"}))
      ->capture_default_str();
  cmd->add_option("--ply-names", o.ply_names,
                  "Label property names of the segmented scans written: engine (class_idx, instance_idx) or input "
                  "(the scan file's own: label / NYU40, objectId / instance, with objectId 0 as no instance)")
      ->check(CLI::IsMember({"engine", "input"}))
      ->capture_default_str();
  cmd->add_flag("--oracle-static", o.oracle_static,
                "ORACLE, for comparison only: take the static-structure mask from the scan's ground-truth labels");
  cmd->add_flag("--no-smooth", o.no_smooth, "Skip the graph-cut smoothing of transferred labels");
  cmd->add_flag("--no-fusion", o.no_fusion, "Keep object geometry as it is (no fusion, no new objects)");
  cmd->add_flag("--no-keep-unmoved", o.no_keep,
                "Re-derive every label from the model (unmoved objects too), as the reference does");
  cmd->add_flag("--no-coverage", o.no_coverage, "Ablation: drop the coverage term");
  cmd->add_flag("--no-geometry", o.no_geometry, "Ablation: drop the geometry term");
  cmd->add_flag("--no-intersection", o.no_intersection, "Ablation: drop the intersection term (and the passes' checks that a place is free)");
  cmd->add_flag("--no-hysteresis", o.no_hysteresis, "Ablation: drop the hysteresis term (and the stay pass and the least-motion matching of lookalikes)");
}

void addPictureOptions(CLI::App* cmd, PictureOptions& o) {
  cmd->add_flag("--no-pictures", o.none, "Do not render the pictures of each step (needs no Vulkan device then)");
  cmd->add_option(
      "--picture-size",
      [&o](const CLI::results_t& v) {
        int w = 0, h = 0;
        char tail = 0;
        if (std::sscanf(v[0].c_str(), "%dx%d%c", &w, &h, &tail) != 2 || w < 16 || h < 16 || w > 8192 || h > 8192)
          return false;
        o.width = w;
        o.height = h;
        return true;
      },
      "Pixels per picture, WIDTHxHEIGHT, 16 to 8192 each (default 800x600)");
}

void addClassesOption(CLI::App* cmd, std::string& path) {
  cmd->add_option("--classes", path,
                  "Class table naming the classes (lines `class <name> <id>`); default: the dataset's nyu40_classes.txt, else NYU40");
}

ClassTable classesOption(const std::string& path, const ClassTable& fallback) {
  return path.empty() ? fallback : ClassTable::load(path);
}

pipeline::StepParams stepParams(const PipelineOptions& o) {
  pipeline::StepParams p;
  p.arrange.seed = o.seed;
  p.propose.seed = o.seed;
  p.statics.seed = o.seed;
  p.arrange.iterations = o.iterations;
  p.arrange.weights = *parseWeights(o.weights);
  p.arrange.enabled.coverage = !o.no_coverage;
  p.arrange.enabled.geometry = !o.no_geometry;
  p.arrange.enabled.intersection = !o.no_intersection;
  p.arrange.enabled.hysteresis = !o.no_hysteresis;
  p.propose.yaw_steps = o.yaw_steps;
  p.registration.enabled = !o.no_register;
  if (o.absent > -1.5) p.arrange.hysteresis.absent = o.absent;
  p.statics.oracle_from_labels = o.oracle_static;
  p.smooth_enabled = !o.no_smooth;
  p.update_enabled = !o.no_fusion;
  p.keep_unmoved_labels = !o.no_keep;
  return p;
}

pipeline::OutputFrame outputFrame(const PipelineOptions& o) {
  return o.frame == "model" ? pipeline::OutputFrame::kModel : pipeline::OutputFrame::kScan;
}

bool inputLabelNames(const PipelineOptions& o) { return o.ply_names == "input"; }

std::string optionsText(const PipelineOptions& o) {
  char absent[32] = "default";
  if (o.absent > -1.5) std::snprintf(absent, sizeof absent, "%.6g", o.absent);
  auto flag = [](bool on) { return on ? "1" : "0"; };
  return "seed=" + std::to_string(o.seed) + " iterations=" + std::to_string(o.iterations) + " weights=" + o.weights +
         " yaw-steps=" + std::to_string(o.yaw_steps) + " hysteresis-absent=" + absent +
         " oracle-static=" + flag(o.oracle_static) + " smooth=" + flag(!o.no_smooth) + " fusion=" + flag(!o.no_fusion) +
         " keep-unmoved=" + flag(!o.no_keep) + " coverage=" + flag(!o.no_coverage) + " geometry=" + flag(!o.no_geometry) +
         " intersection=" + flag(!o.no_intersection) + " hysteresis=" + flag(!o.no_hysteresis) +
         // Only where they differ from the defaults, so runs from before these options still resume.
         (o.no_register ? " register=0" : "") + (o.frame != "scan" ? " frame=" + o.frame : "") +
         (o.ply_names != "engine" ? " ply-names=" + o.ply_names : "");
}

pipeline::SceneRunParams sceneRunParams(const PipelineOptions& o, const ScanOptions& input, bool resume,
                                        const PictureOptions* pictures) {
  pipeline::SceneRunParams p;
  p.step = stepParams(o);
  p.frame = input.frame();
  p.output_frame = outputFrame(o);
  p.input_label_names = inputLabelNames(o);
  p.resume = resume;
  p.options = optionsText(o) + input.optionsText();
  p.pictures = pictures && !pictures->none;
  if (pictures) {
    p.picture_width = pictures->width;
    p.picture_height = pictures->height;
  }
  return p;
}

std::unique_ptr<gpu::Context> openDevice() {
  return gpu::openContext(gpu::parseDeviceKind(globalOptions().device));
}

std::string deviceLabel(const gpu::Context* ctx) { return ctx ? ctx->deviceName() : std::string("cpu"); }

}  // namespace rescan::cli
