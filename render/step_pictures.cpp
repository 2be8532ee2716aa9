// Per-step pictures and the per-scene contact sheet (docs/render.md).
#include "render/step_pictures.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "engine/core/error.h"
#include "render/png.h"
#include "render/text.h"

namespace rescan::render {

std::string_view stepPictureName(StepPicture kind) {
  switch (kind) {
    case StepPicture::kInput: return "input";
    case StepPicture::kPredicted: return "predicted";
    case StepPicture::kGroundTruth: return "truth";
    case StepPicture::kErrors: return "errors";
    case StepPicture::kModel: return "model";
    case StepPicture::kChanges: return "changes";
  }
  return "unknown";
}

std::string_view stepPictureTitle(StepPicture kind) {
  switch (kind) {
    case StepPicture::kInput: return "input";
    case StepPicture::kPredicted: return "predicted instances";
    case StepPicture::kGroundTruth: return "ground-truth instances";
    case StepPicture::kErrors: return "errors";
    case StepPicture::kModel: return "model completion";
    case StepPicture::kChanges: return "changes";
  }
  return "unknown";
}

PointCloud placedModel(const TemporalModel& model, const Arrangement& arrangement) {
  PointCloud out;
  for (const Placement& p : arrangement.placements) {
    const ObjectModel* o = model.find(p.uid);
    if (o == nullptr)
      throw InvalidArgument("placedModel: arrangement of step " + std::to_string(arrangement.step) + " places unknown uid " +
                            std::to_string(p.uid));
    PointCloud g = transformed(o->geometry, p.pose);
    g.class_id.assign(g.size(), o->class_id);
    g.instance_id.assign(g.size(), o->uid);
    out = concatenate(out, g);  // keeps the attributes every object has
  }
  return out;
}

namespace {

const Arrangement* findArrangement(const StepInput& in) {
  if (in.model == nullptr) return nullptr;
  const auto& arr = in.model->arrangements;
  if (in.arrangement >= 0) {
    if (static_cast<std::size_t>(in.arrangement) >= arr.size())
      throw InvalidArgument("renderStepPictures: arrangement index " + std::to_string(in.arrangement) + " but the model has " +
                            std::to_string(arr.size()));
    return &arr[static_cast<std::size_t>(in.arrangement)];
  }
  for (const Arrangement& a : arr)
    if (a.step == in.step) return &a;
  return nullptr;
}

const Arrangement* previousOf(const TemporalModel& model, const Arrangement& current) {
  const Arrangement* prev = nullptr;
  for (const Arrangement& a : model.arrangements)
    if (a.step < current.step && (prev == nullptr || a.step > prev->step)) prev = &a;
  return prev;
}

}  // namespace

namespace {

MoveArrow moveArrow(const ObjectModel& o, const Pose& before, const Pose& after) {
  const Vec3f mid = boundsOf(o.geometry.positions).center();
  return {before.apply(mid), after.apply(mid), before.floorDistanceTo(after), yawDelta(before, after) * 180.0 / std::numbers::pi};
}

// The arrow from the old place to the new one, and "0.74 m, -85°" beside its middle.
void drawMoveArrow(Image& im, const Camera& cam, const MoveArrow& a) {
  const Vec3f p = cam.project(a.from), q = cam.project(a.to);
  if (!p.allFinite() || !q.allFinite()) return;
  const Rgb dark{120, 60, 0};
  const int width = std::max(2, im.height / 250);
  drawLine(im, p.x(), p.y(), q.x(), q.y(), dark, width);
  const double dx = q.x() - p.x(), dy = q.y() - p.y(), len = std::hypot(dx, dy);
  if (len > 1.0) {
    const double head = std::min(0.35 * len, std::max(8.0, im.height / 50.0));
    for (const double turn : {0.45, -0.45}) {
      const double c = std::cos(turn), s = std::sin(turn);
      const double ux = -(dx * c - dy * s) / len, uy = -(dx * s + dy * c) / len;
      drawLine(im, q.x(), q.y(), q.x() + head * ux, q.y() + head * uy, dark, width);
    }
  }
  char text[64];
  std::snprintf(text, sizeof text, "%.2f m, %ld\u00b0", a.distance, std::lround(a.yaw_deg));
  const float fh = std::clamp(static_cast<float>(im.height) / 40.f, 9.f, 32.f);
  const int tx = static_cast<int>(std::lround(0.5 * (p.x() + q.x()))) + 4, ty = static_cast<int>(std::lround(0.5 * (p.y() + q.y())));
  const int tw = textWidth(text, fh);
  if (tw > 0) fillRect(im, tx - 2, ty - 1, tw + 4, static_cast<int>(fh * 1.2f) + 2, {255, 250, 240});
  drawText(im, tx, ty, text, fh, dark);
}

}  // namespace

ChangesScene changesScene(const TemporalModel& model, const Arrangement& current, const ChangeParams& params) {
  const Arrangement* prev = previousOf(model, current);
  const auto changes = changesBetween(prev, current, params);
  ChangesScene out;
  out.cloud = placedModel(model, current);
  out.colors = changeColors(out.cloud, changes);
  if (prev == nullptr) return out;
  Arrangement removed, ghosts;
  removed.step = ghosts.step = prev->step;
  for (const Placement& q : prev->placements) {
    const Placement* now = current.find(q.uid);
    if (now == nullptr) {
      removed.placements.push_back(q);
    } else if (changes.at(q.uid) == ChangeKind::kMoved) {
      ghosts.placements.push_back(q);
      if (const ObjectModel* o = model.find(q.uid)) out.arrows.push_back(moveArrow(*o, q.pose, now->pose));
    }
  }
  if (!removed.placements.empty()) {  // concatenate keeps only the attributes both clouds have
    const PointCloud gone = placedModel(model, removed);
    const std::vector<Rgb> gone_colors = changeColors(gone, changes);
    out.cloud = concatenate(out.cloud, gone);
    out.colors.insert(out.colors.end(), gone_colors.begin(), gone_colors.end());
  }
  if (!ghosts.placements.empty()) {
    out.cloud = concatenate(out.cloud, placedModel(model, ghosts));
    out.colors.resize(out.cloud.size(), movedGhostColor());
  }
  return out;
}

void drawMoveArrows(Image& image, const Camera& camera, std::span<const MoveArrow> arrows) {
  for (const MoveArrow& a : arrows) drawMoveArrow(image, camera, a);
}

StepPictures renderStepPictures(OffscreenRenderer& renderer, const StepInput& in, const StepPicturesParams& params) {
  if (in.prediction == nullptr || in.prediction->empty())
    throw InvalidArgument("renderStepPictures: step " + std::to_string(in.step) + ": no prediction cloud");
  const PointCloud& pred = *in.prediction;
  pred.validate("renderStepPictures: prediction");
  if (in.ground_truth != nullptr && in.ground_truth->size() != pred.size())
    throw InvalidArgument("renderStepPictures: step " + std::to_string(in.step) + ": ground truth has " +
                          std::to_string(in.ground_truth->size()) + " points, prediction " + std::to_string(pred.size()));
  const Arrangement* arrangement = findArrangement(in);

  const RenderParams& rp = params.render;
  validate(rp);
  const Aabb box = robustBounds(pred.positions);
  if (box.empty()) throw InvalidArgument("renderStepPictures: step " + std::to_string(in.step) + ": no finite point");
  const Camera cam = fitCamera(rp.view, box, rp.width, rp.height, params.camera);
  const StaticClassSet fallback_static = defaultStaticClasses();
  const StaticClassSet* dim = !params.dim_static ? nullptr : in.model != nullptr ? &in.model->static_classes : &fallback_static;
  const ClassTable classes = in.model != nullptr ? in.model->classes : ClassTable::nyu40();

  StepPictures out;
  out.step = in.step;
  out.images.resize(kStepPictureCount);
  out.caption = in.caption;
  out.semantic_legend = semanticLegend(pred, classes);
  auto put = [&](StepPicture k, Image im) { out.images[static_cast<std::size_t>(k)] = std::move(im); };

  put(StepPicture::kInput, renderer.renderCloud(pred, rgbColors(pred), cam, rp));
  put(StepPicture::kPredicted, renderer.renderCloud(pred, instanceColors(pred, dim), cam, rp));
  if (in.ground_truth != nullptr) {
    PointCloud gt = pred;  // the scan's geometry and normals with the GT labels
    gt.class_id = in.ground_truth->class_id;
    gt.instance_id = in.ground_truth->instance_id;
    put(StepPicture::kGroundTruth, renderer.renderCloud(gt, instanceColors(gt, dim), cam, rp));
    if (pred.hasClasses() || pred.hasInstances()) {
      const std::vector<ErrorKind> kinds = errorKinds(pred, gt);
      out.errors = countErrors(kinds);
      put(StepPicture::kErrors, renderer.renderCloud(pred, errorColors(kinds), cam, rp));
      char buf[64];
      std::snprintf(buf, sizeof buf, "point acc %.3f", out.errors.accuracy());
      out.caption = out.caption.empty() ? std::string(buf) : out.caption + ", " + buf;
    }
  }
  if (arrangement != nullptr) {
    const PointCloud placed = placedModel(*in.model, *arrangement);
    if (!placed.empty()) put(StepPicture::kModel, renderer.renderCloud(placed, instanceColors(placed, dim), cam, rp));
    // Removed objects drawn where they were in the previous arrangement, moved ones there too as faded
    // ghosts, each with an arrow to its new place.
    const ChangesScene changes = changesScene(*in.model, *arrangement, params.changes);
    if (!changes.cloud.empty()) {
      Image im = renderer.renderCloud(changes.cloud, changes.colors, cam, rp);
      drawMoveArrows(im, cam, changes.arrows);
      put(StepPicture::kChanges, std::move(im));
    }
  }
  return out;
}

void annotate(Image& image, const std::string& title, std::span<const LegendEntry> legend) {
  if (image.empty()) return;
  const float fh = std::clamp(static_cast<float>(image.height) / 28.f, 10.f, 48.f);
  const int pad = static_cast<int>(fh * 0.4f);
  if (!title.empty()) {
    const int tw = textWidth(title, fh);
    if (tw > 0) fillRect(image, 0, 0, tw + 2 * pad, static_cast<int>(fh * 1.3f) + pad, {250, 250, 250});
    drawText(image, pad, pad / 2, title, fh, {20, 20, 20});
  }
  if (!legend.empty()) {
    const float lf = fh * 0.8f;
    const auto [w, h] = legendSize(legend, lf);
    const int y = image.height - h - 2 * pad;
    fillRect(image, 0, y - pad, w + 3 * pad, h + 3 * pad, {250, 250, 250});
    drawLegend(image, pad, y, legend, lf, {20, 20, 20});
  }
}

std::vector<std::filesystem::path> writeStepPictures(const StepPictures& pictures, const std::filesystem::path& dir,
                                                     const std::string& prefix) {
  std::vector<std::filesystem::path> paths;
  for (int k = 0; k < kStepPictureCount && static_cast<std::size_t>(k) < pictures.images.size(); ++k) {
    const auto kind = static_cast<StepPicture>(k);
    const Image& src = pictures.images[static_cast<std::size_t>(k)];
    if (src.empty()) continue;
    Image im = src;
    std::vector<LegendEntry> legend;
    if (kind == StepPicture::kErrors) legend = errorLegend();
    if (kind == StepPicture::kChanges) legend = changesLegend();
    std::string title = "step " + std::to_string(pictures.step) + ": " + std::string(stepPictureTitle(kind));
    if (kind == StepPicture::kErrors && !pictures.caption.empty()) title += " (" + pictures.caption + ")";
    annotate(im, title, legend);
    const std::filesystem::path p = dir / (prefix + "step" + std::to_string(pictures.step) + "_" + std::string(stepPictureName(kind)) + ".png");
    writePng(im, p);
    paths.push_back(p);
  }
  return paths;
}

void writeSceneContactSheet(std::span<const StepPictures> steps, const std::filesystem::path& path, const std::string& title,
                            ContactSheetParams params) {
  if (steps.empty()) throw InvalidArgument("writeSceneContactSheet: no steps for " + path.string());
  // Columns no step has a picture for (truth and errors of scans without ground truth) are left out.
  std::vector<bool> shown(kStepPictureCount, false);
  for (const StepPictures& s : steps)
    for (std::size_t k = 0; k < s.images.size() && k < shown.size(); ++k) shown[k] = shown[k] || !s.images[k].empty();
  if (std::none_of(shown.begin(), shown.end(), [](bool b) { return b; })) shown.assign(kStepPictureCount, true);
  std::vector<SheetRow> rows;
  for (const StepPictures& s : steps) {
    std::vector<Image> images;
    for (std::size_t k = 0; k < shown.size(); ++k)
      if (shown[k]) images.push_back(k < s.images.size() ? s.images[k] : Image{});
    rows.push_back({"step " + std::to_string(s.step), s.caption, std::move(images)});
  }
  params.title = title;
  params.column_labels.clear();
  for (int k = 0; k < kStepPictureCount; ++k)
    if (shown[static_cast<std::size_t>(k)]) params.column_labels.emplace_back(stepPictureTitle(static_cast<StepPicture>(k)));
  if (params.legends.empty()) {
    if (shown[static_cast<std::size_t>(StepPicture::kErrors)]) params.legends.push_back(errorLegend());
    params.legends.push_back(changesLegend());
  }
  // Cells keep the pictures' aspect ratio.
  const Image* first = nullptr;
  for (const StepPictures& s : steps)
    for (const Image& im : s.images)
      if (first == nullptr && !im.empty()) first = &im;
  if (first != nullptr) params.cell_height = std::max(1, params.cell_width * first->height / first->width);
  writeContactSheet(rows, path, params);
}

}  // namespace rescan::render
