// ScanNet-layout export (docs/eval_format.md). Integers are formatted with std::to_chars into one buffer
// per file and written atomically.
#include "engine/eval/export.h"

#include <charconv>
#include <map>

#include "engine/core/error.h"
#include "engine/core/fs.h"
#include "engine/core/point_cloud.h"

namespace rescan::eval {
namespace stdfs = std::filesystem;
namespace {

void appendInt(std::string& s, std::int64_t v) {
  char buf[24];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  s.append(buf, r.ptr);
  s.push_back('\n');
}

// 1000 * class + (instance == none ? 0 : instance + 1), checked to be unambiguous.
std::string encodedIds(const PointCloud& c, const stdfs::path& source) {
  std::string s;
  s.reserve(c.size() * 6);
  for (std::size_t i = 0; i < c.size(); ++i) {
    const std::int32_t cls = c.class_id[i], inst = c.instance_id[i];
    if (cls < 0)
      throw IoError(source.string() + ": point " + std::to_string(i) + " has class " + std::to_string(cls) +
                    ", which the ScanNet export cannot encode");
    if (inst >= 999)
      throw IoError(source.string() + ": point " + std::to_string(i) + " has instance " + std::to_string(inst) +
                    "; the ScanNet encoding 1000*class + instance + 1 holds instance ids up to 998");
    appendInt(s, std::int64_t{1000} * cls + (inst == kNoInstance ? 0 : inst + 1));
  }
  return s;
}

std::string classIds(const PointCloud& c) {
  std::string s;
  s.reserve(c.size() * 3);
  for (std::int32_t v : c.class_id) appendInt(s, v);
  return s;
}

}  // namespace

ExportSummary exportEval(const stdfs::path& dataset_root, const stdfs::path& predictions, const stdfs::path& out,
                         const ExportParams& params) {
  const store::Dataset dataset = store::openDataset(dataset_root, store::SceneProblems::kRecord);
  const auto scenes = selectScenes(dataset, params.scenes);
  std::size_t total = 0;
  for (const auto* s : scenes) total += s->steps.empty() ? 0 : s->steps.size() - 1;

  const stdfs::path sem = out / "semantic_label", ins = out / "semantic_instance", tra = out / "instance_transfer";
  ExportSummary summary;
  for (const store::Scene* scene : scenes) {
    std::optional<std::map<int, std::vector<std::int32_t>>> changed;
    if (params.use_truth && scene->truth) changed = loadChangedSince0(*scene->truth);
    for (const store::Step& step : scene->steps) {
      if (step.k == 0) continue;
      const std::string scan = scene->name + "_" + std::to_string(step.k);
      if (params.progress)
        params.progress("export-eval: " + scan + " (" + std::to_string(summary.scans + 1) + "/" +
                        std::to_string(total) + ")");
      const LoadedStep s = loadStep(*scene, step, predictions, changed ? &*changed : nullptr, 0.f);
      const std::string file = scan + ".txt";

      fs::writeFileAtomic(sem / "gt" / file, classIds(s.gt));
      fs::writeFileAtomic(sem / "pred" / file, classIds(s.pred));
      const std::string gt_ids = encodedIds(s.gt, s.gt_path);
      fs::writeFileAtomic(ins / "gt" / file, gt_ids);
      fs::writeFileAtomic(tra / "gt" / file, gt_ids);
      fs::writeFileAtomic(tra / "pred" / file, encodedIds(s.pred, s.pred_path));

      // Predicted masks: one per predicted instance id, labelled with its majority class (as countStep),
      // listed in ascending id order, confidence 1.
      const StepCounts counts =
          countStep({s.gt.class_id, s.gt.instance_id, s.pred.class_id, s.pred.instance_id, nullptr, std::nullopt});
      std::map<std::int32_t, std::vector<std::size_t>> members;
      for (std::size_t i = 0; i < s.pred.size(); ++i)
        if (s.pred.instance_id[i] != kNoInstance) members[s.pred.instance_id[i]].push_back(i);
      std::string text(s.pred.size() * 2, '0');  // one reusable "0\n" buffer; a mask's points set to '1'
      for (std::size_t i = 1; i < text.size(); i += 2) text[i] = '\n';
      std::string list;
      for (const PredMask& m : counts.masks) {
        const std::string mask_name = "pred_mask/" + scan + "_" + std::to_string(m.instance) + ".txt";
        const auto& idx = members.at(m.instance);
        for (std::size_t i : idx) text[2 * i] = '1';
        fs::writeFileAtomic(ins / "pred" / mask_name, text);
        for (std::size_t i : idx) text[2 * i] = '0';
        list += mask_name + " " + std::to_string(m.class_id) + " 1.000000\n";
        ++summary.masks;
      }
      fs::writeFileAtomic(ins / "pred" / file, list);

      if (step.equivalences) fs::writeFileAtomic(tra / "equivalences" / file, fs::readFile(*step.equivalences));
      if (s.changed) {
        std::string ids;
        for (std::int32_t id : *s.changed) appendInt(ids, id);
        fs::writeFileAtomic(tra / "changed" / file, ids);
      }
      ++summary.scans;
    }
  }
  if (summary.scans == 0)
    throw IoError(dataset_root.string() + ": no step k >= 1 to export (every scene has only step 0)");
  return summary;
}

}  // namespace rescan::eval
