// The Rescan dataset layout reader (README, "Formats"). Reads folder structure and small text files only;
// PLY files are opened later by the caller (io::readPointCloud), one step at a time.
#include "engine/store/dataset.h"

#include <algorithm>
#include <charconv>
#include <set>
#include <string_view>
#include <system_error>
#include <utility>

#include "engine/core/error.h"
#include "engine/core/fs.h"
#include "engine/core/text.h"

namespace rescan::store {
namespace stdfs = std::filesystem;
namespace {

std::string_view trim(std::string_view s) {
  const auto ws = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v'; };
  while (!s.empty() && ws(s.front())) s.remove_prefix(1);
  while (!s.empty() && ws(s.back())) s.remove_suffix(1);
  return s;
}

// Splits `text` into lines; a trailing '\r' (CRLF files) is dropped by the callers' trim.
std::vector<std::string_view> splitLines(std::string_view text) {
  std::vector<std::string_view> lines;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t nl = text.find('\n', start);
    if (nl == std::string_view::npos) {
      if (start < text.size()) lines.push_back(text.substr(start));
      break;
    }
    lines.push_back(text.substr(start, nl - start));
    start = nl + 1;
  }
  return lines;
}

// Whitespace-separated tokens.
std::vector<std::string_view> tokens(std::string_view s) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t' || s[i] == '\r')) ++i;
    const std::size_t b = i;
    while (i < s.size() && !(s[i] == ' ' || s[i] == '\t' || s[i] == '\r')) ++i;
    if (i > b) out.push_back(s.substr(b, i - b));
  }
  return out;
}

// A whole token as a non-negative int32, or nothing.
std::optional<std::int32_t> parseId(std::string_view tok) {
  std::int32_t v = 0;
  const auto [p, ec] = std::from_chars(tok.data(), tok.data() + tok.size(), v);
  if (ec != std::errc() || p != tok.data() + tok.size() || v < 0) return std::nullopt;
  return v;
}

bool allDigits(std::string_view s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}

bool isDir(const stdfs::path& p) {
  std::error_code ec;
  return stdfs::is_directory(p, ec);
}

bool isFile(const stdfs::path& p) {
  std::error_code ec;
  return stdfs::is_regular_file(p, ec);
}

std::optional<stdfs::path> ifFile(const stdfs::path& p) {
  if (isFile(p)) return p;
  return std::nullopt;
}

struct ListedScene {
  std::string name;
  int line = 0;
};

std::vector<ListedScene> readSceneList(const stdfs::path& list_path) {
  const std::string text = fs::readFile(list_path);
  const std::string where = list_path.string();
  std::vector<ListedScene> out;
  std::set<std::string> seen;
  int lineno = 0;
  for (std::string_view raw : splitLines(text)) {
    ++lineno;
    std::string_view line = raw;
    if (const auto hash = line.find('#'); hash != std::string_view::npos) line = line.substr(0, hash);
    line = trim(line);
    if (line.empty()) continue;
    const std::string name(line);
    const std::string at = where + ":" + std::to_string(lineno) + ": ";
    if (name == "." || name == ".." || name.find('/') != std::string::npos || name.find('\\') != std::string::npos)
      throw IoError(at + "scene name " + text::quoted(name) + " must be a plain folder name inside the dataset");
    if (!seen.insert(name).second) throw IoError(at + "scene " + text::quoted(name) + " is listed twice");
    out.push_back({name, lineno});
  }
  if (out.empty()) throw IoError(where + ": lists no scenes");
  return out;
}

std::vector<Step> findSteps(const std::string& scene, const stdfs::path& gt_dir) {
  const std::string prefix = scene + "_";
  const std::string suffix = ".ply";
  std::map<int, std::pair<std::string, stdfs::path>> by_k;  // k -> (file name, path)
  std::error_code ec;
  stdfs::directory_iterator it(gt_dir, ec), end;
  if (ec) throw IoError(gt_dir.string() + ": cannot list folder (" + ec.message() + ")");
  for (; it != end; it.increment(ec)) {
    if (ec) throw IoError(gt_dir.string() + ": cannot list folder (" + ec.message() + ")");
    const std::string fname = it->path().filename().string();
    if (fname.size() <= prefix.size() + suffix.size()) continue;
    if (fname.compare(0, prefix.size(), prefix) != 0) continue;
    if (fname.compare(fname.size() - suffix.size(), suffix.size(), suffix) != 0) continue;
    const std::string_view middle =
        std::string_view(fname).substr(prefix.size(), fname.size() - prefix.size() - suffix.size());
    // Other files share the prefix (e.g. "<scene>_0_vh_clean.ply"): only "<scene>_<digits>.ply" is a step.
    if (!allDigits(middle)) continue;
    if (!isFile(it->path())) continue;
    int k = 0;
    const auto [p, perr] = std::from_chars(middle.data(), middle.data() + middle.size(), k);
    if (perr != std::errc() || p != middle.data() + middle.size())
      throw IoError(it->path().string() + ": step number " + text::quoted(middle) + " is out of range");
    auto [slot, inserted] = by_k.emplace(k, std::make_pair(fname, it->path()));
    if (!inserted) {
      const auto& a = std::min(slot->second.first, fname);
      const auto& b = std::max(slot->second.first, fname);
      throw IoError(gt_dir.string() + ": step " + std::to_string(k) + " appears twice ('" + a + "' and '" + b + "')");
    }
  }
  if (by_k.empty())
    throw IoError(gt_dir.string() + ": no step files '" + scene + "_<k>.ply' found");
  std::vector<Step> steps;
  int expected = 0;
  for (const auto& [k, entry] : by_k) {
    if (k != expected) {
      std::string found;
      for (const auto& [kk, e] : by_k) found += (found.empty() ? "" : ", ") + std::to_string(kk);
      throw IoError(gt_dir.string() + ": step " + std::to_string(expected) + " is missing (steps found: " + found +
                    "); steps must be numbered 0..K-1 without gaps");
    }
    Step s;
    s.k = k;
    s.ply = entry.second;
    stdfs::path txt = entry.second;
    txt.replace_extension(".txt");
    s.equivalences = ifFile(txt);
    steps.push_back(std::move(s));
    ++expected;
  }
  return steps;
}

}  // namespace

Equivalences parseEquivalences(const std::string& text, const std::string& path) {
  Equivalences eq;
  std::set<std::int32_t> bases;
  int lineno = 0;
  for (std::string_view raw : splitLines(text)) {
    ++lineno;
    const std::string_view line = trim(raw);
    if (line.empty() || line.front() == '#') continue;
    const std::string at = path + ":" + std::to_string(lineno) + ": ";
    const std::size_t bar = line.find('|');
    if (bar == std::string_view::npos)
      throw IoError(at + "expected 'base | eq1 eq2 ...', got " + text::quoted(line) + " (no '|')");
    const auto left = tokens(line.substr(0, bar));
    if (left.size() != 1)
      throw IoError(at + "expected exactly one base instance id before '|', got " + text::quoted(line));
    const auto base = parseId(left[0]);
    if (!base)
      throw IoError(at + "base instance id " + text::quoted(left[0]) + " is not a non-negative integer");
    if (!bases.insert(*base).second) throw IoError(at + "base instance " + std::to_string(*base) + " is listed twice");
    std::vector<std::int32_t> ids;
    for (std::string_view tok : tokens(line.substr(bar + 1))) {
      const auto id = parseId(tok);
      if (!id) throw IoError(at + "instance id " + text::quoted(tok) + " is not a non-negative integer");
      if (*id == *base || std::find(ids.begin(), ids.end(), *id) != ids.end()) continue;
      ids.push_back(*id);
    }
    // A base with no interchangeable instance carries no information: not stored, so empty() means
    // "nothing may swap".
    if (!ids.empty()) eq.groups.emplace(*base, std::move(ids));
  }
  return eq;
}

Equivalences loadEquivalences(const std::filesystem::path& path) {
  return parseEquivalences(fs::readFile(path), path.string());
}

const Scene* Dataset::find(const std::string& name) const {
  for (const auto& s : scenes)
    if (s.name == name) return &s;
  return nullptr;
}

Dataset openDataset(const std::filesystem::path& root, SceneProblems problems) {
  if (!isDir(root)) throw IoError(root.string() + ": dataset folder does not exist");
  Dataset ds;
  ds.root = root;
  const stdfs::path list_path = root / "scene_list.txt";
  if (!isFile(list_path)) throw IoError(list_path.string() + ": missing (every dataset lists its scenes there)");
  const stdfs::path classes_path = root / "nyu40_classes.txt";
  std::error_code ec;
  if (stdfs::exists(classes_path, ec)) ds.classes = ClassTable::load(classes_path.string());
  else ds.classes = ClassTable::nyu40();

  for (const auto& listed : readSceneList(list_path)) {
    Scene scene;
    scene.name = listed.name;
    scene.dir = root / listed.name;
    const std::string listed_at = " (listed in " + list_path.string() + ":" + std::to_string(listed.line) + ")";
    try {
      if (!isDir(scene.dir)) throw IoError(scene.dir.string() + ": scene folder is missing" + listed_at);
      const stdfs::path gt = scene.dir / "gt_segmentation";
      if (!isDir(gt)) throw IoError(gt.string() + ": gt_segmentation folder is missing" + listed_at);
      scene.steps = findSteps(scene.name, gt);
      scene.truth = ifFile(scene.dir / "truth.json");
    } catch (const IoError& e) {
      if (problems == SceneProblems::kThrow) throw;
      scene.steps.clear();
      scene.problem = e.what();
    }
    ds.scenes.push_back(std::move(scene));
  }
  return ds;
}

}  // namespace rescan::store
