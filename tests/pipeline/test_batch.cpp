// Batch over a dataset: a corrupt scan fails its scene with a message naming the file while the other scene
// completes; shards split the scene list; the report names both outcomes.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "engine/core/error.h"
#include "engine/core/fs.h"
#include "engine/pipeline/batch.h"
#include "engine/pipeline/report.h"
#include "engine/store/dataset.h"
#include "engine/synth/dataset_writer.h"
#include "render/plot.h"
#include "render/png.h"
#include "tests/support/fixtures.h"

namespace rescan::pipeline {
namespace {

namespace stdfs = std::filesystem;

TEST(Batch, ParsesShards) {
  EXPECT_EQ(parseShard("1/1"), std::make_pair(0, 1));
  EXPECT_EQ(parseShard("3/8"), std::make_pair(2, 8));
  for (const char* bad : {"0/4", "5/4", "1/0", "x/2", "1/", "/2", "12", "1/2/3", "-1/2"})
    EXPECT_THROW(parseShard(bad), InvalidArgument) << bad;
}

TEST(Batch, ShardsPartitionTheSceneList) {
  std::vector<store::Scene> scenes(7);
  std::vector<const store::Scene*> ptrs;
  for (auto& s : scenes) ptrs.push_back(&s);
  std::size_t total = 0;
  for (int i = 0; i < 3; ++i) {
    const auto part = shardScenes(ptrs, i, 3);
    total += part.size();
    for (std::size_t j = 0; j < part.size(); ++j) EXPECT_EQ(part[j], ptrs[static_cast<std::size_t>(i) + 3 * j]);
  }
  EXPECT_EQ(total, scenes.size());
  EXPECT_THROW(shardScenes(ptrs, 3, 3), InvalidArgument);
}

// Two copies of the tiny scene, the second with a truncated scan of step 1.
stdfs::path twoSceneDataset() {
  const stdfs::path dir = fixtures::freshDir("batch");
  const stdfs::path one = dir / "one";
  synth::writeDataset({.out = one, .preset = synth::Preset::kTiny, .seed = 3});
  const store::Dataset ds = store::openDataset(one);
  const std::string name = ds.scenes.at(0).name;
  const stdfs::path root = dir / "data";
  stdfs::create_directories(root);
  for (const std::string copy : {"good", "bad"}) {
    stdfs::create_directories(root / copy / "gt_segmentation");
    for (const auto& st : ds.scenes[0].steps)
      stdfs::copy_file(st.ply, root / copy / "gt_segmentation" / (copy + "_" + std::to_string(st.k) + ".ply"));
  }
  const stdfs::path victim = root / "bad" / "gt_segmentation" / "bad_1.ply";
  const std::string bytes = fs::readFile(victim);
  fs::writeFileAtomic(victim, std::string_view(bytes).substr(0, bytes.size() / 2));
  fs::writeFileAtomic(root / "scene_list.txt", std::string("good\nbad\n"));
  return root;
}

TEST(Batch, CorruptScanFailsItsSceneOnly) {
  const stdfs::path root = twoSceneDataset();
  const store::Dataset ds = store::openDataset(root);
  const stdfs::path out = root.parent_path() / "out";
  BatchParams p;
  p.jobs = 2;
  p.scene.until_step = 1;  // one inductive step per scene keeps the test short
  p.scene.pictures = false;
  std::size_t events = 0;
  p.progress = [&](const BatchProgress& e) {
    ++events;
    EXPECT_LE(e.steps_done, e.steps_total);
  };
  const BatchResult r = runBatch(ds, out, p);
  ASSERT_EQ(r.scenes.size(), 2u);
  EXPECT_EQ(r.failed, 1u);
  EXPECT_TRUE(r.scenes[0].ok) << r.scenes[0].error;
  EXPECT_EQ(r.scenes[0].scene, "good");
  EXPECT_EQ(r.scenes[0].result.steps.size(), 1u);
  EXPECT_FALSE(r.scenes[1].ok);
  EXPECT_NE(r.scenes[1].error.find("bad_1.ply"), std::string::npos) << r.scenes[1].error;
  EXPECT_GT(events, 3u);
  EXPECT_GT(r.peak_rss_bytes, 0u);
  EXPECT_TRUE(stdfs::is_regular_file(scenePredictionPath(out, "good", 1)));
  EXPECT_FALSE(stdfs::exists(scenePredictionPath(out, "bad", 1)));

  ReportInput in;
  in.dataset = root.string();
  in.command = "rescan batch test";
  in.batch = &r;
  const std::string md = reportMarkdown(in);
  EXPECT_NE(md.find("| good |"), std::string::npos) << md;
  EXPECT_NE(md.find("**failed**"), std::string::npos) << md;
  const std::string js = reportJson(in);
  EXPECT_NE(js.find("\"failed\": 1"), std::string::npos) << js;
}

// Seconds per stage by step: a panel for the whole step and one per stage (3 here), the mean over the
// finished scenes in its colour and the slowest scene in its own; the failed scene is left out; a batch
// without a timed step writes nothing; the report links the picture it is given.
TEST(Batch, StageTimesPlotHasAPanelPerStageAndTheReportLinksIt) {
  BatchResult r;
  for (int s = 0; s < 3; ++s) {
    SceneOutcome o;
    o.scene = "room" + std::to_string(s);
    o.ok = s < 2;
    for (int k = 1; k <= 3; ++k) {
      StepRecord st;
      st.scene = o.scene;
      st.k = k;
      st.times = {{"propose", 1.0 + s + k}, {"update", 0.25}};
      o.result.steps.push_back(st);
    }
    r.scenes.push_back(std::move(o));
  }
  const stdfs::path dir = fixtures::freshDir("stage_plot");
  ReportInput in;
  in.dataset = "rooms";
  in.batch = &r;
  ASSERT_TRUE(writeStageTimesPlot(in, dir / "t.png"));
  const render::Image im = render::readPng(dir / "t.png");
  render::PlotParams defaults;
  EXPECT_EQ(im.width, 3 * defaults.panel_width);  // whole step, propose, update: one row of three
  EXPECT_EQ(im.height, 34 + defaults.panel_height);
  EXPECT_GT(render::countPixels(im, {200, 50, 40}), 100u);   // mean over scenes
  EXPECT_GT(render::countPixels(im, {60, 90, 170}), 100u);   // slowest scene

  BatchResult none;
  none.scenes.push_back(r.scenes[2]);  // failed: nothing timed to plot
  in.batch = &none;
  EXPECT_FALSE(writeStageTimesPlot(in, dir / "none.png"));
  EXPECT_FALSE(stdfs::exists(dir / "none.png"));

  in.batch = &r;
  in.stage_plot = "t.png";
  EXPECT_NE(reportMarkdown(in).find("![seconds per stage by step](t.png)"), std::string::npos);
}

// Scenes whose folder, steps, equivalences or truth are broken fail alone, each with its reason; the good
// scene still runs (a dataset opened with SceneProblems::kRecord, as `rescan batch` does).
TEST(Batch, BrokenScenesFailAloneWithTheirReasons) {
  const stdfs::path root = twoSceneDataset();
  const stdfs::path gt = root / "good" / "gt_segmentation";
  for (const std::string copy : {"gap", "badeq", "badtruth"}) {
    stdfs::create_directories(root / copy / "gt_segmentation");
    for (int k = 0; k < 2; ++k)
      stdfs::copy_file(gt / ("good_" + std::to_string(k) + ".ply"),
                       root / copy / "gt_segmentation" / (copy + "_" + std::to_string(copy == "gap" ? 2 * k : k) + ".ply"));
  }
  fs::writeFileAtomic(root / "badeq" / "gt_segmentation" / "badeq_1.txt", std::string("3 4\n"));
  fs::writeFileAtomic(root / "badtruth" / "truth.json", std::string("{ not json"));
  fs::writeFileAtomic(root / "scene_list.txt", std::string("good\nmissing\ngap\nbadeq\nbadtruth\n"));
  const store::Dataset ds = store::openDataset(root, store::SceneProblems::kRecord);
  BatchParams p;
  p.scene.until_step = 0;  // the model from step 0 only: what is tested is which scenes get that far
  p.scene.pictures = false;
  const BatchResult r = runBatch(ds, root.parent_path() / "out", p);
  ASSERT_EQ(r.scenes.size(), 5u);
  EXPECT_EQ(r.failed, 4u);
  EXPECT_TRUE(r.scenes[0].ok) << r.scenes[0].error;
  const char* says[] = {"", "scene folder is missing", "step 1 is missing", "badeq_1.txt:1:", "truth.json"};
  for (std::size_t i = 1; i < 5; ++i) {
    EXPECT_FALSE(r.scenes[i].ok) << r.scenes[i].scene;
    EXPECT_NE(r.scenes[i].error.find(says[i]), std::string::npos) << r.scenes[i].error;
  }
}

}  // namespace
}  // namespace rescan::pipeline
