#include "engine/core/class_table.h"

#include <algorithm>
#include <charconv>
#include <fstream>
#include <sstream>

#include "engine/core/error.h"
#include "engine/core/text.h"

namespace rescan {
namespace {
struct Nyu {
  const char* name;
  Rgb color;
};
// NYU40 names (Rescan's nyu40_classes.txt spelling) with ScanNet's legend colours.
constexpr Nyu kNyu40[41] = {
    {"unlabeled", {0, 0, 0}},          {"wall", {174, 199, 232}},       {"floor", {152, 223, 138}},
    {"cabinet", {31, 119, 180}},       {"bed", {255, 187, 120}},        {"chair", {188, 189, 34}},
    {"sofa", {140, 86, 75}},           {"table", {255, 152, 150}},      {"door", {214, 39, 40}},
    {"window", {197, 176, 213}},       {"bookshelf", {148, 103, 189}},  {"picture", {196, 156, 148}},
    {"counter", {23, 190, 207}},       {"blinds", {178, 76, 76}},       {"desk", {247, 182, 210}},
    {"shelves", {66, 188, 102}},       {"curtain", {219, 219, 141}},    {"dresser", {140, 57, 197}},
    {"pillow", {202, 185, 52}},        {"mirror", {51, 176, 203}},      {"floor_mat", {200, 54, 131}},
    {"clothes", {92, 193, 61}},        {"ceiling", {78, 71, 183}},      {"books", {172, 114, 82}},
    {"refridgerator", {255, 127, 14}}, {"television", {91, 163, 138}},  {"paper", {153, 98, 156}},
    {"towel", {140, 153, 101}},        {"shower_curtain", {158, 218, 229}}, {"box", {100, 125, 154}},
    {"whiteboard", {178, 127, 135}},   {"person", {120, 185, 128}},     {"night_stand", {146, 111, 194}},
    {"toilet", {44, 160, 44}},         {"sink", {112, 128, 144}},       {"lamp", {96, 207, 209}},
    {"bathtub", {227, 119, 194}},      {"bag", {213, 92, 176}},         {"otherstructure", {94, 106, 211}},
    {"otherfurniture", {82, 84, 163}}, {"otherprop", {100, 85, 144}},
};
}  // namespace

ClassTable ClassTable::nyu40() {
  ClassTable t;
  for (int i = 0; i <= 40; ++i) t.entries_.push_back({i, kNyu40[i].name, kNyu40[i].color});
  return t;
}

void ClassTable::add(ClassInfo info) {
  for (const auto& e : entries_) {
    if (e.id == info.id) throw InvalidArgument("ClassTable: duplicate class id " + std::to_string(info.id));
    if (e.name == info.name) throw InvalidArgument("ClassTable: duplicate class name " + text::quoted(info.name));
  }
  auto it = std::lower_bound(entries_.begin(), entries_.end(), info.id,
                             [](const ClassInfo& e, std::int32_t id) { return e.id < id; });
  entries_.insert(it, std::move(info));
}

ClassTable ClassTable::parse(std::string_view text, const std::string& path) {
  ClassTable t;
  std::istringstream in{std::string(text)};
  std::string line;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream ls(line);
    std::string tag;
    if (!(ls >> tag) || tag != "class") continue;
    std::string name, idtok, extra;
    if (!(ls >> name >> idtok) || (ls >> extra)) {
      throw IoError(path + ":" + std::to_string(lineno) + ": expected 'class <name> <id>', got " + text::quoted(line));
    }
    long id = 0;
    auto [p, ec] = std::from_chars(idtok.data(), idtok.data() + idtok.size(), id);
    if (ec != std::errc() || p != idtok.data() + idtok.size() || id < 0 || id > 65535) {
      throw IoError(path + ":" + std::to_string(lineno) + ": class id " + text::quoted(idtok) + " is not an integer in 0..65535");
    }
    Rgb color{128, 128, 128};
    if (id <= 40) color = kNyu40[id].color;
    try {
      t.add({static_cast<std::int32_t>(id), name, color});
    } catch (const InvalidArgument& e) {
      throw IoError(path + ":" + std::to_string(lineno) + ": " + e.what());
    }
  }
  if (t.entries_.empty()) throw IoError(path + ": no 'class <name> <id>' lines");
  return t;
}

ClassTable ClassTable::load(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw IoError(path + ": cannot open class table");
  std::ostringstream ss;
  ss << f.rdbuf();
  return parse(ss.str(), path);
}

const ClassInfo* ClassTable::find(std::int32_t id) const {
  auto it = std::lower_bound(entries_.begin(), entries_.end(), id,
                             [](const ClassInfo& e, std::int32_t v) { return e.id < v; });
  return (it != entries_.end() && it->id == id) ? &*it : nullptr;
}

std::optional<std::int32_t> ClassTable::idOf(std::string_view name) const {
  for (const auto& e : entries_)
    if (e.name == name) return e.id;
  return std::nullopt;
}

std::string ClassTable::name(std::int32_t id) const {
  const ClassInfo* e = find(id);
  return e ? e->name : "class" + std::to_string(id);
}

Rgb ClassTable::color(std::int32_t id) const {
  const ClassInfo* e = find(id);
  return e ? e->color : Rgb{128, 128, 128};
}

StaticClassSet defaultStaticClasses() { return {0, 1, 2, 3, 8, 9, 10, 11, 12, 15, 22}; }

}  // namespace rescan
