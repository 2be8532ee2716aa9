#pragma once
// Running the inductive pipeline over one scene of a dataset: the model from step 0's ground
// truth, then every later step in order, each step's outputs written atomically so an interrupted run can
// be resumed and gives the same files as an uninterrupted one.
//
// Layout under <out>/<scene>/:
//   predictions/<scene>_<k>.ply   segmented scan k (reference PLY layout, points in input order; k = 0 is a
//                                 copy of the given ground truth)
//   steps/<scene>_<k>.json        the step record: stage times, change report, counts (docs/run_format.md)
//   model/                        the model store after the latest finished step (engine/store/model_store.h)
//   pictures/<scene>_step<k>_<name>.png  input, predicted, truth, errors, model, changes (render/step_pictures.h)
//   <scene>_sheet.png             the contact sheet: a row per step, those pictures side by side
// A step k counts as finished when its prediction and record exist and the model store's latest
// arrangement is step k or later. Write order per step: prediction, record, model store (each atomic).
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "engine/io/ply.h"
#include "engine/pipeline/step.h"
#include "engine/store/dataset.h"
#include "engine/store/init_model.h"

namespace rescan::pipeline {

// What registration did in a step (docs/run_format.md, "registration").
struct RegistrationRecord {
  bool enabled = false;             // it ran (false: --no-register, or a record from before registration)
  bool applied = false;             // the scan was moved into the model's frame by `pose`
  Pose pose;                        // scan frame -> model frame (identity when not applied)
  double yaw_deg = 0.0;             // of the found correction about +Y, applied or not
  double tilt_deg = 0.0;            // of the scan's floor against +Y
  Vec3d translation = Vec3d::Zero();  // of the found correction, metres
  double static_score = 0.0;        // the scan's static points explained by the model's structure
  double full_score = 0.0;          // every point against the whole model (only for near ties; else 0)
  std::size_t candidates = 0;       // poses scored (its time is the "register" stage's)
};

struct StepRecord {
  std::string scene;
  int k = 0;
  std::string scan;                    // input file
  std::string device;                  // "cpu" or the Vulkan device name
  double seconds = 0.0;
  std::vector<StageTime> times;
  std::vector<ObjectChange> changes;   // dynamic objects only
  std::size_t points = 0, static_points = 0, labelled_points = 0, kept_points = 0;
  std::size_t objects = 0;             // objects in the model after the step
  double spacing = 0.0;                // the scan's median point spacing, metres
  std::size_t stayed = 0;              // objects the stay pass returned to their previous pose (stay.h)
  std::size_t stayed_unseen = 0;       // ... of them, those kept because the scan did not see their place
  std::size_t found_again = 0;         // lost objects found again in unexplained components (reidentify.h)
  std::size_t moves_refused = 0;       // moves left out for next to no score at the new place (placements.h)
  bool normals_estimated = false;      // the scan had no normals; the step estimated them
  std::optional<Vec3f> colour_gain;    // the scan's per-channel colour gain (colour_gain.h), when estimated
  bool oracle_static_mask = false;
  std::string options;                 // SceneRunParams::options of the run that computed the step
  RegistrationRecord registration;
  std::string frame = "scan";          // the frame the prediction was written in: "scan" or "model"
  // The scan was a mesh (sampled to points for the step) and the prediction holds the mesh's own vertices
  // and faces, each vertex labelled as its nearest segmented point (writePrediction).
  bool mesh_vertices = false;
};

// What a step's prediction is written on besides its segmented points: the label property names to write
// (PipelineOptions --ply-names: the engine's, or the scan file's own) and, for a scan sampled from a
// mesh, that mesh.
struct PredictionTarget {
  io::PlyLabelNames label_names;        // class and instance property names written
  const TriangleMesh* mesh = nullptr;   // the scan's mesh in the engine's frame (the scan's own), or nullptr
};

// The prediction of a step as written: the segmented scan in `frame` (segmentedIn) as a mesh without
// faces, or for a mesh target the mesh's vertices (same order and count) and faces, each vertex with the
// class and instance of its nearest segmented point (ties: the lowest index), moved like the segmented
// scan when `frame` is the model's.
TriangleMesh predictionOf(const StepResult& result, const PointCloud& scan, OutputFrame frame, const TriangleMesh* mesh);
// Writes predictionOf(...) to `path` atomically in the files' frame `file_frame` with the target's label
// names (faces only for a mesh target). The one writer of the predictions of `step`, `run`, `track` and
// `batch`. Throws IoError / InvalidArgument naming `path`.
void writePrediction(const std::filesystem::path& path, const StepResult& result, const PointCloud& scan,
                     OutputFrame frame, const PredictionTarget& target, const io::ScanFrame& file_frame);

// runStep on the distinct points of the scan and of the previous scan (points::collapseDuplicates: piles
// of coincident points would make the neighbourhood graphs degenerate), with the segmented scan expanded
// back to every input point in input order. The same as runStep for a scan without coincident points.
// The point counts of the result (static_points, labelled_points, ...) count distinct points.
StepResult runStepOnDistinctPoints(const StepInput& input, gpu::Context* ctx, const StepParams& params);

// The record of one computed step (scene may be empty for `rescan step`), its prediction written in `frame`.
StepRecord makeStepRecord(const StepResult& result, const std::string& scene, int k, const std::string& scan,
                          std::size_t points, OutputFrame frame = OutputFrame::kScan);

// A prediction read back from a step's output (written in record.frame) in the model's frame: moved by the
// record's registration pose when it was applied and the prediction is in the scan's frame.
PointCloud predictionInModelFrame(PointCloud prediction, const StepRecord& record);

// JSON text of a record (class names from `classes`), and back. parseStepRecord throws IoError naming `path`.
std::string stepRecordJson(const StepRecord& record, const ClassTable& classes);
StepRecord parseStepRecord(const std::string& text, const std::string& path);

struct SceneProgress {
  std::string scene;
  int k = 0;           // step being computed (0: init from the ground truth)
  int last = 0;        // the scene's last step
  std::string stage;   // "init", "register", "propose", "static", "arrange", "transfer", "smooth", "update", "resumed", "done"
  // "scene_0002 step 2/3: arrange"; scene-level events ("finished", "failed: ...") as "scene_0002: finished"
  std::string text() const {
    if (stage == "finished" || stage.rfind("failed", 0) == 0) return scene + ": " + stage;
    return scene + " step " + std::to_string(k) + "/" + std::to_string(last) + ": " + stage;
  }
};

struct SceneRunParams {
  StepParams step;
  store::InitParams init;
  // The scans' up axis and unit on disk. Scans and the given step 0 are read into the engine's frame
  // (Y-up, metres), predictions are written back in the files' frame; the model store stays in the
  // engine's frame.
  io::ScanFrame frame;
  // The frame of the predictions: the scan's own (the default: every point as in its file) or the model's.
  // The model store is in the model's frame either way.
  OutputFrame output_frame = OutputFrame::kScan;
  // Label property names of the predictions: false, the engine's (class_idx, instance_idx); true, each
  // scan file's own (io::labelNamesOrDefault: the engine's where the file has none).
  bool input_label_names = false;
  // A scan file with faces (a mesh, as ScanNet's and 3RScan's) is sampled at this many points per square
  // metre for the pipeline (labels from the nearest vertex) and its prediction written on the mesh's own
  // vertices and faces; the step's segmented samples go beside its record (sceneSamplesPath), where a
  // resumed run reads them back.
  double mesh_density = 10000.0;
  bool resume = true;   // skip finished steps (see the header comment); false: start again from step 0
  // The caller's text for the pipeline options (the CLI writes its flags), kept in every step record. A
  // resumed run whose finished steps were computed with other options fails with an IoError naming the
  // record, rather than mixing results of two configurations.
  std::string options;
  int until_step = -1;  // stop after this step (-1: the scene's last); a later call with resume continues
  // Pictures of every step and the contact sheet, rendered offscreen with Vulkan (the kernels' context, or
  // one opened for rendering when the kernels run on the CPU). No Vulkan device: a warning, no pictures.
  bool pictures = true;
  int picture_width = 800, picture_height = 600;  // pixels per picture
  // The truth and errors pictures from the scans' own labels where they have them; false: never (the
  // scans of `rescan track` are the user's, whatever labels they carry are not a ground truth).
  bool truth_pictures = true;
  // Called as each stage of every step starts (progress displays); see SceneProgress::text().
  std::function<void(const SceneProgress&)> progress;
};

struct SceneRunResult {
  std::string scene;
  std::filesystem::path dir;           // <out>/<scene>
  std::filesystem::path predictions;   // <out>/<scene>/predictions
  std::vector<StepRecord> steps;       // k = 1 .. K-1 (resumed ones read back from their records)
  std::size_t resumed = 0;             // steps skipped because they were finished
  std::vector<std::filesystem::path> pictures;  // every picture written, the contact sheet last
  double seconds = 0.0;                // this call's wall time
};

// Throws IoError naming the file for unreadable input or unwritable output, InvalidArgument from the stages.
SceneRunResult runScene(const store::Scene& scene, const ClassTable& classes, const std::filesystem::path& out,
                        gpu::Context* ctx, const SceneRunParams& params = {});

// A mesh scan as the pipeline takes it: area-weighted samples at `density` points per square metre,
// labels, colour and normal from the nearest vertex (points::sampleMesh). Throws IoError naming `path`
// for a mesh whose size or units are implausible for a room (points::checkRoom) or too many samples.
PointCloud sampleScanMesh(const TriangleMesh& mesh, double density, const std::string& path);

// <out>/<scene>/predictions/<scene>_<k>.ply etc.
std::filesystem::path scenePredictionPath(const std::filesystem::path& out, const std::string& scene, int k);
std::filesystem::path sceneRecordPath(const std::filesystem::path& out, const std::string& scene, int k);
std::filesystem::path sceneModelPath(const std::filesystem::path& out, const std::string& scene);
// <out>/<scene>/steps/<scene>_<k>.samples.ply: a mesh scan's segmented samples (engine and model frame).
std::filesystem::path sceneSamplesPath(const std::filesystem::path& out, const std::string& scene, int k);

}  // namespace rescan::pipeline
