// The pipeline commands as a user runs them: a batch killed (SIGKILL) part-way and started again gives the
// same files as an uninterrupted one, on another thread count too; `rescan step` writes its segmented scan,
// record and model; `rescan ablate` rejects an unknown row naming it; a dataset in another frame (Z-up, another
// unit) given with --up / --scale gives the same labels, written back in its own frame; two shards of a batch
// share one folder and `rescan report` merges their reports; `rescan step` registers a turned scan
// (written in its own frame, or the model's with --frame model), or takes it as it is with --no-register, and
// refuses one without walls naming it.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <thread>

#include "engine/core/fs.h"
#include "engine/io/ply.h"
#include "engine/store/dataset.h"
#include "engine/store/model_store.h"
#include "engine/synth/dataset_writer.h"
#include "tests/cli/cli_support.h"
#include "tests/support/fixtures.h"

using namespace rescan;
using cli_support::CmdResult;
using cli_support::rescanCmd;
using cli_support::slurp;
namespace stdfs = std::filesystem;

namespace {

// A step record without what depends on the clock or the device.
nlohmann::json timeless(const stdfs::path& record) {
  nlohmann::json j = nlohmann::json::parse(slurp(record));
  j.erase("stages");
  j.erase("seconds");
  j.erase("device");
  return j;
}

// <out>/<scene>/<what>/<scene>_<k><ext>: a file of a run's output.
stdfs::path pipelinePath(const stdfs::path& out, const std::string& scene, const std::string& what, std::size_t k, const std::string& ext) {
  return out / scene / what / (scene + "_" + std::to_string(k) + ext);
}

}  // namespace

TEST(CliPipeline, KilledBatchRestartsToTheSameOutputs) {
  const auto dir = fixtures::freshDir("kill");
  synth::writeDataset({.out = dir / "data", .preset = synth::Preset::kTiny, .seed = 3});
  const store::Dataset ds = store::openDataset(dir / "data");
  const std::string scene = ds.scenes.at(0).name;
  const int last = static_cast<int>(ds.scenes[0].steps.size()) - 1;
  ASSERT_GE(last, 2);
  const std::string common = "-q --device cpu batch " + (dir / "data").string() + " --no-eval --no-pictures --iterations 4000";

  const CmdResult ref = rescanCmd(common + " --out " + (dir / "ref").string(), dir);
  ASSERT_EQ(ref.code, 0) << ref.err;

  // Start the same batch (with progress lines) and kill it as soon as the last step starts, i.e. once
  // step 1 is completely written.
  const stdfs::path run = dir / "run";
  std::string loud = common;
  loud.erase(0, 3);  // without -q
  const pid_t pid = cli_support::rescanStart(loud + " --out " + run.string(), dir / "killed.log");
  ASSERT_GT(pid, 0);
  const std::string started = scene + " step " + std::to_string(last) + "/" + std::to_string(last) + ": propose";
  bool seen = false;
  for (int i = 0; i < 60000 && !seen; ++i) {  // at most 10 minutes
    seen = slurp(dir / "killed.log").find(started) != std::string::npos;
    if (!seen) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  kill(pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(seen) << slurp(dir / "killed.log");
  ASSERT_TRUE(WIFSIGNALED(status)) << "the batch finished before it could be killed";
  const stdfs::path last_pred = run / scene / "predictions" / (scene + "_" + std::to_string(last) + ".ply");
  EXPECT_FALSE(stdfs::exists(last_pred));

  // Started again, on one thread: the finished step is recognised, the rest computed.
  const CmdResult again = rescanCmd("-j 1 " + common + " --out " + run.string(), dir);
  ASSERT_EQ(again.code, 0) << again.err;
  EXPECT_NE(again.out.find(scene), std::string::npos) << again.out;
  for (int k = 0; k <= last; ++k) {
    const std::string name = scene + "_" + std::to_string(k);
    EXPECT_EQ(slurp(run / scene / "predictions" / (name + ".ply")), slurp(dir / "ref" / scene / "predictions" / (name + ".ply")))
        << "prediction of step " << k << " differs";
    if (k > 0) {
      EXPECT_EQ(timeless(run / scene / "steps" / (name + ".json")), timeless(dir / "ref" / scene / "steps" / (name + ".json")))
          << "record of step " << k << " differs";
    }
  }
  EXPECT_EQ(slurp(run / scene / "model" / "model.json"), slurp(dir / "ref" / scene / "model" / "model.json"));
  const auto report = nlohmann::json::parse(slurp(run / "report.json"));
  ASSERT_EQ(report["scenes"].size(), 1u);
  EXPECT_EQ(report["scenes"][0]["resumed_steps"], 1);
}

TEST(CliPipeline, StepWritesSegmentedScanRecordAndModel) {
  const auto dir = fixtures::freshDir("step");
  synth::writeDataset({.out = dir / "data", .preset = synth::Preset::kTiny, .seed = 2});
  const store::Dataset ds = store::openDataset(dir / "data");
  const auto& steps = ds.scenes.at(0).steps;
  const CmdResult init = rescanCmd("-q init " + steps.at(0).ply.string() + " --out " + (dir / "m0").string(), dir);
  ASSERT_EQ(init.code, 0) << init.err;
  const CmdResult r = rescanCmd("-q --device cpu step --model " + (dir / "m0").string() + " --scan " + steps.at(1).ply.string() +
                                    " --previous " + steps.at(0).ply.string() + " --out " + (dir / "s1").string() +
                                    " --no-pictures --iterations 4000",
                                dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("rescan step 1 on cpu"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("moved"), std::string::npos) << r.out;
  const PointCloud seg = io::readPointCloud((dir / "s1" / "segmented.ply").string(), {.require_labels = true});
  EXPECT_EQ(seg.size(), io::readPointCloud(steps.at(1).ply.string()).size());
  const auto rec = nlohmann::json::parse(slurp(dir / "s1" / "step.json"));
  EXPECT_EQ(rec["k"], 1);
  EXPECT_FALSE(rec["changes"].empty());
  EXPECT_EQ(store::loadModel(dir / "s1" / "model").arrangements.size(), 2u);
  EXPECT_FALSE(stdfs::exists(dir / "s1" / "pictures"));

  // A second step chains from the first one's folder (the previous scan is found beside the model).
  const CmdResult r2 = rescanCmd("-q --device cpu step --model " + (dir / "s1" / "model").string() + " --scan " +
                                     steps.at(2).ply.string() + " --out " + (dir / "s2").string() + " --no-pictures --iterations 4000",
                                 dir);
  ASSERT_EQ(r2.code, 0) << r2.err;
  EXPECT_EQ(store::loadModel(dir / "s2" / "model").arrangements.size(), 3u);

  const CmdResult bad = rescanCmd("-q step --model " + (dir / "m0").string() + " --scan " + steps.at(1).ply.string() +
                                      " --out " + (dir / "s3").string() + " --picture-size 10x10",
                                  dir);
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("picture-size"), std::string::npos) << bad.err;
}

// --ply-names input: a scan naming its labels NYU40 / objectId (3RScan) is segmented under those names,
// the same labels as under the engine's default names.
TEST(CliPipeline, StepWritesTheInputsLabelNamesWhenAsked) {
  const auto dir = fixtures::freshDir("step_names");
  synth::writeDataset({.out = dir / "data", .preset = synth::Preset::kTiny, .seed = 2});
  const store::Dataset ds = store::openDataset(dir / "data");
  const auto& steps = ds.scenes.at(0).steps;
  // Both scans as 3RScan writes them: objects numbered from 1 (objectId 0 = none).
  auto asRio = [&](const stdfs::path& from, const std::string& to) {
    PointCloud c = io::readPointCloud(from.string());
    for (auto& id : c.instance_id)
      if (id != kNoInstance) ++id;
    io::writePly(to, c, {.label_names = {"NYU40", "objectId"}});
  };
  const std::string first = (dir / "scan_0.ply").string(), scan = (dir / "scan_1.ply").string();
  asRio(steps.at(0).ply, first);
  asRio(steps.at(1).ply, scan);
  const CmdResult init = rescanCmd("-q init " + first + " --out " + (dir / "m0").string(), dir);
  ASSERT_EQ(init.code, 0) << init.err;
  const std::string common = "-q --device cpu step --model " + (dir / "m0").string() + " --scan " + scan + " --previous " +
                             first + " --no-pictures --iterations 4000 --out ";
  const CmdResult named = rescanCmd(common + (dir / "named").string() + " --ply-names input", dir);
  ASSERT_EQ(named.code, 0) << named.err;
  const CmdResult plain = rescanCmd(common + (dir / "plain").string(), dir);
  ASSERT_EQ(plain.code, 0) << plain.err;
  const io::PlyData a = io::readPly((dir / "named" / "segmented.ply").string(), {.require_labels = true});
  const io::PlyData b = io::readPly((dir / "plain" / "segmented.ply").string(), {.require_labels = true});
  EXPECT_EQ(a.label_names.class_property, "NYU40");
  EXPECT_EQ(a.label_names.instance_property, "objectId");
  EXPECT_EQ(b.label_names.class_property, "class_idx");
  EXPECT_EQ(b.label_names.instance_property, "instance_idx");
  EXPECT_EQ(a.mesh.vertices.class_id, b.mesh.vertices.class_id);
  EXPECT_EQ(a.mesh.vertices.instance_id, b.mesh.vertices.instance_id);
  const CmdResult bad = rescanCmd(common + (dir / "bad").string() + " --ply-names scannet", dir);
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("ply-names"), std::string::npos) << bad.err;
}

TEST(CliPipeline, StepRegistersATurnedScanUnlessToldNotTo) {
  const auto dir = fixtures::freshDir("register");
  synth::writeDataset({.out = dir / "data", .preset = synth::Preset::kTiny, .seed = 2});
  const store::Dataset ds = store::openDataset(dir / "data");
  const auto& steps = ds.scenes.at(0).steps;
  ASSERT_EQ(rescanCmd("-q init " + steps.at(0).ply.string() + " --out " + (dir / "m0").string(), dir).code, 0);
  // Step 1 turned by 30 degrees about +Y and shifted 1.2 m; and its floor alone (nothing fixes the yaw).
  const PointCloud aligned = io::readPointCloud(steps.at(1).ply.string());
  const PointCloud turned = transformed(aligned, Pose::floor(1.2, 0.0, 30.0 * 3.14159265358979 / 180.0));
  io::writePly((dir / "turned.ply").string(), turned);
  PointCloud floor_only;
  const Aabb box = bounds(aligned);
  for (std::size_t i = 0; i < aligned.size(); ++i)
    if (aligned.positions[i].y() < box.min.y() + 0.3f) floor_only.appendFrom(aligned, i);
  io::writePly((dir / "floor_only.ply").string(), floor_only);
  auto step = [&](const std::string& scan, const std::string& out, const std::string& flags) {
    return rescanCmd("-q --device cpu step --model " + (dir / "m0").string() + " --scan " + (dir / scan).string() +
                         " --previous " + steps.at(0).ply.string() + " --out " + (dir / out).string() +
                         " --no-pictures --iterations 2000 " + flags,
                     dir);
  };
  const CmdResult r = step("turned.ply", "s", "");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("registered: turned -30.0 deg, shifted 1.20 m"), std::string::npos) << r.out;
  const auto rec = nlohmann::json::parse(slurp(dir / "s" / "step.json"));
  EXPECT_TRUE(rec["registration"]["applied"].get<bool>());
  EXPECT_NEAR(rec["registration"]["yaw_deg"].get<double>(), -30.0, 0.1);
  EXPECT_EQ(rec["frame"], "scan");
  const PointCloud seg = io::readPointCloud((dir / "s" / "segmented.ply").string(), {.require_labels = true});
  EXPECT_EQ(seg.positions, turned.positions);  // the scan's own frame by default

  const CmdResult m = step("turned.ply", "m", "--frame model --no-fusion");
  ASSERT_EQ(m.code, 0) << m.err;
  const PointCloud segm = io::readPointCloud((dir / "m" / "segmented.ply").string(), {.require_labels = true});
  ASSERT_EQ(segm.size(), aligned.size());
  double worst = 0.0;  // back in the model's frame, where the aligned scan is
  for (std::size_t i = 0; i < aligned.size(); i += 37) worst = std::max(worst, double((segm.positions[i] - aligned.positions[i]).norm()));
  EXPECT_LT(worst, 0.01);
  EXPECT_EQ(nlohmann::json::parse(slurp(dir / "m" / "step.json"))["frame"], "model");

  const CmdResult n = step("turned.ply", "n", "--no-register --no-fusion");
  ASSERT_EQ(n.code, 0) << n.err;
  const auto nrec = nlohmann::json::parse(slurp(dir / "n" / "step.json"));
  EXPECT_FALSE(nrec["registration"]["enabled"].get<bool>());
  const PointCloud segn = io::readPointCloud((dir / "n" / "segmented.ply").string(), {.require_labels = true});
  EXPECT_EQ(segn.positions, turned.positions);

  const CmdResult bad = step("floor_only.ply", "f", "");
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("floor_only.ply: cannot register the scan to the model: nothing fixes the yaw"), std::string::npos)
      << bad.err;
}

TEST(CliPipeline, AblateRejectsAnUnknownRow) {
  const auto dir = fixtures::freshDir("ablate");
  synth::writeDataset({.out = dir / "data", .preset = synth::Preset::kTiny, .seed = 2});
  const CmdResult r =
      rescanCmd("-q ablate " + (dir / "data").string() + " --out " + (dir / "out").string() + " --row no-colour", dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("no-colour"), std::string::npos) << r.err;
  EXPECT_EQ(cli_support::lines(r.err), 1) << r.err;
}

TEST(CliPipeline, BatchReadsAndWritesInTheScansFrame) {
  const auto dir = fixtures::freshDir("frame");
  synth::writeDataset({.out = dir / "data", .preset = synth::Preset::kTiny, .seed = 2});
  // The same dataset Z-up, in units of 2^-10 m (a power of two, so that reading it back with --scale gives
  // exactly the original coordinates and the labels must be identical; to the room check it is millimetres).
  const double unit = 1.0 / 1024.0;
  const io::ScanFrame frame{.z_up = true, .scale = unit};
  stdfs::copy(dir / "data", dir / "zmm", stdfs::copy_options::recursive);
  const store::Dataset ds = store::openDataset(dir / "zmm");
  const std::string scene = ds.scenes.at(0).name;
  for (const auto& st : ds.scenes[0].steps)
    io::writePly(st.ply.string(), io::readPointCloud(st.ply.string()), {.frame = frame});

  const std::string common = "-q --device cpu batch --no-pictures --iterations 4000 ";
  const CmdResult ref = rescanCmd(common + (dir / "data").string() + " --out " + (dir / "ref").string(), dir);
  ASSERT_EQ(ref.code, 0) << ref.err;
  const CmdResult zmm = rescanCmd(common + (dir / "zmm").string() + " --up z --scale 0.0009765625 --out " +
                                      (dir / "out").string(), dir);
  ASSERT_EQ(zmm.code, 0) << zmm.err;

  for (std::size_t k = 0; k < ds.scenes[0].steps.size(); ++k) {
    const std::string name = scene + "_" + std::to_string(k) + ".ply";
    const PointCloud a = io::readPointCloud((dir / "ref" / scene / "predictions" / name).string(), {.require_labels = true});
    const PointCloud b = io::readPointCloud((dir / "out" / scene / "predictions" / name).string(), {.require_labels = true});
    const PointCloud input = io::readPointCloud(ds.scenes[0].steps[k].ply.string());
    ASSERT_EQ(a.size(), b.size());
    EXPECT_EQ(a.class_id, b.class_id) << "step " << k;
    EXPECT_EQ(a.instance_id, b.instance_id) << "step " << k;
    EXPECT_EQ(b.positions, input.positions) << "step " << k << ": the prediction is not in the input's frame";
  }
  const auto ra = nlohmann::json::parse(slurp(dir / "ref" / "report.json"));
  const auto rb = nlohmann::json::parse(slurp(dir / "out" / "report.json"));
  ASSERT_TRUE(ra.contains("overall") && ra.contains("baseline_overall"));
  EXPECT_EQ(ra["overall"], rb["overall"]);
  EXPECT_EQ(ra["baseline_overall"], rb["baseline_overall"]);

  // Without the options the scans do not look like a room in metres: the scene fails, saying why.
  const CmdResult plain = rescanCmd(common + (dir / "zmm").string() + " --out " + (dir / "plain").string(), dir);
  EXPECT_EQ(plain.code, 3) << plain.err;
  EXPECT_NE(plain.out.find("--scale"), std::string::npos) << plain.out;
}

// `rescan track` on a user's own files: the tiny scene's scans rotated to Z-up under names that follow no
// dataset layout (a space, upper case, no step number) give exactly the labels, records and change report
// of `rescan run` on the dataset (one pipeline: runScene), written back Z-up; a missing scan is named.
TEST(CliPipeline, TrackSegmentsOwnScansAsRunDoes) {
  const auto dir = fixtures::freshDir("track");
  synth::writeDataset({.out = dir / "data", .preset = synth::Preset::kTiny, .seed = 2});
  const store::Dataset ds = store::openDataset(dir / "data");
  const store::Scene& scene = ds.scenes.at(0);
  const std::vector<std::string> names = {"first scan (labelled).ply", "Later.PLY", "z.again.ply"};
  ASSERT_EQ(scene.steps.size(), names.size());
  stdfs::create_directories(dir / "mine");
  std::string files;
  for (std::size_t k = 0; k < names.size(); ++k) {
    io::writePly((dir / "mine" / names[k]).string(), io::readPointCloud(scene.steps[k].ply.string()), {.frame = {.z_up = true, .scale = 1.0}});
    files.append(1, '\'').append((dir / "mine" / names[k]).string()).append("' ");
  }
  const std::string common = "-q --device cpu --threads 2 ";
  const std::string opts = " --no-pictures --iterations 4000";
  const CmdResult ref = rescanCmd(common + "run " + (dir / "data").string() + " " + scene.name + " --no-eval --out " +
                                      (dir / "ref").string() + opts, dir);
  ASSERT_EQ(ref.code, 0) << ref.err;
  // --classes names the classes: the dataset's table with chairs called seats.
  std::string table = slurp(dir / "data" / "nyu40_classes.txt");
  ASSERT_NE(table.find("class chair 5"), std::string::npos);
  table.replace(table.find("class chair 5"), 13, "class seat 5");
  fs::writeFileAtomic(dir / "mine" / "classes.txt", table);
  const CmdResult track = rescanCmd(common + "track " + files + "--up z --name room --classes " + (dir / "mine" / "classes.txt").string() +
                                        " --out " + (dir / "out").string() + opts, dir);
  ASSERT_EQ(track.code, 0) << track.err;
  EXPECT_NE(track.out.find("Later.PLY"), std::string::npos) << track.out;

  for (std::size_t k = 0; k < names.size(); ++k) {
    const PointCloud a = io::readPointCloud(pipelinePath(dir / "ref", scene.name, "predictions", k, ".ply").string(), {.require_labels = true});
    const PointCloud b = io::readPointCloud(pipelinePath(dir / "out", "room", "predictions", k, ".ply").string(), {.require_labels = true});
    const PointCloud input = io::readPointCloud((dir / "mine" / names[k]).string());
    ASSERT_EQ(a.size(), b.size());
    EXPECT_EQ(a.class_id, b.class_id) << "step " << k;
    EXPECT_EQ(a.instance_id, b.instance_id) << "step " << k;
    EXPECT_EQ(b.positions, input.positions) << "step " << k << ": the prediction is not in the input's frame (Z-up)";
    if (k == 0) continue;
    nlohmann::json ra = timeless(pipelinePath(dir / "ref", scene.name, "steps", k, ".json"));
    nlohmann::json rb = timeless(pipelinePath(dir / "out", "room", "steps", k, ".json"));
    std::size_t seats = 0;
    for (auto* r : {&ra, &rb})
      for (auto& c : (*r)["changes"]) {
        if (r == &rb && c["class"] == 5) seats += c["class_name"] == "seat";
        c.erase("class_name");
      }
    EXPECT_EQ(ra["changes"], rb["changes"]) << "step " << k;
    EXPECT_GT(seats, 0u) << "step " << k << ": the tiny room has chairs, named by --classes";
    EXPECT_EQ(rb["scan"], (dir / "mine" / names[k]).string());
    for (const auto& c : rb["changes"]) {
      EXPECT_EQ(c.contains("from"), c["change"] != "appeared") << c.dump();
      EXPECT_EQ(c.contains("to"), c["change"] != "disappeared") << c.dump();
    }
  }

  std::string first = "'";
  first.append((dir / "mine" / names[0]).string()).append("' ");
  const CmdResult missing = rescanCmd(common + "track " + first + (dir / "nope.ply").string() + " --out " + (dir / "out2").string(), dir);
  EXPECT_EQ(missing.code, 2);
  EXPECT_NE(missing.err.find("nope.ply"), std::string::npos) << missing.err;
  EXPECT_NE(missing.err.find("no such file"), std::string::npos) << missing.err;
}

// The README's "Your own scans" block, run as written (the binary's path for build/rescan) in an empty
// folder: ScanNet- and 3RScan-style sequences, Z-up, without normals, every later scan turned and shifted,
// tracked from the first scan's labels. The predictions are in each file's own frame, under the input's
// label names with --ply-names input, and carry the ids the files' own labels give the same objects (the
// synthetic files keep their truth on every scan) on most points: registration found each capture.
TEST(CliPipeline, ReadmeOwnScansRunsAsWritten) {
  const std::string readme = slurp(stdfs::path(RESCAN_SOURCE_DIR) / "README.md");
  const std::size_t mark = readme.find("<!-- own-scans:");
  ASSERT_NE(mark, std::string::npos) << "README.md has no own-scans block";
  const std::size_t begin = readme.find("```sh\n", mark), end = readme.find("```\n", begin + 6);
  ASSERT_TRUE(begin != std::string::npos && end != std::string::npos);
  std::string script = readme.substr(begin + 6, end - begin - 6);
  for (std::size_t at = 0; (at = script.find("build/rescan", at)) != std::string::npos;)
    script.replace(at, 12, RESCAN_BINARY), at += std::string(RESCAN_BINARY).size();
  const auto dir = fixtures::freshDir("readme_own");
  fs::writeFileAtomic(dir / "own.sh", "set -e\n" + script);
  // The block draws pictures (Vulkan's graphics path): under the sanitizer build LeakSanitizer is off for
  // these processes only, as for the NO_LEAK_CHECK tests (cmake/RescanWarnings.cmake: lavapipe leaks 112
  // bytes a graphics pipeline); ASan and UBSan stay on. Later ASAN_OPTIONS entries override earlier ones.
  const std::string cmd = "cd '" + dir.string() + "' && ASAN_OPTIONS=\"${ASAN_OPTIONS:-}:detect_leaks=0\" sh own.sh >log.txt 2>&1 </dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << slurp(dir / "log.txt");

  struct Case {
    std::string out, input_root;
    std::vector<std::string> files;
    std::string class_property;
  };
  const std::vector<Case> cases = {
      {"own/scannet.out", "own/scannet",
       {"scene0000_00/scene0000_00_vh_clean_2.labels.ply", "scene0000_01/scene0000_01_vh_clean_2.labels.ply",
        "scene0000_02/scene0000_02_vh_clean_2.labels.ply"},
       "label"},
      {"own/3rscan.out", "own/3rscan",
       {"synth_tiny_000/scan_0/labels.instances.annotated.v2.ply", "synth_tiny_000/scan_1/labels.instances.annotated.v2.ply",
        "synth_tiny_000/scan_2/labels.instances.annotated.v2.ply"},
       "class_idx"},
  };
  for (const Case& c : cases) {
    for (std::size_t k = 0; k < c.files.size(); ++k) {
      const stdfs::path pred_path = pipelinePath(dir / c.out, "track", "predictions", k, ".ply");
      const std::string header = slurp(pred_path).substr(0, 600);
      EXPECT_NE(header.find("property int " + c.class_property + "\n"), std::string::npos) << pred_path << "\n" << header;
      const PointCloud pred = io::readPointCloud(pred_path.string(), {.require_labels = true});
      const PointCloud input = io::readPointCloud((dir / c.input_root / c.files[k]).string(), {.require_labels = true});
      ASSERT_EQ(pred.size(), input.size()) << pred_path;
      EXPECT_FALSE(input.hasNormals()) << "the files are written without normals";
      float worst = 0.f;  // the file's frame, to float rounding of the registration and back
      for (std::size_t i = 0; i < input.size(); ++i) worst = std::max(worst, (pred.positions[i] - input.positions[i]).norm());
      EXPECT_LT(worst, 1e-4f) << pred_path << ": not in the file's frame";
      std::size_t labelled = 0, same = 0;
      for (std::size_t i = 0; i < input.size(); ++i) {
        if (input.instance_id[i] == kNoInstance) continue;
        ++labelled;
        same += pred.instance_id[i] == input.instance_id[i];
      }
      ASSERT_GT(labelled, 1000u);
      std::printf("%s step %zu: %.4f of the labelled points carry the file's own id\n", c.out.c_str(), k,
                  static_cast<double>(same) / static_cast<double>(labelled));
      EXPECT_GT(static_cast<double>(same) / static_cast<double>(labelled), k == 0 ? 0.999 : 0.85) << pred_path;
      if (k == 0) continue;
      const auto rec = nlohmann::json::parse(slurp(pipelinePath(dir / c.out, "track", "steps", k, ".json")));
      EXPECT_TRUE(rec["registration"]["applied"].get<bool>()) << c.out << " step " << k;
      EXPECT_TRUE(rec["normals_estimated"].get<bool>()) << c.out << " step " << k;
    }
  }
}

// The README's Slurm job as processes on one machine: two shards of a batch run at once into one folder,
// each writes its own report and no report.md; `rescan report` merges them (exit 0) and refuses the folder
// with a shard report missing (exit 2, naming it).
TEST(CliPipeline, ShardsShareAFolderAndReportMergesThem) {
  const auto dir = fixtures::freshDir("shards");
  synth::writeDataset({.out = dir / "data", .preset = synth::Preset::kTiny, .seed = 3, .scenes = 2, .steps = 2});
  const stdfs::path out = dir / "out";
  const std::string common =
      "-q --device cpu batch " + (dir / "data").string() + " --no-pictures --iterations 4000 --out " + out.string();
  const pid_t first = cli_support::rescanStart(common + " --shard 1/2", dir / "shard1.log");
  ASSERT_GT(first, 0);
  const CmdResult second = rescanCmd(common + " --shard 2/2", dir);
  int status = 0;
  waitpid(first, &status, 0);
  ASSERT_EQ(second.code, 0) << second.err;
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << slurp(dir / "shard1.log");
  EXPECT_NE(second.out.find("report " + (out / "report.shard-2-of-2.md").string()), std::string::npos) << second.out;
  for (const char* name : {"report.shard-1-of-2.json", "report.shard-2-of-2.json", "report.shard-1-of-2.md",
                           "report_stage_times.shard-1-of-2.png", "report_stage_times.shard-2-of-2.png"})
    EXPECT_TRUE(stdfs::is_regular_file(out / name)) << name;
  EXPECT_FALSE(stdfs::exists(out / "report.md"));
  EXPECT_FALSE(stdfs::exists(out / ".rescan.lock"));  // the last shard out removed it

  const CmdResult merged = rescanCmd("-q report " + out.string(), dir);
  ASSERT_EQ(merged.code, 0) << merged.err;
  const auto report = nlohmann::json::parse(slurp(out / "report.json"));
  ASSERT_EQ(report["scenes"].size(), 2u);
  EXPECT_EQ(report["merged_shards"], 2);
  EXPECT_EQ(report["overall"]["scans"], 2);
  EXPECT_TRUE(stdfs::is_regular_file(out / "report.md"));
  EXPECT_TRUE(stdfs::is_regular_file(out / "report_stage_times.png"));
  EXPECT_NE(slurp(out / "report.md").find("![seconds per stage by step](report_stage_times.png)"), std::string::npos);

  stdfs::remove(out / "report.shard-1-of-2.json");
  const CmdResult missing = rescanCmd("-q report " + out.string(), dir);
  EXPECT_EQ(missing.code, 2);
  EXPECT_NE(missing.err.find(out.string() + ": shard 1 of 2 is missing (no report.shard-1-of-2.json)"), std::string::npos)
      << missing.err;
  EXPECT_EQ(cli_support::lines(missing.err), 1) << missing.err;
}
