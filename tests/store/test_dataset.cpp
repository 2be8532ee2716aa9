#include "engine/store/dataset.h"

#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "engine/core/error.h"
#include "tests/support/fixtures.h"

namespace rescan::store {
namespace {
namespace stdfs = std::filesystem;
using fixtures::contains;
using fixtures::ioErrorOf;
using fixtures::startsWith;

void writeText(const stdfs::path& p, const std::string& text) {
  stdfs::create_directories(p.parent_path());
  std::ofstream f(p, std::ios::binary);
  f << text;
}

// The PLY files are never opened by openDataset: an empty placeholder is enough.
void touch(const stdfs::path& p) { writeText(p, ""); }

stdfs::path gtDir(const stdfs::path& root, const std::string& scene) { return root / scene / "gt_segmentation"; }

void makeScene(const stdfs::path& root, const std::string& scene, int steps) {
  for (int k = 0; k < steps; ++k) touch(gtDir(root, scene) / (scene + "_" + std::to_string(k) + ".ply"));
}


TEST(Dataset, OrdersTwelveStepsNumerically) {
  const auto root = fixtures::freshDir();
  writeText(root / "scene_list.txt", "office\n");
  makeScene(root, "office", 12);
  const Dataset ds = openDataset(root);
  ASSERT_EQ(ds.scenes.size(), 1u);
  const Scene& s = ds.scenes[0];
  EXPECT_EQ(s.name, "office");
  EXPECT_EQ(s.dir, root / "office");
  ASSERT_EQ(s.steps.size(), 12u);
  for (int k = 0; k < 12; ++k) {
    EXPECT_EQ(s.steps[static_cast<std::size_t>(k)].k, k);
    EXPECT_EQ(s.steps[static_cast<std::size_t>(k)].ply.filename(), "office_" + std::to_string(k) + ".ply");
    EXPECT_FALSE(s.steps[static_cast<std::size_t>(k)].equivalences.has_value());
  }
  // Lexicographic order would put 10 and 11 right after 1.
  EXPECT_EQ(s.steps[9].ply.filename(), "office_9.ply");
  EXPECT_EQ(s.steps[10].ply.filename(), "office_10.ply");
  EXPECT_FALSE(s.truth.has_value());
  EXPECT_EQ(ds.classes, ClassTable::nyu40());
  EXPECT_EQ(ds.find("office"), &ds.scenes[0]);
  EXPECT_EQ(ds.find("kitchen"), nullptr);
}

TEST(Dataset, SceneListCrlfCommentsAndBlankLines) {
  const auto root = fixtures::freshDir();
  writeText(root / "scene_list.txt", "# scenes\r\n\r\nscene_b\r\n   \r\n  scene_a  # second\r\n#scene_c\r\n");
  makeScene(root, "scene_a", 2);
  makeScene(root, "scene_b", 3);
  const Dataset ds = openDataset(root);
  ASSERT_EQ(ds.scenes.size(), 2u);
  EXPECT_EQ(ds.scenes[0].name, "scene_b");  // list order, not alphabetical
  EXPECT_EQ(ds.scenes[1].name, "scene_a");
  EXPECT_EQ(ds.scenes[0].steps.size(), 3u);
  EXPECT_EQ(ds.scenes[1].steps.size(), 2u);
}

TEST(Dataset, IgnoresNonMatchingFilesAndFindsOptionalOnes) {
  const auto root = fixtures::freshDir();
  writeText(root / "scene_list.txt", "room_01\n");  // scene names may contain '_' and digits
  const auto gt = gtDir(root, "room_01");
  makeScene(root, "room_01", 3);
  touch(gt / "room_01_0_vh_clean.ply");
  touch(gt / "room_01_x.ply");
  touch(gt / "room_01_-1.ply");
  touch(gt / "room_01_.ply");
  touch(gt / "room_01_5.ply.bak");
  touch(gt / "other_7.ply");
  touch(gt / "room_01_1.txt.orig");
  stdfs::create_directories(gt / "room_01_3.ply");  // a folder, not a step file
  writeText(gt / "room_01_1.txt", "0 | 1\n");
  writeText(root / "room_01" / "truth.json", "{}");
  const Dataset ds = openDataset(root);
  const Scene& s = ds.scenes.at(0);
  ASSERT_EQ(s.steps.size(), 3u);
  EXPECT_FALSE(s.steps[0].equivalences.has_value());
  ASSERT_TRUE(s.steps[1].equivalences.has_value());
  EXPECT_EQ(*s.steps[1].equivalences, gt / "room_01_1.txt");
  EXPECT_FALSE(s.steps[2].equivalences.has_value());
  ASSERT_TRUE(s.truth.has_value());
  EXPECT_EQ(*s.truth, root / "room_01" / "truth.json");
}

TEST(Dataset, GapInStepsIsAnError) {
  const auto root = fixtures::freshDir();
  writeText(root / "scene_list.txt", "s\n");
  for (int k : {0, 1, 3}) touch(gtDir(root, "s") / ("s_" + std::to_string(k) + ".ply"));
  const std::string msg = ioErrorOf([&] { openDataset(root); });
  EXPECT_TRUE(startsWith(msg, gtDir(root, "s").string())) << msg;
  EXPECT_TRUE(contains(msg, "step 2 is missing")) << msg;
}

TEST(Dataset, MissingStepZeroIsAnError) {
  const auto root = fixtures::freshDir();
  writeText(root / "scene_list.txt", "s\n");
  for (int k : {1, 2}) touch(gtDir(root, "s") / ("s_" + std::to_string(k) + ".ply"));
  const std::string msg = ioErrorOf([&] { openDataset(root); });
  EXPECT_TRUE(contains(msg, "step 0 is missing")) << msg;
}

TEST(Dataset, DuplicateStepNumberIsAnError) {
  const auto root = fixtures::freshDir();
  writeText(root / "scene_list.txt", "s\n");
  makeScene(root, "s", 3);
  touch(gtDir(root, "s") / "s_01.ply");
  const std::string msg = ioErrorOf([&] { openDataset(root); });
  EXPECT_TRUE(startsWith(msg, gtDir(root, "s").string())) << msg;
  EXPECT_TRUE(contains(msg, "step 1 appears twice")) << msg;
  EXPECT_TRUE(contains(msg, "s_01.ply") && contains(msg, "s_1.ply")) << msg;
}

TEST(Dataset, HugeStepNumberIsAnError) {
  const auto root = fixtures::freshDir();
  writeText(root / "scene_list.txt", "s\n");
  makeScene(root, "s", 1);
  touch(gtDir(root, "s") / "s_99999999999999999999.ply");
  const std::string msg = ioErrorOf([&] { openDataset(root); });
  EXPECT_TRUE(contains(msg, "s_99999999999999999999.ply")) << msg;
}

TEST(Dataset, MissingPiecesAreErrorsNamingThePath) {
  const auto root = fixtures::freshDir();
  // No dataset folder at all.
  std::string msg = ioErrorOf([&] { openDataset(root / "nope"); });
  EXPECT_TRUE(startsWith(msg, (root / "nope").string())) << msg;
  // No scene list.
  msg = ioErrorOf([&] { openDataset(root); });
  EXPECT_TRUE(startsWith(msg, (root / "scene_list.txt").string())) << msg;
  // Empty scene list (only comments).
  writeText(root / "scene_list.txt", "# nothing\n\n");
  msg = ioErrorOf([&] { openDataset(root); });
  EXPECT_TRUE(startsWith(msg, (root / "scene_list.txt").string())) << msg;
  EXPECT_TRUE(contains(msg, "no scenes")) << msg;
  // Listed scene folder missing.
  writeText(root / "scene_list.txt", "a\nb\n");
  makeScene(root, "a", 1);
  msg = ioErrorOf([&] { openDataset(root); });
  EXPECT_TRUE(startsWith(msg, (root / "b").string())) << msg;
  EXPECT_TRUE(contains(msg, "scene_list.txt:2")) << msg;
  // gt_segmentation missing.
  stdfs::create_directories(root / "b");
  msg = ioErrorOf([&] { openDataset(root); });
  EXPECT_TRUE(startsWith(msg, gtDir(root, "b").string())) << msg;
  // No step files.
  stdfs::create_directories(gtDir(root, "b"));
  touch(gtDir(root, "b") / "b_final.ply");
  msg = ioErrorOf([&] { openDataset(root); });
  EXPECT_TRUE(startsWith(msg, gtDir(root, "b").string())) << msg;
  EXPECT_TRUE(contains(msg, "no step files")) << msg;
  // Now complete.
  touch(gtDir(root, "b") / "b_0.ply");
  EXPECT_EQ(openDataset(root).scenes.size(), 2u);
}

TEST(Dataset, DuplicateOrEscapingSceneNamesAreErrors) {
  const auto root = fixtures::freshDir();
  makeScene(root, "a", 1);
  writeText(root / "scene_list.txt", "a\n\na\n");
  std::string msg = ioErrorOf([&] { openDataset(root); });
  EXPECT_TRUE(startsWith(msg, (root / "scene_list.txt").string() + ":3:")) << msg;
  EXPECT_TRUE(contains(msg, "listed twice")) << msg;
  writeText(root / "scene_list.txt", "../a\n");
  msg = ioErrorOf([&] { openDataset(root); });
  EXPECT_TRUE(startsWith(msg, (root / "scene_list.txt").string() + ":1:")) << msg;
}

TEST(Dataset, ReadsClassFile) {
  const auto root = fixtures::freshDir();
  writeText(root / "scene_list.txt", "s\n");
  makeScene(root, "s", 1);
  writeText(root / "nyu40_classes.txt", "rsdb 1.0\nclass wall 1\nclass chair 5\nclass widget 77\n");
  const Dataset ds = openDataset(root);
  ASSERT_EQ(ds.classes.entries().size(), 3u);
  EXPECT_EQ(ds.classes.name(5), "chair");
  EXPECT_EQ(ds.classes.idOf("widget"), 77);
  EXPECT_EQ(ds.classes.color(1), ClassTable::nyu40().color(1));
  EXPECT_FALSE(ds.classes.contains(7));

  writeText(root / "nyu40_classes.txt", "class wall 1\nclass chair\n");
  const std::string msg = ioErrorOf([&] { openDataset(root); });
  EXPECT_TRUE(startsWith(msg, (root / "nyu40_classes.txt").string() + ":2")) << msg;
}

TEST(Equivalences, ParsesWhitespaceTolerantLines) {
  const std::string text = "  0 | 1 2\r\n\n3|4\n\t5  |   6\t7  8 \n   \n9 |\n10 | 10 11 11\n";
  const Equivalences eq = parseEquivalences(text, "f.txt");
  ASSERT_EQ(eq.groups.size(), 4u);  // 9 has no partner: not stored
  EXPECT_EQ(eq.groups.at(0), (std::vector<std::int32_t>{1, 2}));
  EXPECT_EQ(eq.groups.at(3), (std::vector<std::int32_t>{4}));
  EXPECT_EQ(eq.groups.at(5), (std::vector<std::int32_t>{6, 7, 8}));
  EXPECT_EQ(eq.groups.at(10), (std::vector<std::int32_t>{11}));  // base and repeats dropped
  EXPECT_FALSE(eq.groups.count(9));
  EXPECT_FALSE(eq.empty());
  EXPECT_TRUE(parseEquivalences("", "f.txt").empty());
  EXPECT_TRUE(parseEquivalences("\n\n  \n", "f.txt").empty());
}

TEST(Equivalences, MalformedLinesNameFileAndLine) {
  struct Case {
    std::string text;
    std::string line;  // expected "f.txt:<n>:"
    std::string says;
  };
  const Case cases[] = {
      {"0 | 1\n1 2\n", "f.txt:2:", "no '|'"},
      {"\n\nx | 1\n", "f.txt:3:", "'x'"},
      {"0 | 1 y\n", "f.txt:1:", "'y'"},
      {"-1 | 2\n", "f.txt:1:", "'-1'"},
      {"0 | -2\n", "f.txt:1:", "'-2'"},
      {"0 | 1\n0 | 2\n", "f.txt:2:", "listed twice"},
      {"0 1 | 2\n", "f.txt:1:", "exactly one base"},
      {"| 2\n", "f.txt:1:", "exactly one base"},
      {"0 | 1 | 2\n", "f.txt:1:", "'|'"},
      {"0 | 99999999999\n", "f.txt:1:", "99999999999"},
  };
  for (const auto& c : cases) {
    const std::string msg = ioErrorOf([&] { parseEquivalences(c.text, "f.txt"); });
    EXPECT_TRUE(startsWith(msg, c.line)) << c.text << " -> " << msg;
    EXPECT_TRUE(contains(msg, c.says)) << c.text << " -> " << msg;
  }
}

// Bytes from the file are echoed by the one quoting rule (text::quoted): escapes stay escapes, one line.
TEST(Equivalences, ControlBytesInALineAreEscaped) {
  const std::string msg = ioErrorOf([&] { parseEquivalences("\x1b]0;pwned\x07 1 2\n", "f.txt"); });
  EXPECT_TRUE(startsWith(msg, "f.txt:1:")) << msg;
  EXPECT_TRUE(contains(msg, "\\x1b]0;pwned\\x07")) << msg;
  EXPECT_EQ(msg.find('\x1b'), std::string::npos) << msg;
  EXPECT_EQ(msg.find('\x07'), std::string::npos) << msg;
}

// With SceneProblems::kRecord a broken scene is recorded and the others are read, so a batch can fail
// that scene alone; kThrow (the default) still refuses the whole dataset.
TEST(Dataset, RecordModeKeepsTheOtherScenes) {
  const auto root = fixtures::freshDir();
  makeScene(root, "good", 2);
  makeScene(root, "gap", 1);
  touch(gtDir(root, "gap") / "gap_2.ply");
  writeText(root / "scene_list.txt", "good\nmissing\ngap\n");
  EXPECT_TRUE(contains(ioErrorOf([&] { openDataset(root); }), "scene folder is missing"));
  const Dataset ds = openDataset(root, SceneProblems::kRecord);
  ASSERT_EQ(ds.scenes.size(), 3u);
  EXPECT_TRUE(ds.scenes[0].problem.empty());
  EXPECT_EQ(ds.scenes[0].steps.size(), 2u);
  EXPECT_TRUE(contains(ds.scenes[1].problem, "scene folder is missing")) << ds.scenes[1].problem;
  EXPECT_TRUE(ds.scenes[1].steps.empty());
  EXPECT_TRUE(contains(ds.scenes[2].problem, "step 1 is missing")) << ds.scenes[2].problem;
}

TEST(Equivalences, LoadsFromFile) {
  const auto root = fixtures::freshDir();
  writeText(root / "s_1.txt", "2 | 3\n");
  const Equivalences eq = loadEquivalences(root / "s_1.txt");
  EXPECT_EQ(eq.groups.at(2), (std::vector<std::int32_t>{3}));
  const std::string msg = ioErrorOf([&] { loadEquivalences(root / "missing.txt"); });
  EXPECT_TRUE(startsWith(msg, (root / "missing.txt").string())) << msg;
  writeText(root / "bad.txt", "2 3\n");
  const std::string bad = ioErrorOf([&] { loadEquivalences(root / "bad.txt"); });
  EXPECT_TRUE(startsWith(bad, (root / "bad.txt").string() + ":1:")) << bad;
}

}  // namespace
}  // namespace rescan::store
