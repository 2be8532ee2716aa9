// A batch split into two shards that write into one folder (engine/pipeline/shards.h): merged, the shards'
// reports give the report of the unsharded batch (the same metrics, pooled over every scene, the same
// scenes in the same order, the failed scene kept); a set with a shard missing, or shards of two different
// batches, is refused naming the folder and what is wrong.
#include "engine/pipeline/shards.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "engine/core/error.h"
#include "engine/core/fs.h"
#include "engine/pipeline/batch.h"
#include "engine/pipeline/report.h"
#include "engine/store/dataset.h"
#include "engine/synth/dataset_writer.h"
#include "tests/support/fixtures.h"

namespace rescan::pipeline {
namespace {

namespace stdfs = std::filesystem;
using fixtures::invalidArgumentOf;
using nlohmann::json;

// Two tiny rooms of one inductive step each, then a scene whose first scan is cut short (it fails at once).
// Shard 1 of 2 runs the first room and the broken scene, shard 2 the second room: the batch's order is not
// the shards' one after the other, and each shard scores one room.
stdfs::path threeSceneDataset(const stdfs::path& dir) {
  const stdfs::path root = dir / "data";
  synth::writeDataset({.out = root, .preset = synth::Preset::kTiny, .seed = 3, .scenes = 2, .steps = 2});
  const store::Dataset ds = store::openDataset(root);
  EXPECT_EQ(ds.scenes.size(), 2u);
  const std::string a = ds.scenes.at(0).name, b = ds.scenes.at(1).name;
  stdfs::create_directories(root / "broken" / "gt_segmentation");
  for (const auto& st : ds.scenes[0].steps)
    stdfs::copy_file(st.ply, root / "broken" / "gt_segmentation" / ("broken_" + std::to_string(st.k) + ".ply"));
  const stdfs::path victim = root / "broken" / "gt_segmentation" / "broken_0.ply";
  const std::string bytes = fs::readFile(victim);
  fs::writeFileAtomic(victim, std::string_view(bytes).substr(0, bytes.size() / 3));
  fs::writeFileAtomic(root / "scene_list.txt", a + "\n" + b + "\nbroken\n");
  return root;
}

BatchParams cheapParams() {
  BatchParams p;
  p.scene.pictures = false;
  p.scene.step.arrange.iterations = 4000;  // as tests/cli's batch: the step's other stages unchanged
  p.scene.options = "test iterations=4000";
  return p;
}

// What `rescan batch` writes at the end: the scores beside the baseline, and the report.
json runAndReport(const store::Dataset& ds, const stdfs::path& out, const BatchParams& p) {
  const BatchResult r = runBatch(ds, out, p);
  BatchScores scores = scoreBatch(ds.root, out, r, out / "baseline");
  ReportInput in;
  in.dataset = ds.root.string();
  in.command = "test";
  in.batch = &r;
  in.ours = std::move(scores.ours);
  in.baseline = std::move(scores.baseline);
  std::string suffix;
  if (p.shard_count > 1) {
    in.shard = reportShard(ds, p, /*scored=*/true, /*baseline=*/true);
    suffix = shardSuffix(p.shard_index, p.shard_count);
  }
  const std::string text = reportJson(in);
  fs::writeFileAtomic(out / ("report" + suffix + ".json"), text);
  return json::parse(text);
}

// What `rescan report` writes: the shards merged, scored again over every scene at once.
json mergedReport(const stdfs::path& out) {
  const ShardSet set = readShardSet(out);
  BatchScores scores = scoreBatch(set.batch.dataset_root, out, set.result, out / "baseline", -1, {},
                                  BaselinePredictions::kRead);
  ReportInput in;
  in.dataset = set.dataset;
  in.command = "test";
  in.batch = &set.result;
  in.pictures = set.pictures;
  in.merged_shards = set.count;
  in.ours = std::move(scores.ours);
  in.baseline = std::move(scores.baseline);
  return json::parse(reportJson(in));
}

std::vector<std::string> sceneNames(const json& report) {
  std::vector<std::string> names;
  for (const auto& s : report.at("scenes")) names.push_back(s.at("scene").get<std::string>());
  return names;
}

TEST(Shards, MergedReportIsTheUnshardedBatchs) {
  const stdfs::path dir = fixtures::freshDir("shards");
  const store::Dataset ds = store::openDataset(threeSceneDataset(dir), store::SceneProblems::kRecord);
  const json whole = runAndReport(ds, dir / "whole", cheapParams());
  json shard[2];
  for (int i = 0; i < 2; ++i) {
    BatchParams p = cheapParams();
    p.shard_index = i;
    p.shard_count = 2;
    shard[i] = runAndReport(ds, dir / "shared", p);  // both into one folder
  }
  ASSERT_EQ(sceneNames(whole).size(), 3u);
  ASSERT_TRUE(whole.contains("overall"));
  EXPECT_EQ(sceneNames(shard[0]), (std::vector<std::string>{sceneNames(whole)[0], "broken"}));
  EXPECT_EQ(sceneNames(shard[1]), (std::vector<std::string>{sceneNames(whole)[1]}));
  EXPECT_EQ(shard[0]["failed"], 1);
  EXPECT_EQ(shard[1]["failed"], 0);

  const json merged = mergedReport(dir / "shared");
  EXPECT_EQ(sceneNames(merged), sceneNames(whole));  // batch order, the failed scene in its place
  EXPECT_EQ(merged["failed"], 1);
  EXPECT_EQ(merged["merged_shards"], 2);
  for (const char* key : {"overall", "baseline_overall", "by_step"}) {
    ASSERT_TRUE(merged.contains(key)) << key;
    EXPECT_EQ(merged[key], whole[key]) << key;
  }
  for (std::size_t i = 0; i < whole["scenes"].size(); ++i) {
    const json &w = whole["scenes"][i], &m = merged["scenes"][i];
    EXPECT_EQ(m["ok"], w["ok"]) << w["scene"];
    EXPECT_EQ(m.value("error", ""), w.value("error", "")) << w["scene"];
    EXPECT_EQ(m.value("metrics", json()), w.value("metrics", json())) << w["scene"];
    EXPECT_EQ(m.value("baseline", json()), w.value("baseline", json())) << w["scene"];
    ASSERT_EQ(m.value("steps", json::array()).size(), w.value("steps", json::array()).size()) << w["scene"];
    for (std::size_t k = 0; k < w.value("steps", json::array()).size(); ++k)
      for (const char* field : {"k", "moved", "appeared", "disappeared"})
        EXPECT_EQ(m["steps"][k][field], w["steps"][k][field]) << w["scene"] << " " << field;
  }
  // Pooled over both rooms: neither shard's own overall, which each scored on its one room.
  for (const json& s : shard) {
    ASSERT_TRUE(s.contains("overall"));
    EXPECT_NE(merged["overall"], s["overall"]);
  }
}

// Shard i of n's report of a batch of `scenes` that all failed (nothing to read back but the reports).
void writeFailedShard(const stdfs::path& out, int i, int n, const std::vector<std::string>& scenes,
                      const std::string& options = "test") {
  BatchResult r;
  for (std::size_t p = static_cast<std::size_t>(i); p < scenes.size(); p += static_cast<std::size_t>(n))
    r.scenes.push_back({.scene = scenes[p], .ok = false, .error = "broken", .result = {}, .device = "cpu"});
  r.failed = r.scenes.size();
  ReportInput in;
  in.dataset = "data";
  in.batch = &r;
  in.shard = ReportShard{.index = i, .count = n, .dataset_root = "/data", .options = options, .scenes = scenes,
                         .scored = true, .baseline = true};
  fs::writeFileAtomic(out / ("report" + shardSuffix(i, n) + ".json"), reportJson(in));
}

TEST(Shards, MissingShardsAreNamed) {
  const stdfs::path out = fixtures::freshDir("missing");
  const std::vector<std::string> scenes = {"a", "b", "c", "d", "e"};
  writeFailedShard(out, 0, 4, scenes);
  writeFailedShard(out, 2, 4, scenes);
  std::string msg = invalidArgumentOf([&] { readShardSet(out); });
  EXPECT_TRUE(fixtures::contains(msg, out.string() + ": shards 2, 4 of 4 are missing (no report.shard-2-of-4.json, "
                                                     "report.shard-4-of-4.json)"))
      << msg;
  writeFailedShard(out, 1, 4, scenes);
  msg = invalidArgumentOf([&] { readShardSet(out); });
  EXPECT_TRUE(fixtures::contains(msg, out.string() + ": shard 4 of 4 is missing (no report.shard-4-of-4.json)")) << msg;
  writeFailedShard(out, 3, 4, scenes);
  const ShardSet set = readShardSet(out);  // complete now
  ASSERT_EQ(set.result.scenes.size(), scenes.size());
  for (std::size_t p = 0; p < scenes.size(); ++p) EXPECT_EQ(set.result.scenes[p].scene, scenes[p]);
  EXPECT_EQ(set.result.failed, scenes.size());
  EXPECT_EQ(set.count, 4);

  const stdfs::path empty = fixtures::freshDir("empty");
  EXPECT_TRUE(fixtures::contains(invalidArgumentOf([&] { readShardSet(empty); }), empty.string() + ": no shard reports"));
}

TEST(Shards, ShardsOfAnotherBatchAreRefused) {
  const std::vector<std::string> scenes = {"a", "b", "c"};
  const stdfs::path out = fixtures::freshDir("mixed");
  writeFailedShard(out, 0, 2, scenes, "seed=1 iterations=4000 smooth=1");
  writeFailedShard(out, 1, 2, scenes, "seed=1 iterations=5000 smooth=1");
  std::string msg = invalidArgumentOf([&] { readShardSet(out); });
  EXPECT_TRUE(fixtures::contains(msg, out.string() + ": report.shard-2-of-2.json is not of the same batch as "
                                                     "report.shard-1-of-2.json: its pipeline options have 'iterations=5000', "
                                                     "not 'iterations=4000'"))
      << msg;

  writeFailedShard(out, 1, 2, {"a", "b", "x"}, "seed=1 iterations=4000 smooth=1");
  msg = invalidArgumentOf([&] { readShardSet(out); });
  EXPECT_TRUE(fixtures::contains(msg, "its scene list is 'a', 'b', 'x', not 'a', 'b', 'c'")) << msg;

  writeFailedShard(out, 1, 2, scenes, "seed=1 iterations=4000 smooth=1");
  writeFailedShard(out, 0, 3, scenes, "seed=1 iterations=4000 smooth=1");
  msg = invalidArgumentOf([&] { readShardSet(out); });
  EXPECT_TRUE(fixtures::contains(msg, "shard reports of different splits (of 2: report.shard-1-of-2.json and 1 more; of 3: "))
      << msg;
  stdfs::remove(out / "report.shard-1-of-3.json");
  EXPECT_EQ(readShardSet(out).result.scenes.size(), 3u);
}

}  // namespace
}  // namespace rescan::pipeline
