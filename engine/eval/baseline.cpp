// The no-motion baseline: nearest-neighbour label copy from the previous labelled scan.
#include "engine/eval/baseline.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cmath>

#include "engine/core/error.h"
#include "engine/io/ply.h"
#include "engine/points/grid_index.h"

namespace rescan::eval {
namespace stdfs = std::filesystem;

PointLabels staticBaseline(const PointCloud& prev, const PointCloud& next, const StaticBaselineParams& params) {
  if (!(params.max_dist > 0.f) || !std::isfinite(params.max_dist))
    throw InvalidArgument("staticBaseline: max_dist must be positive and finite, got " +
                          std::to_string(params.max_dist));
  if (prev.class_id.size() != prev.size() || prev.instance_id.size() != prev.size())
    throw InvalidArgument("staticBaseline: the previous scan needs class and instance labels for each of its " +
                          std::to_string(prev.size()) + " points");
  PointLabels out;
  out.class_id.assign(next.size(), 0);
  out.instance_id.assign(next.size(), kNoInstance);
  if (prev.empty() || next.empty()) return out;

  // A grid for nearest queries within max_dist (cells of twice max_dist, finer on a dense scan).
  const auto index = points::GridIndex::forNearest(prev.positions, params.max_dist);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, next.size(), 4096),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      points::Neighbor nb;
                      for (std::size_t i = r.begin(); i != r.end(); ++i) {
                        const Vec3f& q = next.positions[i];
                        if (!q.allFinite()) continue;
                        if (index.nearest(q, params.max_dist, nb)) {
                          out.class_id[i] = prev.class_id[nb.index];
                          out.instance_id[i] = prev.instance_id[nb.index];
                        }
                      }
                    });
  return out;
}

BaselineSummary runStaticBaseline(const stdfs::path& dataset_root, const stdfs::path& out,
                                  const BaselineRunParams& params) {
  const store::Dataset dataset = store::openDataset(dataset_root, store::SceneProblems::kRecord);
  const auto scenes = selectScenes(dataset, params.scenes);
  std::error_code ec;
  stdfs::create_directories(out, ec);
  if (ec) throw IoError(out.string() + ": cannot create the output folder (" + ec.message() + ")");

  const io::PlyReadParams labelled{.frame = params.frame, .require_labels = true};
  const io::PlyWriteParams write{.frame = params.frame};
  BaselineSummary summary;
  for (const store::Scene* scene : scenes) {
    const auto& steps = scene->steps;
    PointCloud prev = io::readPointCloud(steps.front().ply.string(), labelled);  // t0: the given segmentation
    if (params.write_step0) {
      io::writePly((out / (scene->name + "_0.ply")).string(), prev, write);
      ++summary.files;
    }
    for (std::size_t s = 1; s < steps.size(); ++s) {
      const int k = steps[s].k;
      if (params.progress)
        params.progress("baseline: " + scene->name + " step " + std::to_string(k) + " of " +
                        std::to_string(steps.size() - 1));
      PointCloud next = io::readPointCloud(steps[s].ply.string(), {.frame = params.frame});
      next.class_id.clear();  // the scan being segmented: its GT labels are not an input
      next.instance_id.clear();
      PointLabels labels = staticBaseline(prev, next, params.baseline);
      next.class_id = std::move(labels.class_id);
      next.instance_id = std::move(labels.instance_id);
      io::writePly((out / (scene->name + "_" + std::to_string(k) + ".ply")).string(), next, write);
      ++summary.files;
      prev = std::move(next);
    }
    ++summary.scenes;
  }
  return summary;
}

}  // namespace rescan::eval
