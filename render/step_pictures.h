#pragma once
// The pictures a run leaves per scene and step (docs/render.md): input colours, predicted instances, ground-truth
// instances, errors against ground truth, the model completion (each object's geometry at its pose in the
// step's arrangement) and the changes since the previous arrangement; and one contact sheet per scene with
// a row per step. The end-to-end pipeline calls renderStepPictures per step, then writeStepPictures and
// writeSceneContactSheet.
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "engine/core/model.h"
#include "render/colors.h"
#include "render/contact_sheet.h"
#include "render/renderer.h"

namespace rescan::render {

enum class StepPicture { kInput, kPredicted, kGroundTruth, kErrors, kModel, kChanges };
inline constexpr int kStepPictureCount = 6;
std::string_view stepPictureName(StepPicture kind);   // "input", "predicted", "truth", "errors", "model", "changes"
std::string_view stepPictureTitle(StepPicture kind);  // "input", "predicted instances", ...

struct StepInput {
  std::int32_t step = 0;
  const PointCloud* prediction = nullptr;    // required: the step's scan (input colours, normals, radius) with
                                             // the predicted class_id / instance_id (uids of the model)
  const PointCloud* ground_truth = nullptr;  // optional: the same points with GT labels (index aligned)
  const TemporalModel* model = nullptr;      // optional: for the model-completion and changes pictures
  std::int32_t arrangement = -1;             // index into model->arrangements; -1: the one with .step == step,
                                             // else none (model pictures left blank)
  std::string caption;                       // extra text for the sheet row (e.g. metrics); may be empty
};

struct StepPicturesParams {
  RenderParams render;     // size, view, splats (mode ignored: every mode is drawn)
  CameraParams camera;     // fitting and cut-away
  ChangeParams changes;    // thresholds for "moved"
  bool dim_static = true;  // instance pictures: static classes (walls, floor...) in pale colours
};

struct StepPictures {
  std::int32_t step = 0;
  std::vector<Image> images;  // kStepPictureCount entries in StepPicture order; empty Image where the input
                              // for that picture was not given
  std::string caption;        // input caption, plus the point accuracy when ground truth was given
  ErrorCounts errors;         // zero without ground truth
  std::vector<LegendEntry> semantic_legend;  // classes of the prediction, for annotation
};

// Each object's geometry mapped by its placement pose in `arrangement`: instance_id = uid, class_id = the
// object's class (attributes other than positions/normals/colours/radius dropped). Objects without a
// placement are left out. Throws InvalidArgument when a placement names an unknown uid.
PointCloud placedModel(const TemporalModel& model, const Arrangement& arrangement);

// The changes picture of an arrangement (docs/render.md): the model completion coloured by change since the
// previous arrangement (changesBetween), removed objects where they were, moved ones also at their old pose
// as faded ghosts (movedGhostColor), and per moved object an arrow from the middle of its box at the old pose
// to the new, labelled with the distance and the turn. `cloud` and `colors` are index aligned. Throws
// InvalidArgument as placedModel.
struct MoveArrow {
  Vec3f from, to;                      // world positions
  double distance = 0.0, yaw_deg = 0.0;  // floor distance (m) and signed turn (degrees) between the poses
};
struct ChangesScene {
  PointCloud cloud;
  std::vector<Rgb> colors;
  std::vector<MoveArrow> arrows;
};
ChangesScene changesScene(const TemporalModel& model, const Arrangement& current, const ChangeParams& params = {});
// Draws each arrow (a line with a head) and its "0.74 m, -85°" label on a picture rendered with `camera`.
void drawMoveArrows(Image& image, const Camera& camera, std::span<const MoveArrow> arrows);

// Renders every picture of one step with one camera (fitted to the prediction's robust bounds, so the
// pictures line up). Throws InvalidArgument when prediction is null or empty, ground_truth differs in
// size, or arrangement is out of range; GpuError from Vulkan.
StepPictures renderStepPictures(OffscreenRenderer& renderer, const StepInput& input, const StepPicturesParams& params);

// Writes `<dir>/<prefix>step<k>_<name>.png` for every non-empty picture, each with its title and (errors,
// changes) legend drawn on it; returns the paths in StepPicture order. Atomic writes, IoError naming a path.
std::vector<std::filesystem::path> writeStepPictures(const StepPictures& pictures, const std::filesystem::path& dir,
                                                     const std::string& prefix = "");

// Draws `title` at the top-left and the legend at the bottom-left of `image` (on light backing boxes).
void annotate(Image& image, const std::string& title, std::span<const LegendEntry> legend = {});

// One row per step, the six pictures side by side with column labels, errors and changes legends; a column
// no step has a picture for (truth and errors without ground truth) is left out.
void writeSceneContactSheet(std::span<const StepPictures> steps, const std::filesystem::path& path,
                            const std::string& title, ContactSheetParams params = {});

}  // namespace rescan::render
