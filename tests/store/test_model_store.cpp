#include "engine/store/model_store.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include "engine/core/error.h"
#include "engine/core/fs.h"
#include "engine/core/random.h"
#include "tests/support/fixtures.h"

namespace rescan::store {
namespace {
namespace stdfs = std::filesystem;
using fixtures::contains;
using fixtures::ioErrorOf;
using fixtures::startsWith;
using Json = nlohmann::ordered_json;

bool sameCloud(const PointCloud& a, const PointCloud& b) {
  return a.positions == b.positions && a.normals == b.normals && a.colors == b.colors && a.radius == b.radius &&
         a.class_id == b.class_id && a.instance_id == b.instance_id;
}

// Exact equality of two models, field by field (== on doubles).
void expectSameModel(const TemporalModel& a, const TemporalModel& b) {
  EXPECT_EQ(a.classes, b.classes);
  EXPECT_EQ(a.static_classes, b.static_classes);
  ASSERT_EQ(a.objects.size(), b.objects.size());
  for (std::size_t i = 0; i < a.objects.size(); ++i) {
    EXPECT_EQ(a.objects[i].uid, b.objects[i].uid);
    EXPECT_EQ(a.objects[i].class_id, b.objects[i].class_id);
    EXPECT_TRUE(sameCloud(a.objects[i].geometry, b.objects[i].geometry)) << "object " << a.objects[i].uid;
  }
  ASSERT_EQ(a.arrangements.size(), b.arrangements.size());
  for (std::size_t k = 0; k < a.arrangements.size(); ++k) {
    const auto& x = a.arrangements[k];
    const auto& y = b.arrangements[k];
    EXPECT_EQ(x.step, y.step);
    EXPECT_EQ(x.scan, y.scan);
    ASSERT_EQ(x.placements.size(), y.placements.size());
    for (std::size_t p = 0; p < x.placements.size(); ++p) {
      EXPECT_EQ(x.placements[p].uid, y.placements[p].uid);
      EXPECT_TRUE(x.placements[p].pose.R == y.placements[p].pose.R) << "step " << x.step << " placement " << p;
      EXPECT_TRUE(x.placements[p].pose.t == y.placements[p].pose.t) << "step " << x.step << " placement " << p;
      EXPECT_EQ(x.placements[p].score, y.placements[p].score);
    }
  }
}

// A rotation with awkward doubles everywhere (not just a yaw): a unit quaternion's matrix.
Pose awkwardPose(Rng& rng) {
  Eigen::Quaterniond q(rng.normal(), rng.normal(), rng.normal(), rng.normal());
  q.normalize();
  Pose p;
  p.R = q.toRotationMatrix();
  p.t = Vec3d(rng.uniform(-5, 5), rng.uniform(-1, 1), rng.uniform(-5, 5));
  return p;
}

TemporalModel sampleModel() {
  TemporalModel m;
  m.classes = ClassTable::nyu40();
  m.classes.add({100, "odd/name with space", {1, 2, 3}});
  m.classes.add({41, "gizmo", {250, 0, 7}});
  m.static_classes = {1, 2, 22, 41};
  Rng rng(42);

  ObjectModel wall{2, 1, fixtures::boxSurface({0, 0, 0}, {0.02f, 2.5f, 4}, 0.1f, 1, 2)};  // normals + labels
  ObjectModel chair{5, 5, fixtures::randomCloud(500, 3, -0.4f, 0.4f)};                    // every attribute
  ObjectModel odd{7, 100, {}};                                                             // positions only
  for (int i = 0; i < 50; ++i)
    odd.geometry.positions.emplace_back(static_cast<float>(rng.uniform(-1, 1)), 1e-30f * static_cast<float>(i),
                                        std::numeric_limits<float>::max() / static_cast<float>(i + 1));
  ObjectModel gizmo{9, 41, fixtures::boxSurface({-0.1f, 0, -0.1f}, {0.1f, 0.3f, 0.1f}, 0.05f)};  // no labels
  gizmo.geometry.colors.assign(gizmo.geometry.size(), Rgb{9, 8, 7});
  gizmo.geometry.radius.assign(gizmo.geometry.size(), 0.0123f);
  ObjectModel unknown_class{12, 77, fixtures::boxSurface({0, 0, 0}, {0.2f, 0.2f, 0.2f}, 0.1f, 77, 12)};
  m.objects = {wall, chair, odd, gizmo, unknown_class};

  Arrangement a0{0, "scene_0.ply", {}};
  for (const auto& o : m.objects) a0.placements.push_back({o.uid, awkwardPose(rng), rng.uniform(0, 1)});
  Arrangement a1{1, "scene_1.ply", {{9, Pose::floor(1.0 / 3.0, -2.0 / 7.0, 0.1), 0.1}, {2, Pose::identity(), 1.0}}};
  Arrangement a2{4, "dir with space/scene_4.ply", {}};  // empty step, later step numbers allowed
  m.arrangements = {a0, a1, a2};
  m.validate();
  return m;
}

std::map<std::string, std::string> snapshot(const stdfs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& e : stdfs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) files[stdfs::relative(e.path(), dir).string()] = fs::readFile(e.path());
  return files;
}

std::vector<std::string> entriesOf(const stdfs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : stdfs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}


TEST(ModelStore, RoundTripIsExact) {
  const auto base = fixtures::freshDir();
  const TemporalModel m = sampleModel();
  saveModel(m, base / "store");
  EXPECT_TRUE(stdfs::is_regular_file(base / "store" / "model.json"));
  EXPECT_TRUE(stdfs::is_regular_file(base / "store" / "objects" / "chair.5.ply"));
  EXPECT_TRUE(stdfs::is_regular_file(base / "store" / "objects" / "odd_name_with_space.7.ply"));
  EXPECT_TRUE(stdfs::is_regular_file(base / "store" / "objects" / "class77.12.ply"));
  EXPECT_EQ(entriesOf(base), std::vector<std::string>{"store"});

  const TemporalModel back = loadModel(base / "store");
  expectSameModel(m, back);

  // Saving what was loaded reproduces every byte.
  saveModel(back, base / "again");
  EXPECT_EQ(snapshot(base / "store"), snapshot(base / "again"));
}

TEST(ModelStore, JsonSchema) {
  const auto base = fixtures::freshDir();
  const TemporalModel m = sampleModel();
  saveModel(m, base / "store");
  const Json j = Json::parse(fs::readFile(base / "store" / "model.json"));
  EXPECT_EQ(j.at("format"), "rescan-model");
  EXPECT_EQ(j.at("version"), kModelStoreVersion);
  EXPECT_EQ(j.at("classes").size(), 43u);
  EXPECT_EQ(j.at("classes")[5].at("name"), "chair");
  EXPECT_EQ(j.at("static_classes"), Json::array({1, 2, 22, 41}));
  const Json& o = j.at("objects")[1];
  EXPECT_EQ(o.at("uid"), 5);
  EXPECT_EQ(o.at("class"), 5);
  EXPECT_EQ(o.at("geometry"), "objects/chair.5.ply");
  EXPECT_EQ(o.at("points"), 500);
  const Json& pose = j.at("arrangements")[1].at("placements")[0].at("pose");
  ASSERT_EQ(pose.size(), 16u);
  const Mat4d expect = Pose::floor(1.0 / 3.0, -2.0 / 7.0, 0.1).matrix();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) EXPECT_EQ(pose[static_cast<std::size_t>(4 * r + c)].get<double>(), expect(r, c));
  EXPECT_EQ(objectGeometryPath(m.classes, m.objects[1]), "objects/chair.5.ply");
}

TEST(ModelStore, EmptyModelRoundTrips) {
  const auto base = fixtures::freshDir();
  TemporalModel m;
  saveModel(m, base / "store");
  expectSameModel(m, loadModel(base / "store"));
}

TEST(ModelStore, SaveReplacesOldStoreWhole) {
  const auto base = fixtures::freshDir();
  const auto dir = base / "store";
  saveModel(sampleModel(), dir);
  TemporalModel smaller = sampleModel();
  smaller.objects.resize(1);
  smaller.arrangements = {{0, "x", {{2, Pose::identity(), 0.5}}}};
  saveModel(smaller, dir.string() + "/");  // a trailing separator names the same folder
  expectSameModel(smaller, loadModel(dir));
  EXPECT_EQ(entriesOf(dir / "objects"), std::vector<std::string>{"wall.2.ply"});  // stale files gone
  EXPECT_EQ(entriesOf(base), std::vector<std::string>{"store"});
}

TEST(ModelStore, FailedSaveLeavesOldStoreIntact) {
  const auto base = fixtures::freshDir();
  const auto dir = base / "store";
  const TemporalModel good = sampleModel();
  saveModel(good, dir);
  const auto before = snapshot(dir);

  // Geometry files are written in uid order; object 9's NaN makes writePly throw after three files.
  TemporalModel bad = sampleModel();
  bad.objects[3].geometry.positions[4].y() = std::numeric_limits<float>::quiet_NaN();
  bad.objects[0].geometry.positions[0].x() += 1.0f;  // the new store would differ
  EXPECT_THROW(saveModel(bad, dir), InvalidArgument);
  EXPECT_EQ(snapshot(dir), before);
  EXPECT_EQ(entriesOf(base), std::vector<std::string>{"store"});  // no staging folder left
  expectSameModel(good, loadModel(dir));

  // A target that is a file, not a folder: refused, nothing left behind.
  std::ofstream(base / "file") << "not a folder";
  EXPECT_THROW(saveModel(good, base / "file"), IoError);
  EXPECT_EQ(entriesOf(base), (std::vector<std::string>{"file", "store"}));
  EXPECT_EQ(fs::readFile(base / "file"), "not a folder");
}

TEST(ModelStore, RefusesUnsavableModelsBeforeWriting) {
  const auto base = fixtures::freshDir();
  const auto dir = base / "store";
  auto expectRefused = [&](const TemporalModel& m, const std::string& says) {
    try {
      saveModel(m, dir);
      ADD_FAILURE() << "saved a model that should be refused (" << says << ")";
    } catch (const InvalidArgument& e) {
      EXPECT_TRUE(contains(e.what(), says)) << e.what();
    }
    EXPECT_FALSE(stdfs::exists(dir));
    EXPECT_TRUE(entriesOf(base).empty());
  };
  TemporalModel m = sampleModel();
  std::swap(m.objects[0], m.objects[1]);
  expectRefused(m, "uid");
  m = sampleModel();
  m.arrangements[1].placements[0].pose.R(0, 1) = 0.5;
  expectRefused(m, "rigid");
  m = sampleModel();
  m.arrangements[1].placements[0].pose.t.x() = std::numeric_limits<double>::infinity();
  expectRefused(m, "non-finite");
  m = sampleModel();
  m.arrangements[1].placements[0].score = std::nan("");
  expectRefused(m, "score");
  m = sampleModel();
  m.objects[0].geometry.instance_id[3] = kPlyNoInstance;
  expectRefused(m, "1024");
}

// Corrupting a saved model.json (or its files) one way at a time.
class ModelStoreCorruption : public ::testing::Test {
 protected:
  void SetUp() override {
    base_ = fixtures::freshDir();
    saveModel(sampleModel(), base_ / "good");
  }
  // A fresh copy of the good store with `edit` applied to model.json; returns the copy's folder.
  stdfs::path corrupt(const std::string& tag, const std::function<void(Json&)>& edit) {
    const auto dir = base_ / tag;
    stdfs::copy(base_ / "good", dir, stdfs::copy_options::recursive);
    Json j = Json::parse(fs::readFile(dir / "model.json"));
    edit(j);
    fs::writeFileAtomic(dir / "model.json", j.dump(1));
    return dir;
  }
  // Expects loadModel(dir) to throw an IoError starting with model.json's path and naming `jpath`.
  void expectFails(const stdfs::path& dir, const std::string& jpath, const std::string& says = "") {
    const std::string msg = ioErrorOf([&] { loadModel(dir); });
    EXPECT_TRUE(startsWith(msg, (dir / "model.json").string() + ": " + jpath)) << msg;
    EXPECT_TRUE(contains(msg, says)) << msg;
  }
  stdfs::path base_;
};

TEST_F(ModelStoreCorruption, MissingFields) {
  const char* top[] = {"format", "version", "classes", "static_classes", "objects", "arrangements"};
  for (const char* f : top) expectFails(corrupt(std::string("top_") + f, [&](Json& j) { j.erase(f); }), f, "missing field");
  expectFails(corrupt("uid", [](Json& j) { j["objects"][3].erase("uid"); }), "objects[3].uid", "missing field");
  expectFails(corrupt("class", [](Json& j) { j["objects"][0].erase("class"); }), "objects[0].class", "missing field");
  expectFails(corrupt("geometry", [](Json& j) { j["objects"][1].erase("geometry"); }), "objects[1].geometry", "missing");
  expectFails(corrupt("points", [](Json& j) { j["objects"][1].erase("points"); }), "objects[1].points", "missing");
  expectFails(corrupt("cname", [](Json& j) { j["classes"][4].erase("name"); }), "classes[4].name", "missing");
  expectFails(corrupt("step", [](Json& j) { j["arrangements"][1].erase("step"); }), "arrangements[1].step", "missing");
  expectFails(corrupt("scan", [](Json& j) { j["arrangements"][0].erase("scan"); }), "arrangements[0].scan", "missing");
  expectFails(corrupt("pose", [](Json& j) { j["arrangements"][0]["placements"][2].erase("pose"); }),
              "arrangements[0].placements[2].pose", "missing");
  expectFails(corrupt("score", [](Json& j) { j["arrangements"][0]["placements"][2].erase("score"); }),
              "arrangements[0].placements[2].score", "missing");
}

TEST_F(ModelStoreCorruption, WrongTypes) {
  expectFails(corrupt("top", [](Json& j) { j = Json::array({1, 2}); }), "(top level)", "expected an object");
  expectFails(corrupt("class_str", [](Json& j) { j["objects"][0]["class"] = "chair"; }), "objects[0].class",
              "expected an integer, got string");
  expectFails(corrupt("uid_float", [](Json& j) { j["objects"][2]["uid"] = 7.5; }), "objects[2].uid", "expected an integer");
  expectFails(corrupt("uid_big", [](Json& j) { j["objects"][2]["uid"] = 1ull << 40; }), "objects[2].uid", "out of range");
  expectFails(corrupt("uid_neg", [](Json& j) { j["objects"][0]["uid"] = -3; }), "objects[0].uid", "out of range");
  expectFails(corrupt("objects_obj", [](Json& j) { j["objects"] = Json::object(); }), "objects", "expected an array");
  expectFails(corrupt("geom_num", [](Json& j) { j["objects"][1]["geometry"] = 5; }), "objects[1].geometry", "expected a string");
  expectFails(corrupt("score_str", [](Json& j) { j["arrangements"][1]["placements"][0]["score"] = "high"; }),
              "arrangements[1].placements[0].score", "expected a number");
  expectFails(corrupt("pose_null", [](Json& j) { j["arrangements"][1]["placements"][1]["pose"][3] = nullptr; }),
              "arrangements[1].placements[1].pose[3]", "expected a number, got null");
  expectFails(corrupt("color", [](Json& j) { j["classes"][1]["color"][2] = 300; }), "classes[1].color[2]", "out of range");
  expectFails(corrupt("color_n", [](Json& j) { j["classes"][1]["color"] = Json::array({1, 2}); }), "classes[1].color", "3 components");
  expectFails(corrupt("statics", [](Json& j) { j["static_classes"][0] = "wall"; }), "static_classes[0]", "expected an integer");
  expectFails(corrupt("attr", [](Json& j) { j["objects"][0]["attributes"][0] = "curvature"; }), "objects[0].attributes[0]",
              "unknown attribute");
}

TEST_F(ModelStoreCorruption, BadPoses) {
  expectFails(corrupt("shear", [](Json& j) { j["arrangements"][1]["placements"][0]["pose"][1] = 0.7; }),
              "arrangements[1].placements[0].pose", "rigid");
  expectFails(corrupt("scale", [](Json& j) {
                auto& p = j["arrangements"][1]["placements"][1]["pose"];  // identity pose of uid 2
                p[0] = 2.0;
                p[5] = 2.0;
                p[10] = 2.0;
              }),
              "arrangements[1].placements[1].pose", "rigid");
  expectFails(corrupt("mirror", [](Json& j) { j["arrangements"][1]["placements"][1]["pose"][0] = -1.0; }),
              "arrangements[1].placements[1].pose", "det");
  expectFails(corrupt("lastrow", [](Json& j) { j["arrangements"][1]["placements"][1]["pose"][12] = 0.5; }),
              "arrangements[1].placements[1].pose", "last row");
  expectFails(corrupt("short", [](Json& j) { j["arrangements"][0]["placements"][0]["pose"].erase(15); }),
              "arrangements[0].placements[0].pose", "16 numbers");
  // Non-finite values cannot be spelled in JSON; a huge literal overflows to infinity when parsed.
  const auto dir = base_ / "inf";
  stdfs::copy(base_ / "good", dir, stdfs::copy_options::recursive);
  Json j = Json::parse(fs::readFile(dir / "model.json"));
  j["arrangements"][1]["placements"][1]["pose"][3] = 12345.0;
  std::string text = j.dump(1);
  const auto at = text.find("12345.0");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 7, "1e999");
  fs::writeFileAtomic(dir / "model.json", text);
  const std::string msg = ioErrorOf([&] { loadModel(dir); });
  EXPECT_TRUE(startsWith(msg, (dir / "model.json").string())) << msg;
}

TEST_F(ModelStoreCorruption, FormatAndVersion) {
  expectFails(corrupt("format", [](Json& j) { j["format"] = "ply"; }), "format", "rescan-model");
  expectFails(corrupt("newer", [](Json& j) { j["version"] = kModelStoreVersion + 1; }), "version", "newer");
  expectFails(corrupt("zero", [](Json& j) { j["version"] = 0; }), "version", "unsupported");
  expectFails(corrupt("vstr", [](Json& j) { j["version"] = "1"; }), "version", "expected an integer");
}

TEST_F(ModelStoreCorruption, UidsAndPlacements) {
  expectFails(corrupt("dup", [](Json& j) { j["objects"][2]["uid"] = j["objects"][1]["uid"]; }), "objects[2].uid", "sorted");
  expectFails(corrupt("unsorted", [](Json& j) { std::swap(j["objects"][1], j["objects"][2]); }), "objects[2].uid", "sorted");
  expectFails(corrupt("unknown", [](Json& j) { j["arrangements"][1]["placements"][0]["uid"] = 999; }),
              "arrangements[1].placements[0].uid", "999");
  expectFails(corrupt("twice", [](Json& j) { j["arrangements"][1]["placements"][1]["uid"] = 9; }),
              "arrangements[1].placements[1].uid", "twice");
  expectFails(corrupt("steps", [](Json& j) { j["arrangements"][2]["step"] = 1; }), "arrangements[2].step", "increase");
  expectFails(corrupt("dupclass", [](Json& j) { j["classes"][3]["name"] = "wall"; }), "classes[3]", "duplicate");
  expectFails(corrupt("count", [](Json& j) { j["objects"][1]["points"] = 499; }), "objects[1].points", "499");
}

TEST_F(ModelStoreCorruption, GeometryPaths) {
  expectFails(corrupt("dotdot", [](Json& j) { j["objects"][1]["geometry"] = "objects/../../good/objects/chair.5.ply"; }),
              "objects[1].geometry", "'..'");
  expectFails(corrupt("abs", [this](Json& j) { j["objects"][1]["geometry"] = (base_ / "good/objects/chair.5.ply").string(); }),
              "objects[1].geometry", "absolute");
  expectFails(corrupt("empty", [](Json& j) { j["objects"][1]["geometry"] = ""; }), "objects[1].geometry", "empty");

  // A missing geometry file: the message starts with that file and says which field named it.
  auto dir = corrupt("missing", [](Json&) {});
  stdfs::remove(dir / "objects" / "gizmo.9.ply");
  std::string msg = ioErrorOf([&] { loadModel(dir); });
  EXPECT_TRUE(startsWith(msg, (dir / "objects" / "gizmo.9.ply").string())) << msg;
  EXPECT_TRUE(contains(msg, "objects[3].geometry")) << msg;

  // An unreadable one: the PLY reader's message, with the same context.
  dir = corrupt("garbage", [](Json&) {});
  fs::writeFileAtomic(dir / "objects" / "chair.5.ply", std::string("this is not a ply file\n"));
  msg = ioErrorOf([&] { loadModel(dir); });
  EXPECT_TRUE(startsWith(msg, (dir / "objects" / "chair.5.ply").string())) << msg;
  EXPECT_TRUE(contains(msg, "objects[1].geometry")) << msg;

  // A geometry file (written by another tool) that lacks an attribute model.json lists.
  dir = corrupt("attrs", [](Json& j) {
    j["objects"][2]["attributes"] = Json::array({"normals"});
    j["objects"][2]["points"] = 1;
  });
  fs::writeFileAtomic(dir / "objects" / "odd_name_with_space.7.ply",
                      std::string("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                                  "property float z\nend_header\n0 0 0\n"));
  expectFails(dir, "objects[2].attributes", "normals");
}

TEST_F(ModelStoreCorruption, BadJsonAndMissingFiles) {
  auto dir = corrupt("truncated", [](Json&) {});
  const std::string text = fs::readFile(dir / "model.json");
  fs::writeFileAtomic(dir / "model.json", text.substr(0, text.size() / 2));
  std::string msg = ioErrorOf([&] { loadModel(dir); });
  EXPECT_TRUE(startsWith(msg, (dir / "model.json").string() + ": invalid JSON")) << msg;
  EXPECT_TRUE(contains(msg, "parse error")) << msg;  // nlohmann's own message, with line and column

  dir = corrupt("nojson", [](Json&) {});
  stdfs::remove(dir / "model.json");
  msg = ioErrorOf([&] { loadModel(dir); });
  EXPECT_TRUE(startsWith(msg, (dir / "model.json").string())) << msg;
  EXPECT_TRUE(contains(msg, "missing")) << msg;

  msg = ioErrorOf([&] { loadModel(base_ / "nowhere"); });
  EXPECT_TRUE(startsWith(msg, (base_ / "nowhere").string())) << msg;
}

TEST_F(ModelStoreCorruption, ToleratesAbsentAttributesAndExtraFields) {
  const auto dir = corrupt("lenient", [](Json& j) {
    j["objects"][1].erase("attributes");
    j["objects"][1]["comment"] = "hand edited";
    j["producer"] = "another tool";
  });
  const TemporalModel m = loadModel(dir);
  const PointCloud& g = m.find(5)->geometry;
  EXPECT_TRUE(g.hasNormals() && g.hasColors() && g.hasRadius() && g.hasClasses() && g.hasInstances());
  EXPECT_TRUE(sameCloud(g, sampleModel().find(5)->geometry));
}

}  // namespace
}  // namespace rescan::store
