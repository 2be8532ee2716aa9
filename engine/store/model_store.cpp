// The model store (the temporal model M = {O, A}, engine/core/model.h): model.json for classes, objects and
// arrangements, one reference-layout PLY per object geometry. Saving stages a complete sibling folder and
// swaps it in (fs::replaceDirectory), so readers and crashes only ever see a whole store. Loading trusts
// nothing: every field is checked and every error names the file and the JSON path of the bad value.
#include "engine/store/model_store.h"

#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <system_error>
#include <utility>

#include "engine/core/error.h"
#include "engine/core/fs.h"
#include "engine/core/text.h"
#include "engine/io/ply.h"

namespace rescan::store {
namespace stdfs = std::filesystem;
using Json = nlohmann::ordered_json;

namespace {

constexpr const char* kFormat = "rescan-model";

// Optional point attributes, as named in model.json's "attributes" list. Geometry is written in the
// reference PLY layout, which always carries every field; this list says which ones the model had.
constexpr const char* kAttrNormals = "normals";
constexpr const char* kAttrColors = "colors";
constexpr const char* kAttrRadius = "radius";
constexpr const char* kAttrClass = "class_id";
constexpr const char* kAttrInstance = "instance_id";

// The folder itself, without a trailing separator (so the staging folder becomes a sibling, not a child).
stdfs::path normalisedTarget(const stdfs::path& dir) {
  stdfs::path p = stdfs::absolute(dir).lexically_normal();
  if (!p.has_filename() && p.has_parent_path() && p != p.root_path()) p = p.parent_path();
  return p;
}

std::string safeFileComponent(std::string s) {
  for (char& c : s) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
    if (!ok) c = '_';
  }
  return s.empty() ? std::string("class") : s;
}

// ---------------------------------------------------------------------------------------------------
// Saving

void checkSavable(const TemporalModel& model) {
  model.validate();
  for (const auto& o : model.objects) {
    for (std::size_t i = 0; i < o.geometry.instance_id.size(); ++i) {
      const std::int32_t v = o.geometry.instance_id[i];
      // The reference layout writes "no instance" as 1024 and reads negatives as none: these values
      // would come back different, so refuse them rather than change the model silently.
      if (v == kPlyNoInstance || (v < 0 && v != kNoInstance))
        throw InvalidArgument("saveModel: object " + std::to_string(o.uid) + " point " + std::to_string(i) +
                              " has instance_id " + std::to_string(v) +
                              ", which the reference PLY layout cannot store (1024 means 'no instance')");
    }
  }
  for (const auto& a : model.arrangements) {
    for (const auto& p : a.placements) {
      const std::string where = "saveModel: step " + std::to_string(a.step) + " uid " + std::to_string(p.uid);
      if (!std::isfinite(p.score)) throw InvalidArgument(where + ": score is not finite");
      try {
        (void)Pose::fromMatrix(p.pose.matrix());  // what loadModel will demand
      } catch (const InvalidArgument& e) {
        throw InvalidArgument(where + ": " + e.what());
      }
    }
  }
}

Json attributesJson(const PointCloud& g) {
  Json a = Json::array();
  if (g.hasNormals()) a.push_back(kAttrNormals);
  if (g.hasColors()) a.push_back(kAttrColors);
  if (g.hasRadius()) a.push_back(kAttrRadius);
  if (g.hasClasses()) a.push_back(kAttrClass);
  if (g.hasInstances()) a.push_back(kAttrInstance);
  return a;
}

Json poseJson(const Pose& pose) {
  const Mat4d m = pose.matrix();
  Json a = Json::array();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) a.push_back(m(r, c));
  return a;
}

std::string modelJson(const TemporalModel& model) {
  Json j;
  j["format"] = kFormat;
  j["version"] = kModelStoreVersion;
  Json classes = Json::array();
  for (const auto& c : model.classes.entries())
    classes.push_back({{"id", c.id}, {"name", c.name}, {"color", {c.color[0], c.color[1], c.color[2]}}});
  j["classes"] = std::move(classes);
  Json statics = Json::array();
  for (auto id : model.static_classes) statics.push_back(id);
  j["static_classes"] = std::move(statics);
  Json objects = Json::array();
  for (const auto& o : model.objects)
    objects.push_back({{"uid", o.uid},
                       {"class", o.class_id},
                       {"geometry", objectGeometryPath(model.classes, o)},
                       {"points", o.geometry.size()},
                       {"attributes", attributesJson(o.geometry)}});
  j["objects"] = std::move(objects);
  Json arrangements = Json::array();
  for (const auto& a : model.arrangements) {
    Json placements = Json::array();
    for (const auto& p : a.placements)
      placements.push_back({{"uid", p.uid}, {"pose", poseJson(p.pose)}, {"score", p.score}});
    arrangements.push_back({{"step", a.step}, {"scan", a.scan}, {"placements", std::move(placements)}});
  }
  j["arrangements"] = std::move(arrangements);
  // nlohmann writes doubles with enough digits to parse back to the same value: the round trip is exact.
  return j.dump(1) + "\n";
}

// ---------------------------------------------------------------------------------------------------
// Loading

class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void fail(const std::string& jpath, const std::string& msg) const {
    throw IoError(file_ + ": " + (jpath.empty() ? std::string() : jpath + ": ") + msg);
  }

  static std::string key(const std::string& parent, const char* name) {
    return parent.empty() ? std::string(name) : parent + "." + name;
  }
  static std::string index(const std::string& parent, std::size_t i) { return parent + "[" + std::to_string(i) + "]"; }

  const Json& object(const Json& v, const std::string& jpath) const {
    if (!v.is_object()) fail(jpath, std::string("expected an object, got ") + v.type_name());
    return v;
  }
  const Json& member(const Json& obj, const std::string& parent, const char* name) const {
    const auto it = obj.find(name);
    if (it == obj.end()) fail(key(parent, name), "missing field");
    return *it;
  }
  const Json& array(const Json& v, const std::string& jpath) const {
    if (!v.is_array()) fail(jpath, std::string("expected an array, got ") + v.type_name());
    return v;
  }
  std::int64_t integer(const Json& v, const std::string& jpath, std::int64_t lo, std::int64_t hi) const {
    if (!v.is_number_integer()) fail(jpath, std::string("expected an integer, got ") + describe(v));
    if (v.is_number_unsigned() && v.get<std::uint64_t>() > static_cast<std::uint64_t>(hi))
      fail(jpath, "value " + v.dump() + " is out of range " + std::to_string(lo) + ".." + std::to_string(hi));
    const std::int64_t x = v.get<std::int64_t>();
    if (x < lo || x > hi)
      fail(jpath, "value " + std::to_string(x) + " is out of range " + std::to_string(lo) + ".." + std::to_string(hi));
    return x;
  }
  std::int32_t int32(const Json& v, const std::string& jpath, std::int64_t lo = std::numeric_limits<std::int32_t>::min()) const {
    return static_cast<std::int32_t>(integer(v, jpath, lo, std::numeric_limits<std::int32_t>::max()));
  }
  double number(const Json& v, const std::string& jpath) const {
    if (!v.is_number()) fail(jpath, std::string("expected a number, got ") + describe(v));
    const double x = v.get<double>();
    if (!std::isfinite(x)) fail(jpath, "value is not finite");
    return x;
  }
  std::string string(const Json& v, const std::string& jpath) const {
    if (!v.is_string()) fail(jpath, std::string("expected a string, got ") + describe(v));
    return v.get<std::string>();
  }

 private:
  static std::string describe(const Json& v) {
    if (v.is_null()) return "null";
    std::string s = v.dump();
    if (s.size() > 40) s = s.substr(0, 37) + "...";
    return std::string(v.type_name()) + " " + s;
  }
  std::string file_;
};

ClassTable readClasses(const Reader& rd, const Json& root) {
  const std::string jp = "classes";
  const Json& arr = rd.array(rd.member(root, "", "classes"), jp);
  ClassTable table;
  for (std::size_t i = 0; i < arr.size(); ++i) {
    const std::string ip = Reader::index(jp, i);
    const Json& c = rd.object(arr[i], ip);
    ClassInfo info;
    info.id = rd.int32(rd.member(c, ip, "id"), Reader::key(ip, "id"), 0);
    info.name = rd.string(rd.member(c, ip, "name"), Reader::key(ip, "name"));
    if (info.name.empty()) rd.fail(Reader::key(ip, "name"), "class name is empty");
    const std::string cp = Reader::key(ip, "color");
    const Json& col = rd.array(rd.member(c, ip, "color"), cp);
    if (col.size() != 3) rd.fail(cp, "expected 3 components [r, g, b], got " + std::to_string(col.size()));
    for (std::size_t k = 0; k < 3; ++k)
      info.color[k] = static_cast<std::uint8_t>(rd.integer(col[k], Reader::index(cp, k), 0, 255));
    try {
      table.add(std::move(info));
    } catch (const InvalidArgument& e) {
      rd.fail(ip, e.what());
    }
  }
  return table;
}

StaticClassSet readStatics(const Reader& rd, const Json& root) {
  const std::string jp = "static_classes";
  const Json& arr = rd.array(rd.member(root, "", "static_classes"), jp);
  StaticClassSet s;
  for (std::size_t i = 0; i < arr.size(); ++i)
    if (!s.insert(rd.int32(arr[i], Reader::index(jp, i), 0)).second)
      rd.fail(Reader::index(jp, i), "class " + arr[i].dump() + " listed twice");
  return s;
}

// A relative path inside the store: no root, no "..", nothing empty.
stdfs::path checkedGeometryPath(const Reader& rd, const std::string& rel, const std::string& jp) {
  if (rel.empty()) rd.fail(jp, "geometry path is empty");
  const stdfs::path p(rel);
  if (p.has_root_path() || p.has_root_name() || p.has_root_directory())
    rd.fail(jp, "geometry path " + text::quoted(rel) + " is absolute; it must be relative to the store folder");
  for (const auto& part : p)
    if (part == "..") rd.fail(jp, "geometry path " + text::quoted(rel) + " contains '..'; it must stay inside the store folder");
  if (!p.has_filename()) rd.fail(jp, "geometry path " + text::quoted(rel) + " names a folder, not a file");
  return p;
}

struct AttributeSet {
  bool normals = true, colors = true, radius = true, class_id = true, instance_id = true;
};

AttributeSet readAttributes(const Reader& rd, const Json& obj, const std::string& op) {
  AttributeSet a;
  const auto it = obj.find("attributes");
  if (it == obj.end()) return a;  // optional: keep whatever the geometry file holds
  const std::string jp = Reader::key(op, "attributes");
  const Json& arr = rd.array(*it, jp);
  a = AttributeSet{false, false, false, false, false};
  for (std::size_t i = 0; i < arr.size(); ++i) {
    const std::string name = rd.string(arr[i], Reader::index(jp, i));
    if (name == kAttrNormals) a.normals = true;
    else if (name == kAttrColors) a.colors = true;
    else if (name == kAttrRadius) a.radius = true;
    else if (name == kAttrClass) a.class_id = true;
    else if (name == kAttrInstance) a.instance_id = true;
    else
      rd.fail(Reader::index(jp, i), "unknown attribute " + text::quoted(name) + " (known: normals, colors, radius, class_id, instance_id)");
  }
  return a;
}

template <typename V>
void keepOrDrop(bool keep, V& values, const char* name, const Reader& rd, const std::string& jp, const stdfs::path& file) {
  if (!keep) {
    values.clear();
  } else if (values.empty()) {
    rd.fail(jp, std::string("lists '") + name + "' but " + file.string() + " has no such vertex property");
  }
}

ObjectModel readObject(const Reader& rd, const Json& v, const std::string& op, const stdfs::path& dir,
                       const std::string& model_file) {
  const Json& o = rd.object(v, op);
  ObjectModel obj;
  obj.uid = rd.int32(rd.member(o, op, "uid"), Reader::key(op, "uid"), 0);
  obj.class_id = rd.int32(rd.member(o, op, "class"), Reader::key(op, "class"), 0);
  const std::string gp = Reader::key(op, "geometry");
  const std::string rel = rd.string(rd.member(o, op, "geometry"), gp);
  const stdfs::path file = dir / checkedGeometryPath(rd, rel, gp);
  const std::string pp = Reader::key(op, "points");
  const auto points = rd.integer(rd.member(o, op, "points"), pp, 0, std::numeric_limits<std::int64_t>::max());
  const AttributeSet attrs = readAttributes(rd, o, op);

  const std::string context = " (" + gp + " of " + model_file + ", uid " + std::to_string(obj.uid) + ")";
  std::error_code ec;
  if (!stdfs::is_regular_file(file, ec)) throw IoError(file.string() + ": geometry file is missing" + context);
  try {
    obj.geometry = io::readPointCloud(file.string());
  } catch (const IoError& e) {
    throw IoError(e.what() + context);
  }
  if (static_cast<std::int64_t>(obj.geometry.size()) != points)
    rd.fail(pp, std::to_string(points) + " points expected, " + file.string() + " holds " +
                    std::to_string(obj.geometry.size()));
  const std::string ap = Reader::key(op, "attributes");
  keepOrDrop(attrs.normals, obj.geometry.normals, kAttrNormals, rd, ap, file);
  keepOrDrop(attrs.colors, obj.geometry.colors, kAttrColors, rd, ap, file);
  keepOrDrop(attrs.radius, obj.geometry.radius, kAttrRadius, rd, ap, file);
  keepOrDrop(attrs.class_id, obj.geometry.class_id, kAttrClass, rd, ap, file);
  keepOrDrop(attrs.instance_id, obj.geometry.instance_id, kAttrInstance, rd, ap, file);
  return obj;
}

Placement readPlacement(const Reader& rd, const Json& v, const std::string& pp) {
  const Json& p = rd.object(v, pp);
  Placement pl;
  pl.uid = rd.int32(rd.member(p, pp, "uid"), Reader::key(pp, "uid"), 0);
  const std::string mp = Reader::key(pp, "pose");
  const Json& m = rd.array(rd.member(p, pp, "pose"), mp);
  if (m.size() != 16) rd.fail(mp, "expected 16 numbers (row-major 4x4), got " + std::to_string(m.size()));
  Mat4d mat;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) mat(r, c) = rd.number(m[static_cast<std::size_t>(4 * r + c)], Reader::index(mp, 4 * r + c));
  try {
    pl.pose = Pose::fromMatrix(mat);
  } catch (const InvalidArgument& e) {
    rd.fail(mp, e.what());
  }
  pl.score = rd.number(rd.member(p, pp, "score"), Reader::key(pp, "score"));
  return pl;
}

}  // namespace

std::string objectGeometryPath(const ClassTable& classes, const ObjectModel& object) {
  return "objects/" + safeFileComponent(classes.name(object.class_id)) + "." + std::to_string(object.uid) + ".ply";
}

void saveModel(const TemporalModel& model, const std::filesystem::path& dir) {
  checkSavable(model);
  const stdfs::path target = normalisedTarget(dir);
  std::error_code ec;
  if (stdfs::exists(target, ec) && !stdfs::is_directory(target, ec))
    throw IoError(target.string() + ": exists and is not a folder; cannot write a model store there");
  if (target.has_parent_path()) {
    stdfs::create_directories(target.parent_path(), ec);
    if (ec) fs::throwFileError(target.parent_path(), "cannot create folder", ec.value());
  }
  const stdfs::path staged = fs::stagingPath(target);
  try {
    stdfs::create_directories(staged / "objects", ec);
    if (ec) fs::throwFileError(target, "cannot write model store", ec.value());
    for (const auto& o : model.objects)
      io::writePly((staged / objectGeometryPath(model.classes, o)).string(), o.geometry);
    fs::writeFileAtomic(staged / "model.json", modelJson(model));
    fs::replaceDirectory(staged, target);
  } catch (const fs::EnvironmentError& e) {
    stdfs::remove_all(staged, ec);  // never leave a half-written sibling behind
    // Named by the store the caller asked for, not by the staging folder beside it.
    throw fs::EnvironmentError(target.string() + ": cannot write model store (" + e.reason + ")", e.reason);
  } catch (...) {
    stdfs::remove_all(staged, ec);
    throw;
  }
}

TemporalModel loadModel(const std::filesystem::path& dir) {
  std::error_code ec;
  if (!stdfs::is_directory(dir, ec)) throw IoError(dir.string() + ": model store folder does not exist");
  const stdfs::path file = dir / "model.json";
  const std::string fname = file.string();
  if (!stdfs::exists(file, ec)) throw IoError(fname + ": missing (not a model store?)");
  const std::string text = fs::readFile(file);
  Json root;
  try {
    root = Json::parse(text);
  } catch (const Json::exception& e) {
    throw IoError(fname + ": invalid JSON: " + e.what());
  }
  const Reader rd(fname);
  rd.object(root, "(top level)");

  const std::string format = rd.string(rd.member(root, "", "format"), "format");
  if (format != kFormat) rd.fail("format", "expected \"" + std::string(kFormat) + "\", got \"" + format + "\"");
  const auto version = rd.integer(rd.member(root, "", "version"), "version", std::numeric_limits<std::int64_t>::min(),
                                  std::numeric_limits<std::int64_t>::max());
  if (version > kModelStoreVersion)
    rd.fail("version", "store version " + std::to_string(version) + " is newer than this build reads (" +
                           std::to_string(kModelStoreVersion) + ")");
  if (version < 1) rd.fail("version", "unsupported store version " + std::to_string(version));

  TemporalModel model;
  model.classes = readClasses(rd, root);
  model.static_classes = readStatics(rd, root);

  const Json& objects = rd.array(rd.member(root, "", "objects"), "objects");
  model.objects.reserve(objects.size());
  std::set<std::string> files;
  for (std::size_t i = 0; i < objects.size(); ++i) {
    const std::string op = Reader::index("objects", i);
    model.objects.push_back(readObject(rd, objects[i], op, dir, fname));
    const std::int32_t uid = model.objects.back().uid;
    if (i > 0 && uid <= model.objects[i - 1].uid)
      rd.fail(Reader::key(op, "uid"), "uid " + std::to_string(uid) + " after uid " + std::to_string(model.objects[i - 1].uid) +
                                          ": objects must be sorted by uid, each uid once");
    if (!files.insert(objects[i]["geometry"].get<std::string>()).second)
      rd.fail(Reader::key(op, "geometry"), "geometry file shared with an earlier object");
  }

  const Json& arrangements = rd.array(rd.member(root, "", "arrangements"), "arrangements");
  for (std::size_t a = 0; a < arrangements.size(); ++a) {
    const std::string ap = Reader::index("arrangements", a);
    const Json& aj = rd.object(arrangements[a], ap);
    Arrangement arr;
    arr.step = rd.int32(rd.member(aj, ap, "step"), Reader::key(ap, "step"), 0);
    if (a > 0 && arr.step <= model.arrangements.back().step)
      rd.fail(Reader::key(ap, "step"), "step " + std::to_string(arr.step) + " after step " +
                                           std::to_string(model.arrangements.back().step) + ": steps must increase");
    arr.scan = rd.string(rd.member(aj, ap, "scan"), Reader::key(ap, "scan"));
    const std::string plp = Reader::key(ap, "placements");
    const Json& pls = rd.array(rd.member(aj, ap, "placements"), plp);
    std::set<std::int32_t> seen;
    for (std::size_t p = 0; p < pls.size(); ++p) {
      const std::string pp = Reader::index(plp, p);
      Placement pl = readPlacement(rd, pls[p], pp);
      if (!model.find(pl.uid)) rd.fail(Reader::key(pp, "uid"), "places uid " + std::to_string(pl.uid) + ", which is not among the objects");
      if (!seen.insert(pl.uid).second) rd.fail(Reader::key(pp, "uid"), "uid " + std::to_string(pl.uid) + " placed twice in one step");
      arr.placements.push_back(std::move(pl));
    }
    model.arrangements.push_back(std::move(arr));
  }

  try {
    model.validate();  // backstop: the checks above should already have caught everything
  } catch (const InvalidArgument& e) {
    throw IoError(fname + ": " + e.what());
  }
  return model;
}

}  // namespace rescan::store
