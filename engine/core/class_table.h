#pragma once
// Class ids and names (NYU40 by default, docs/stages.md "Conventions"), legend colours, and the static-class set.
#include <cstdint>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "engine/core/math.h"

namespace rescan {

struct ClassInfo {
  std::int32_t id = 0;
  std::string name;
  Rgb color{0, 0, 0};  // legend colour (ScanNet's NYU40 palette for the default table)
  bool operator==(const ClassInfo&) const = default;
};

class ClassTable {
 public:
  // The 41 NYU40 entries, 0 = unlabelled .. 40 = otherprop.
  static ClassTable nyu40();
  // Parses `nyu40_classes.txt`: lines `class <name> <id>`; every other line (e.g. `rsdb 1.0`) ignored.
  // Throws IoError naming `path` and the line on a malformed `class` line, a duplicate id or name,
  // a negative id or an id above 65535. Colours come from NYU40 where the id exists there.
  static ClassTable parse(std::string_view text, const std::string& path);
  static ClassTable load(const std::string& path);

  void add(ClassInfo info);  // throws InvalidArgument on a duplicate id or name
  const std::vector<ClassInfo>& entries() const { return entries_; }  // sorted by id
  bool contains(std::int32_t id) const { return find(id) != nullptr; }
  const ClassInfo* find(std::int32_t id) const;
  std::optional<std::int32_t> idOf(std::string_view name) const;
  // The class name, or "class<id>" for an unknown id (never throws: used in messages and file names).
  std::string name(std::int32_t id) const;
  Rgb color(std::int32_t id) const;
  std::int32_t maxId() const { return entries_.empty() ? 0 : entries_.back().id; }
  bool operator==(const ClassTable&) const = default;

 private:
  std::vector<ClassInfo> entries_;
};

// Classes treated as static structure: carried over, never searched (docs/stages.md, "Conventions").
using StaticClassSet = std::set<std::int32_t>;
// The reference's default: unlabelled, wall, floor, cabinet, door, window, bookshelf, picture, counter,
// shelves, ceiling.
StaticClassSet defaultStaticClasses();

}  // namespace rescan
