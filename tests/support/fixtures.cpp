#include "tests/support/fixtures.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <set>
#include <system_error>
#include <vector>

#include "engine/core/random.h"

namespace rescan::fixtures {
namespace {

// Removes the folders that tests made once they have passed (or were skipped); a failed test keeps its
// folders for inspection. A whole suite run would otherwise leave about a gigabyte a build folder behind.
class RemoveFoldersOfPassedTests : public ::testing::EmptyTestEventListener {
 public:
  void made(const std::filesystem::path& dir, bool shared) { (shared ? shared_ : own_).push_back(dir); }
  void OnTestEnd(const ::testing::TestInfo& info) override {
    removeIf(own_, info.result() != nullptr && !info.result()->Failed());
  }
  void OnTestProgramEnd(const ::testing::UnitTest& unit) override { removeIf(shared_, !unit.Failed()); }

 private:
  static void removeIf(std::vector<std::filesystem::path>& dirs, bool passed) {
    std::error_code ignored;
    if (passed)
      for (const auto& dir : dirs) std::filesystem::remove_all(dir, ignored);
    dirs.clear();
  }
  std::vector<std::filesystem::path> own_, shared_;
};

RemoveFoldersOfPassedTests& cleaner() {
  // Owned by gtest's listener list once appended (it deletes its listeners at exit).
  static RemoveFoldersOfPassedTests* const listener = [] {
    auto* l = new RemoveFoldersOfPassedTests;
    ::testing::UnitTest::GetInstance()->listeners().Append(l);
    return l;
  }();
  return *listener;
}

std::filesystem::path makeDir(const std::string& tag, bool shared) {
  const char* env = std::getenv("RESCAN_TEST_TMP");
  std::filesystem::path base = env ? std::filesystem::path(env) : std::filesystem::temp_directory_path() / "rescan_tests";
  std::string name = "dir";
  if (const auto* info = ::testing::UnitTest::GetInstance()->current_test_info())
    name = std::string(info->test_suite_name()) + "." + info->name();
  for (char& c : name)
    if (c == '/') c = '_';
  if (!tag.empty()) name += "." + tag;
  const auto dir = base / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  cleaner().made(dir, shared);
  return dir;
}

}  // namespace

std::filesystem::path freshDir(const std::string& tag) { return makeDir(tag, false); }

std::filesystem::path sharedDir(const std::string& tag) { return makeDir(tag, true); }

PointCloud seatAndBack(float s) {
  const PointCloud all = concatenate(boxSurface({-0.22f, 0.0f, -0.22f}, {0.22f, 0.45f, 0.22f}, s),
                                     boxSurface({-0.22f, 0.45f, 0.17f}, {0.22f, 0.9f, 0.22f}, s));
  std::vector<std::uint32_t> keep;
  std::set<std::array<long, 3>> seen;
  for (std::uint32_t i = 0; i < all.size(); ++i) {
    const Vec3f& p = all.positions[i];
    const bool bottom = p.y() < 1e-3f;
    const bool between = std::abs(p.y() - 0.45f) < 1e-3f && p.z() > 0.17f - 1e-3f;
    const std::array<long, 3> key{std::lround(p.x() * 1e4f), std::lround(p.y() * 1e4f), std::lround(p.z() * 1e4f)};
    if (!bottom && !between && seen.insert(key).second) keep.push_back(i);
  }
  return subset(all, keep);
}

PointCloud boxSurface(const Vec3f& mn, const Vec3f& mx, float spacing, std::int32_t class_id, std::int32_t instance) {
  PointCloud c;
  for (int axis = 0; axis < 3; ++axis) {
    const int u = (axis + 1) % 3, v = (axis + 2) % 3;
    const int nu = std::max(1, static_cast<int>(std::round((mx[u] - mn[u]) / spacing)));
    const int nv = std::max(1, static_cast<int>(std::round((mx[v] - mn[v]) / spacing)));
    for (int side = 0; side < 2; ++side) {
      for (int i = 0; i <= nu; ++i) {
        for (int j = 0; j <= nv; ++j) {
          Vec3f p;
          p[axis] = side ? mx[axis] : mn[axis];
          p[u] = mn[u] + (mx[u] - mn[u]) * static_cast<float>(i) / static_cast<float>(nu);
          p[v] = mn[v] + (mx[v] - mn[v]) * static_cast<float>(j) / static_cast<float>(nv);
          Vec3f n = Vec3f::Zero();
          n[axis] = side ? 1.f : -1.f;
          c.positions.push_back(p);
          c.normals.push_back(n);
        }
      }
    }
  }
  if (class_id >= 0) c.class_id.assign(c.size(), class_id);
  if (instance != kNoInstance || class_id >= 0) c.instance_id.assign(c.size(), instance);
  return c;
}

PointCloud floorGrid(float half, float spacing) {
  PointCloud f;
  const int n = static_cast<int>(std::lround(2.f * half / spacing));
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      f.positions.push_back({-half + spacing * i, 0.f, -half + spacing * j});
      f.normals.push_back({0.f, 1.f, 0.f});
    }
  return f;
}

TriangleMesh boxMesh(const Vec3f& mn, const Vec3f& mx) {
  TriangleMesh m;
  for (int i = 0; i < 8; ++i)
    m.vertices.positions.emplace_back((i & 1) ? mx.x() : mn.x(), (i & 2) ? mx.y() : mn.y(), (i & 4) ? mx.z() : mn.z());
  // Outward-facing triangles (counter-clockwise seen from outside).
  m.faces = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
             {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  return m;
}

PointCloud randomCloud(std::size_t n, std::uint64_t seed, float lo, float hi) {
  Rng rng(seed);
  PointCloud c;
  c.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    c.positions.emplace_back(rng.uniform(lo, hi), rng.uniform(lo, hi), rng.uniform(lo, hi));
    Vec3f nrm(static_cast<float>(rng.normal()), static_cast<float>(rng.normal()), static_cast<float>(rng.normal()));
    if (nrm.norm() < 1e-6f) nrm = Vec3f::UnitY();
    c.normals.push_back(nrm.normalized());
    c.colors.push_back({static_cast<std::uint8_t>(rng.index(256)), static_cast<std::uint8_t>(rng.index(256)),
                        static_cast<std::uint8_t>(rng.index(256))});
    c.radius.push_back(static_cast<float>(rng.uniform(0.005, 0.02)));
    c.class_id.push_back(static_cast<std::int32_t>(rng.index(41)));
    const auto inst = static_cast<std::int32_t>(rng.index(51)) - 1;
    c.instance_id.push_back(inst < 0 ? kNoInstance : inst);
  }
  return c;
}

PointCloud segmentedRoom(float s) {
  PointCloud room;
  auto add = [&](const PointCloud& part) { room = concatenate(room, part); };
  add(boxSurface({0, -0.02f, 0}, {4, 0, 4}, s, 2, 4));        // floor slab
  add(boxSurface({-0.02f, 0, 0}, {0, 2.5f, 4}, s, 1, 0));     // walls
  add(boxSurface({4, 0, 0}, {4.02f, 2.5f, 4}, s, 1, 1));
  add(boxSurface({0, 0, -0.02f}, {4, 2.5f, 0}, s, 1, 2));
  add(boxSurface({0, 0, 4}, {4, 2.5f, 4.02f}, s, 1, 3));
  add(boxSurface({1.5f, 0, 1.5f}, {2.5f, 0.75f, 2.3f}, s, 7, 5));   // table
  add(boxSurface({1.0f, 0, 1.7f}, {1.4f, 0.9f, 2.1f}, s, 5, 6));    // chair
  add(boxSurface({2.6f, 0, 1.7f}, {3.0f, 0.9f, 2.1f}, s, 5, 7));    // chair
  return room;
}

}  // namespace rescan::fixtures
