// The written benchmark: the Rescan dataset layout exactly, truth.json consistent with the PLY files,
// equivalence files, determinism to the byte; the own-scan layouts (ScanNet, 3RScan) of the same scans.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "engine/core/class_table.h"
#include "engine/core/error.h"
#include "engine/core/fs.h"
#include "engine/io/ply.h"
#include "engine/store/dataset.h"
#include "engine/synth/dataset_writer.h"
#include "tests/support/fixtures.h"

namespace rescan::synth {
namespace {

namespace stdfs = std::filesystem;

struct Written {
  stdfs::path root;
  DatasetSummary summary;
};

const Written& tinyDataset() {
  static const Written w = [] {
    Written r;
    r.root = fixtures::sharedDir("tiny_dataset_shared");
    DatasetParams p;
    p.out = r.root;
    p.preset = Preset::kTiny;
    p.seed = 7;
    r.summary = writeDataset(p);
    return r;
  }();
  return w;
}

std::vector<stdfs::path> filesUnder(const stdfs::path& root) {
  std::vector<stdfs::path> out;
  for (const auto& e : stdfs::recursive_directory_iterator(root))
    if (e.is_regular_file()) out.push_back(stdfs::relative(e.path(), root));
  std::sort(out.begin(), out.end());
  return out;
}

TEST(Dataset, HasTheRescanLayout) {
  const Written& w = tinyDataset();
  const store::Dataset d = store::openDataset(w.root);
  ASSERT_EQ(d.scenes.size(), 1u);
  EXPECT_EQ(d.scenes[0].name, "synth_tiny_000");
  ASSERT_EQ(d.scenes[0].steps.size(), 3u);
  ASSERT_TRUE(d.scenes[0].truth.has_value());
  EXPECT_EQ(d.classes, ClassTable::nyu40());
  for (const auto& st : d.scenes[0].steps) {
    EXPECT_EQ(st.ply.filename(), "synth_tiny_000_" + std::to_string(st.k) + ".ply");
    EXPECT_TRUE(st.equivalences.has_value());
  }
  EXPECT_EQ(fs::readFile(w.root / "scene_list.txt"), "synth_tiny_000\n");
  EXPECT_EQ(w.summary.scans, 3u);
  // the files are the reference PLY layout, binary little endian
  const auto header = io::parsePlyHeader(fs::readFile(d.scenes[0].steps[0].ply), "x");
  EXPECT_EQ(header.format, io::PlyFormat::kBinaryLittleEndian);
  const auto* v = header.find("vertex");
  ASSERT_NE(v, nullptr);
  std::vector<std::string> names;
  for (const auto& p : v->properties) names.push_back(p.name + ":" + p.type);
  EXPECT_EQ(names, (std::vector<std::string>{"x:float", "y:float", "z:float", "nx:float", "ny:float", "nz:float", "red:uchar", "green:uchar",
                                              "blue:uchar", "radius:float", "class_idx:int", "instance_idx:int"}));
}

// The own-scan layouts hold the same scans as the Rescan layout, as a user's captures come: at the named
// paths, Z-up, without normals or radii, the labels under ScanNet's or 3RScan's names with objectId one up
// (0 = none), and every later scan moved by its capture offset (a real turn and shift; the first scan not).
TEST(Dataset, OwnScanLayoutsHoldTheSameScansAsACaptureWould) {
  const Written& w = tinyDataset();
  const store::Dataset d = store::openDataset(w.root);
  for (const auto layout : {FileLayout::kScanNet, FileLayout::k3RScan}) {
    const stdfs::path root = fixtures::freshDir(layout == FileLayout::kScanNet ? "scannet" : "3rscan");
    DatasetParams p;
    p.out = root;
    p.preset = Preset::kTiny;
    p.seed = 7;
    p.layout = layout;
    writeDataset(p);
    EXPECT_FALSE(stdfs::exists(root / "scene_list.txt"));  // not a Rescan dataset
    for (int k = 0; k < 3; ++k) {
      const std::string kk = "0" + std::to_string(k);
      const stdfs::path file = layout == FileLayout::kScanNet
                                   ? root / ("scene0000_" + kk) / ("scene0000_" + kk + "_vh_clean_2.labels.ply")
                                   : root / "synth_tiny_000" / ("scan_" + std::to_string(k)) / "labels.instances.annotated.v2.ply";
      ASSERT_TRUE(stdfs::is_regular_file(file)) << file;
      const io::PlyData own = io::readPly(file.string(), {.frame = {.z_up = true, .scale = 1.0}, .require_labels = true});
      EXPECT_EQ(own.label_names.class_property, layout == FileLayout::kScanNet ? "label" : "NYU40");
      EXPECT_EQ(own.label_names.instance_property, "objectId");
      const PointCloud& c = own.mesh.vertices;
      EXPECT_FALSE(c.hasNormals());
      EXPECT_TRUE(c.radius.empty());
      const PointCloud ref = io::readPointCloud(d.scenes[0].steps[static_cast<std::size_t>(k)].ply.string());
      ASSERT_EQ(c.size(), ref.size());
      EXPECT_EQ(c.class_id, ref.class_id);
      const Pose capture = captureOffset(7, 0, k);
      EXPECT_EQ(k == 0, capture.t.norm() < 1e-9) << k;
      if (k > 0) {
        EXPECT_GT(capture.t.norm(), 0.05) << "a capture moves the scan";
      }
      float worst = 0.f;
      for (std::size_t i = 0; i < c.size(); ++i) {
        worst = std::max(worst, (capture.apply(ref.positions[i]) - c.positions[i]).norm());
        ASSERT_EQ(c.instance_id[i], ref.instance_id[i] == kNoInstance ? kNoInstance : ref.instance_id[i] + 1) << i;
      }
      EXPECT_LT(worst, 1e-5f) << file;
    }
  }
  EXPECT_EQ(parseLayout("3rscan"), FileLayout::k3RScan);
  EXPECT_THROW(parseLayout("scannet2"), InvalidArgument);
}

TEST(Dataset, TruthMatchesTheScans) {
  const Written& w = tinyDataset();
  const store::Dataset d = store::openDataset(w.root);
  const auto truth = nlohmann::json::parse(fs::readFile(*d.scenes[0].truth));
  EXPECT_EQ(truth["format"], "rescan-truth");
  EXPECT_EQ(truth["version"], 1);
  EXPECT_EQ(truth["scene"], "synth_tiny_000");
  EXPECT_EQ(truth["preset"], "tiny");
  EXPECT_EQ(truth["seed"], 7);
  ASSERT_EQ(truth["steps"].size(), 3u);
  std::map<std::int32_t, std::pair<std::int32_t, std::string>> identity;  // instance -> (class, template), all steps
  std::set<std::int32_t> moved_total;
  for (const auto& st : d.scenes[0].steps) {
    const auto& js = truth["steps"][static_cast<std::size_t>(st.k)];
    EXPECT_EQ(js["k"], st.k);
    const PointCloud c = io::readPointCloud(st.ply.string());
    ASSERT_GT(c.size(), 20000u);
    EXPECT_LT(c.size(), 200000u);
    EXPECT_EQ(js["points"], c.size());
    std::map<std::int32_t, std::int32_t> cls;
    for (const auto& o : js["objects"]) {
      const std::int32_t id = o["instance"];
      cls[id] = o["class"];
      EXPECT_LT(id, 255);
      EXPECT_EQ(o["pose"].size(), 16u);
      // same instance id -> same class and template in every step
      auto [it, fresh] = identity.emplace(id, std::make_pair(o["class"].get<std::int32_t>(), o["template"].get<std::string>()));
      if (!fresh) {
        EXPECT_EQ(it->second.first, o["class"]);
        EXPECT_EQ(it->second.second, o["template"]);
      }
    }
    std::map<std::int32_t, std::size_t> seen;
    for (std::size_t i = 0; i < c.size(); ++i) {
      ASSERT_TRUE(cls.count(c.instance_id[i])) << "point of an absent instance " << c.instance_id[i];
      EXPECT_EQ(c.class_id[i], cls[c.instance_id[i]]);
      ++seen[c.instance_id[i]];
    }
    EXPECT_GE(seen.size(), cls.size() - 3) << "nearly every object is seen";
    // equivalence lines: exactly the present instances sharing a template
    const store::Equivalences eq = store::loadEquivalences(*st.equivalences);
    std::map<std::string, std::vector<std::int32_t>> by_template;
    for (const auto& o : js["objects"]) by_template[o["template"]].push_back(o["instance"]);
    std::size_t expected_lines = 0;
    for (const auto& [t, ids] : by_template)
      if (ids.size() > 1)
        for (std::int32_t id : ids) {
          ++expected_lines;
          ASSERT_TRUE(eq.groups.count(id)) << id;
          std::vector<std::int32_t> others;
          for (std::int32_t o : ids)
            if (o != id) others.push_back(o);
          std::vector<std::int32_t> got = eq.groups.at(id);
          std::sort(got.begin(), got.end());
          EXPECT_EQ(got, others);
        }
    EXPECT_EQ(eq.groups.size(), expected_lines);
    if (st.k > 0) {
      EXPECT_FALSE(js["changes"].empty());
      for (const auto& i : js["changed_since_0"]) moved_total.insert(i.get<std::int32_t>());
    }
  }
  EXPECT_FALSE(moved_total.empty());
  EXPECT_GE(identity.size(), 15u);
}

TEST(Dataset, SameSeedSameBytesOnAnyThreadCount) {
  const Written& w = tinyDataset();
  const stdfs::path again = fixtures::freshDir("again");
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    DatasetParams p;
    p.out = again;
    p.preset = Preset::kTiny;
    p.seed = 7;
    writeDataset(p);
  }
  const auto files = filesUnder(w.root);
  ASSERT_EQ(files, filesUnder(again));
  EXPECT_EQ(files.size(), 2u + 1u + 6u);  // scene_list, classes, truth, 3 x (ply + txt)
  for (const auto& f : files) EXPECT_TRUE(fs::readFile(w.root / f) == fs::readFile(again / f)) << f;
}

TEST(Dataset, PresetsAndNames) {
  EXPECT_EQ(parsePreset("paper"), Preset::kPaper);
  EXPECT_THROW(parsePreset("huge"), InvalidArgument);
  EXPECT_EQ(sceneName(Preset::kPaper, 12), "synth_paper_012");
  int scans = 0;
  for (int i = 0; i < presetSceneCount(Preset::kPaper); ++i) {
    const int k = presetSteps(Preset::kPaper, i);
    EXPECT_GE(k, 3);
    EXPECT_LE(k, 5);
    scans += k;
  }
  EXPECT_EQ(presetSceneCount(Preset::kPaper), 13);
  EXPECT_EQ(scans, 45);
  EXPECT_EQ(ClassTable::parse(classListText(), "nyu40_classes.txt"), ClassTable::nyu40());
  DatasetParams p;
  EXPECT_THROW(writeDataset(p), InvalidArgument);  // no output folder
}

}  // namespace
}  // namespace rescan::synth
