#pragma once
// A batch split with `--shard i/n` into shards that share one output folder (docs/run_format.md, "Shards"):
// the names of a shard's report, what a shard writes (so that it cleans up after itself only:
// store::OutputShard), and the merge of the shards' reports into the report of the whole batch, which
// `rescan report` scores again over every scene at once (scoreBatch, report.h).
#include <filesystem>
#include <string>
#include <vector>

#include "engine/pipeline/batch.h"
#include "engine/pipeline/report.h"
#include "engine/store/dataset.h"

namespace rescan::pipeline {

// ".shard-<index + 1>-of-<count>" (index 0-based, as BatchParams): a shard writes report<suffix>.md,
// report<suffix>.json and report_by_step<suffix>.png where an unsharded batch writes report.md, ...
std::string shardSuffix(int index, int count);

// Everything shard `index` of `count` writes under `out` when it runs `scenes` (batchScenes): each scene's
// folder <out>/<scene>, its no-motion baseline predictions <baseline_dir>/<scene>_<k>.ply (none when
// `baseline_dir` is empty) and the shard's report files.
std::vector<std::filesystem::path> shardOutputs(const std::vector<const store::Scene*>& scenes,
                                                const std::filesystem::path& out,
                                                const std::filesystem::path& baseline_dir, int index, int count);

// What the report of a shard run with `params` records (ReportShard): params' shard, the dataset's absolute
// root, params.scene.options and the whole batch's scenes (every shard's, in order); `scored` and `baseline`
// say whether the batch is evaluated and beside the no-motion baseline.
ReportShard reportShard(const store::Dataset& dataset, const BatchParams& params, bool scored, bool baseline);

// The shards' reports of one batch in one folder, merged.
struct ShardSet {
  std::filesystem::path folder;
  int count = 0;                                  // shards
  std::vector<std::filesystem::path> reports;     // report.shard-<i>-of-<n>.json, i = 1 .. n
  std::string dataset;                            // the dataset as the first shard was given it
  ReportShard batch;                              // what every shard agrees on (index 0)
  std::vector<std::string> commands, machines;    // per shard, i = 1 .. n
  // The whole batch: every scene in the batch's order, each as its shard reported it (a finished scene's
  // steps read back from its step records under `folder`, its seconds their sum), failures with their
  // errors; failed counted again, seconds the sum of the shards', peak memory the largest.
  BatchResult result;
  std::vector<std::vector<std::string>> pictures;  // per scene of `result`: the shard's picture links
};

// Reads every report.shard-<i>-of-<n>.json in `folder` and merges them. Throws InvalidArgument naming the
// folder when it holds none, when they come from splits of different n, when a shard is missing (naming
// each missing shard and its file), when two disagree on the dataset, the options, the batch's scenes or
// the scoring (naming both files and what differs), or when a shard's scenes are not the ones of its
// position; IoError naming the file for a report that cannot be read or is not a shard report, and for a
// finished scene's step record that is missing or malformed.
ShardSet readShardSet(const std::filesystem::path& folder);

}  // namespace rescan::pipeline
