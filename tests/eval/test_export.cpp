// ScanNet-layout export (engine/eval/export.h): file names, encodings, and that the exported text
// describes exactly the labels `rescan eval` scores.
#include <gtest/gtest.h>

#include <sstream>

#include "engine/core/error.h"
#include "engine/eval/export.h"
#include "tests/eval/eval_fixtures.h"
#include "tests/support/fixtures.h"

namespace rescan::eval {
namespace {

namespace stdfs = std::filesystem;
constexpr std::int32_t N = kNoInstance;

std::vector<std::int64_t> readInts(const stdfs::path& p) {
  std::istringstream is(fs::readFile(p));
  std::vector<std::int64_t> v;
  for (std::int64_t x; is >> x;) v.push_back(x);
  return v;
}

struct Fixture {
  stdfs::path root, pred, out;
  PointCloud gt, p1;
};

Fixture makeFixture() {
  Fixture f;
  const auto dir = fixtures::freshDir();
  f.root = dir / "data";
  f.pred = dir / "pred";
  f.out = dir / "export";
  // GT: chair (5,6) 150, table (7,12) 120, floor (2,1) 100, unlabelled 10.
  f.gt = testing::lineCloud({{150, 5, 6}, {120, 7, 12}, {100, 2, N}, {10, 0, N}});
  testing::writeDataset(f.root, {{"s", {f.gt, f.gt}, {{1, "6 | 12\n"}}, testing::truthJson("s", {{}, {6}})}});
  // Prediction: chair as instance 3, table right, floor as (2, 40), the unlabelled points as (5, 3).
  std::vector<std::int32_t> pc, pi;
  pc.insert(pc.end(), 150, 5), pi.insert(pi.end(), 150, 3);
  pc.insert(pc.end(), 120, 7), pi.insert(pi.end(), 120, 12);
  pc.insert(pc.end(), 100, 2), pi.insert(pi.end(), 100, 40);
  pc.insert(pc.end(), 10, 5), pi.insert(pi.end(), 10, 3);
  f.p1 = testing::relabelled(f.gt, pc, pi);
  io::writePly((f.pred / "s_1.ply").string(), f.p1);
  return f;
}

TEST(Export, WritesScanNetLayout) {
  const Fixture f = makeFixture();
  const ExportSummary sum = exportEval(f.root, f.pred, f.out);
  EXPECT_EQ(sum.scans, 1u);
  EXPECT_EQ(sum.masks, 3u);  // predicted instances 3, 12, 40

  // Semantic: class ids per point.
  const auto sem_gt = readInts(f.out / "semantic_label" / "gt" / "s_1.txt");
  const auto sem_pred = readInts(f.out / "semantic_label" / "pred" / "s_1.txt");
  ASSERT_EQ(sem_gt.size(), 380u);
  ASSERT_EQ(sem_pred.size(), 380u);
  EXPECT_EQ(sem_gt[0], 5);
  EXPECT_EQ(sem_pred[379], 5);
  // GT instance ids: 1000 * class + instance + 1; none -> 1000 * class.
  const auto ins_gt = readInts(f.out / "semantic_instance" / "gt" / "s_1.txt");
  ASSERT_EQ(ins_gt.size(), 380u);
  EXPECT_EQ(ins_gt[0], 5007);
  EXPECT_EQ(ins_gt[150], 7013);
  EXPECT_EQ(ins_gt[270], 2000);
  EXPECT_EQ(ins_gt[379], 0);
  EXPECT_EQ(readInts(f.out / "instance_transfer" / "gt" / "s_1.txt"), ins_gt);
  const auto tr_pred = readInts(f.out / "instance_transfer" / "pred" / "s_1.txt");
  EXPECT_EQ(tr_pred[0], 5004);
  EXPECT_EQ(tr_pred[270], 2041);
  // Mask list, ascending id, majority class, confidence 1.
  EXPECT_EQ(fs::readFile(f.out / "semantic_instance" / "pred" / "s_1.txt"),
            "pred_mask/s_1_3.txt 5 1.000000\npred_mask/s_1_12.txt 7 1.000000\npred_mask/s_1_40.txt 2 1.000000\n");
  const auto m3 = readInts(f.out / "semantic_instance" / "pred" / "pred_mask" / "s_1_3.txt");
  ASSERT_EQ(m3.size(), 380u);
  std::size_t ones = 0;
  for (std::size_t i = 0; i < m3.size(); ++i) {
    ones += m3[i] == 1;
    EXPECT_EQ(m3[i], (i < 150 || i >= 370) ? 1 : 0) << i;
  }
  EXPECT_EQ(ones, 160u);
  // Equivalences copied; changed ids listed.
  EXPECT_EQ(fs::readFile(f.out / "instance_transfer" / "equivalences" / "s_1.txt"), "6 | 12\n");
  EXPECT_EQ(readInts(f.out / "instance_transfer" / "changed" / "s_1.txt"), (std::vector<std::int64_t>{6}));
  EXPECT_FALSE(stdfs::exists(f.out / "semantic_label" / "gt" / "s_0.txt"));  // step 0 is not evaluated
}

TEST(Export, ExportedTextScoresLikeTheEvaluation) {
  // Decode the exported files back into per-point labels and score them: the result must equal
  // evaluateDataset on the PLY files.
  const Fixture f = makeFixture();
  exportEval(f.root, f.pred, f.out);
  const auto gt_ids = readInts(f.out / "semantic_instance" / "gt" / "s_1.txt");
  const auto pred_cls = readInts(f.out / "semantic_label" / "pred" / "s_1.txt");
  std::vector<std::int32_t> gc, gi, pc(pred_cls.begin(), pred_cls.end()), pi(gt_ids.size(), N);
  for (std::int64_t id : gt_ids) {
    gc.push_back(static_cast<std::int32_t>(id / 1000));
    gi.push_back(id % 1000 == 0 ? N : static_cast<std::int32_t>(id % 1000 - 1));
  }
  std::istringstream list(fs::readFile(f.out / "semantic_instance" / "pred" / "s_1.txt"));
  for (std::string mask, cls, conf; list >> mask >> cls >> conf;) {
    const std::string stem = stdfs::path(mask).stem().string();  // s_1_<id>
    const auto id = static_cast<std::int32_t>(std::stoi(stem.substr(stem.rfind('_') + 1)));
    const auto m = readInts(f.out / "semantic_instance" / "pred" / mask);
    for (std::size_t i = 0; i < m.size(); ++i)
      if (m[i]) pi[i] = id;
  }
  store::Equivalences eq;
  eq.groups = {{6, {12}}};
  std::vector<StepCounts> steps = {countStep({gc, gi, pc, pi, &eq, std::vector<std::int32_t>{6}}, "s", 1)};
  EXPECT_EQ(toJson(computeReport(steps)), toJson(evaluateDataset(f.root, f.pred)));
}

TEST(Export, RejectsInstanceIdsTheEncodingCannotHold) {
  Fixture f = makeFixture();
  f.p1.instance_id[0] = 999;
  io::writePly((f.pred / "s_1.ply").string(), f.p1);
  try {
    exportEval(f.root, f.pred, f.out);
    FAIL() << "no error";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find((f.pred / "s_1.ply").string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("999"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace rescan::eval
