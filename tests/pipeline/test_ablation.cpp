// The ablation driver (the paper's Table 2): row selection, and a real run of two rows on the tiny preset
// where leaving out the coverage term must hurt (as in the paper), with the table naming every row.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <filesystem>

#include "engine/core/error.h"
#include "engine/pipeline/ablation.h"
#include "engine/store/dataset.h"
#include "engine/synth/dataset_writer.h"
#include "tests/support/fixtures.h"

namespace rescan::pipeline {
namespace {

TEST(Ablation, PaperRowsLeaveOutOneTermEach) {
  const auto rows = paperAblationRows();
  ASSERT_EQ(rows.size(), 6u);
  EXPECT_EQ(rows[4].name, "full");
  EXPECT_EQ(rows.back().name, "arrangement");
  EXPECT_FALSE(rows.back().passes);
  for (std::size_t i = 0; i + 2 < rows.size(); ++i) {
    const auto& e = rows[i].enabled;
    EXPECT_EQ(int(e.coverage) + int(e.geometry) + int(e.intersection) + int(e.hysteresis), 3) << rows[i].name;
    EXPECT_TRUE(rows[i].passes) << rows[i].name << ": the pipeline without one term";
  }
  EXPECT_TRUE(rows[4].passes);
  EXPECT_FALSE(rows[0].enabled.coverage);
  EXPECT_FALSE(rows[3].enabled.hysteresis);
  const auto picked = ablationRowsByName({"full", "no-geometry"});
  ASSERT_EQ(picked.size(), 2u);
  EXPECT_EQ(picked[0].name, "full");
  EXPECT_FALSE(picked[1].enabled.geometry);
  EXPECT_THROW(ablationRowsByName({"no-colour"}), InvalidArgument);
}

TEST(Ablation, RejectsNoRowsAndRepeatedRows) {
  const auto dir = fixtures::freshDir("ablation_bad");
  synth::writeDataset({.out = dir / "data", .preset = synth::Preset::kTiny, .seed = 2});
  const store::Dataset ds = store::openDataset(dir / "data");
  AblationParams p;
  p.rows = {};
  EXPECT_THROW(runAblation(ds, dir / "out", p), InvalidArgument);
  p.rows = ablationRowsByName({"full", "full"});
  EXPECT_THROW(runAblation(ds, dir / "out", p), InvalidArgument);
}

// The term switches reach the arrangement: on the tiny preset's first step the arrangement alone needs the
// coverage term. (With the passes after it, as in the pipeline's rows, the rescue pass makes up for a missing
// coverage term on this small scene: the two rows score the same, so the passes are off in both here.)
TEST(Ablation, CoverageMattersOnTheTinyPreset) {
  const auto dir = fixtures::freshDir("ablation");
  synth::writeDataset({.out = dir / "data", .preset = synth::Preset::kTiny, .seed = 1});
  const store::Dataset ds = store::openDataset(dir / "data");
  AblationParams p;
  p.rows = ablationRowsByName({"no-coverage", "arrangement"});
  p.rows[0].passes = false;
  p.batch.scene.until_step = 1;  // one inductive step keeps the test short
  std::size_t events = 0;
  p.progress = [&](const std::string& row, const BatchProgress&) {
    EXPECT_TRUE(row == "no-coverage" || row == "arrangement") << row;
    ++events;
  };
  const AblationResult r = runAblation(ds, dir / "out", p);
  ASSERT_EQ(r.rows.size(), 2u);
  EXPECT_GT(events, 4u);
  for (const auto& row : r.rows) {
    EXPECT_EQ(row.batch.failed, 0u) << row.row.name;
    ASSERT_TRUE(row.report.has_value()) << row.row.name;
    EXPECT_TRUE(std::filesystem::is_regular_file(dir / "out" / row.row.name / ds.scenes[0].name / "predictions" /
                                                 (ds.scenes[0].name + "_1.ply")));
    EXPECT_TRUE(row.batch.scenes.at(0).result.pictures.empty());  // pictures are off in ablations
  }
  ASSERT_TRUE(r.baseline.has_value());
  const double it_without = r.rows[0].report->overall.instance_transfer.mean;
  const double it_full = r.rows[1].report->overall.instance_transfer.mean;
  EXPECT_GT(it_full, it_without + 0.02);
  EXPECT_GE(it_full, r.baseline->overall.instance_transfer.mean);

  const std::string md = ablationMarkdown(r, "rescan ablate test", "test machine");
  EXPECT_NE(md.find("| no coverage term |"), std::string::npos) << md;
  EXPECT_NE(md.find("| full method's arrangement alone (no passes) |"), std::string::npos) << md;
  EXPECT_NE(md.find("| no-motion baseline |"), std::string::npos) << md;
  const auto js = nlohmann::json::parse(ablationJson(r, "rescan ablate test", "test machine"));
  ASSERT_EQ(js["rows"].size(), 2u);
  EXPECT_EQ(js["rows"][0]["terms"]["coverage"], false);
  EXPECT_NEAR(js["rows"][1]["overall"]["instance_transfer"].get<double>(), it_full, 1e-12);
  EXPECT_EQ(js["paper"].size(), 5u);
}

}  // namespace
}  // namespace rescan::pipeline
