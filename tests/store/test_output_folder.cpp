// Output folders claimed for one run (engine/store/output_folder.h): never inside an input, never through a
// link out of them, one run at a time (or one per shard of a batch), debris of crashed runs removed.
#include "engine/store/output_folder.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fstream>
#include <functional>
#include <string>

#include "engine/core/error.h"
#include "tests/support/fixtures.h"

namespace rescan::store {
namespace {
namespace stdfs = std::filesystem;
using fixtures::contains;
using fixtures::invalidArgumentOf;

void writeText(const stdfs::path& p, const std::string& text) {
  stdfs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << text;
}

// The pid of a process that has exited (and been reaped): no process holds it now.
long deadPid() {
  const pid_t child = ::fork();
  if (child == 0) ::_exit(0);
  int status = 0;
  ::waitpid(child, &status, 0);
  return child;
}

TEST(OutputFolder, RefusesAnOutputInsideOrEqualToAnInput) {
  const auto dir = fixtures::freshDir();
  const auto data = dir / "data";
  writeText(data / "scene_list.txt", "s\n");
  writeText(data / "s" / "gt_segmentation" / "s_0.ply", "");
  // --out <dataset>/<scene>/gt_segmentation would overwrite the ground truth
  const std::string inside = invalidArgumentOf(
      [&] { refuseOutputInInputs(data / "s" / "gt_segmentation", {.folders = {data}, .apart = {}}); });
  EXPECT_TRUE(contains(inside, "output folder is inside the input")) << inside;
  EXPECT_TRUE(contains(invalidArgumentOf([&] { refuseOutputInInputs(data, {.folders = {data}, .apart = {}}); }),
                       "output folder is the input"));
  // Another spelling of the same folder is caught (paths are resolved).
  stdfs::create_directory_symlink(data, dir / "alias");
  EXPECT_FALSE(invalidArgumentOf([&] { refuseOutputInInputs(dir / "alias" / "s", {.folders = {data}, .apart = {}}); })
                   .empty());
  // A scan inside the output would be overwritten; a scan in a dataset makes the dataset an input.
  const auto scan = data / "s" / "gt_segmentation" / "s_0.ply";
  EXPECT_TRUE(contains(invalidArgumentOf([&] { refuseOutputInInputs(data / "s", {.folders = {}, .apart = {scan}}); }),
                       "inside the input"));
  writeText(dir / "loose" / "t0.ply", "");
  EXPECT_TRUE(contains(
      invalidArgumentOf([&] { refuseOutputInInputs(dir / "loose", {.folders = {}, .apart = {dir / "loose" / "t0.ply"}}); }),
      "holds the input"));
  EXPECT_NO_THROW(refuseOutputInInputs(dir / "out", {.folders = {data}, .apart = {scan}}));
}

TEST(OutputFolder, SecondRunIsRefusedNamingTheHolder) {
  const auto out = fixtures::freshDir() / "out";
  {
    const OutputLock first(out);
    try {
      const OutputLock second(out);
      ADD_FAILURE() << "two runs held one output folder";
    } catch (const IoError& e) {
      EXPECT_TRUE(contains(e.what(), "in use by another rescan run (pid " + std::to_string(::getpid()) + ",")) << e.what();
    }
  }
  EXPECT_FALSE(stdfs::exists(out / ".rescan.lock"));  // released
  EXPECT_NO_THROW(OutputLock again(out));
}

TEST(OutputFolder, StaleLockOfADeadRunIsTakenOver) {
  const auto out = fixtures::freshDir() / "out";
  writeText(out / ".rescan.lock", std::to_string(deadPid()) + "\n");
  const OutputLock lock(out);
  std::ifstream in(out / ".rescan.lock");
  long pid = 0;
  in >> pid;
  EXPECT_EQ(pid, static_cast<long>(::getpid()));
}

TEST(OutputFolder, StagingDebrisOfCrashedRunsIsRemoved) {
  const auto out = fixtures::freshDir() / "out";
  const std::string dead = std::to_string(deadPid());
  const std::string mine = std::to_string(::getpid());
  writeText(out / "scene" / ("model.tmp-" + dead + "-3") / "objects" / "chair.6.ply", "half");
  writeText(out / ("step.json.tmp-" + dead + "-0"), "{");
  writeText(out / ("live.json.tmp-" + mine + "-0"), "{");  // a run that is alive (this one)
  writeText(out / "model.tmp-notes.txt", "not a staging name");
  const OutputLock lock(out);
  EXPECT_EQ(lock.debrisRemoved(), 2u);
  EXPECT_FALSE(stdfs::exists(out / "scene" / ("model.tmp-" + dead + "-3")));
  EXPECT_FALSE(stdfs::exists(out / ("step.json.tmp-" + dead + "-0")));
  EXPECT_TRUE(stdfs::exists(out / ("live.json.tmp-" + mine + "-0")));
  EXPECT_TRUE(stdfs::exists(out / "model.tmp-notes.txt"));

  const auto parent = fixtures::freshDir();
  stdfs::create_directories(parent / ("store.tmp-" + dead + "-1"));
  stdfs::create_directories(parent / ("other.tmp-" + dead + "-1"));
  EXPECT_EQ(removeStagingDebrisBeside(parent / "store"), 1u);
  EXPECT_TRUE(stdfs::exists(parent / ("other.tmp-" + dead + "-1")));
}

// The shards of one batch share a folder: each holds its own lock, a second run of the same shard, a
// whole-folder run beside them, and a shard of another split are refused, each naming the holder.
TEST(OutputFolder, ShardsOfOneBatchShareTheFolder) {
  const auto out = fixtures::freshDir() / "out";
  const std::string me = std::to_string(::getpid());
  auto ioErrorOf = [](const std::function<void()>& f) -> std::string {
    try {
      f();
    } catch (const IoError& e) {
      return e.what();
    }
    ADD_FAILURE() << "expected IoError, nothing thrown";
    return {};
  };
  {
    const OutputLock one(out, {.index = 0, .count = 2, .owned = {}});
    const OutputLock two(out, {.index = 1, .count = 2, .owned = {}});
    EXPECT_TRUE(stdfs::exists(shardLockPath(out, 0, 2)));
    EXPECT_EQ(shardLockPath(out, 1, 2).filename().string(), ".rescan.shard-2-of-2.lock");
    std::string msg = ioErrorOf([&] { OutputLock again(out, {.index = 1, .count = 2, .owned = {}}); });
    EXPECT_TRUE(contains(msg, "in use by another rescan run (pid " + me + ", lock " + shardLockPath(out, 1, 2).string()))
        << msg;
    msg = ioErrorOf([&] { OutputLock whole(out); });
    EXPECT_TRUE(contains(msg, "(pid " + me + " (shard 1 of 2), " + me + " (shard 2 of 2)")) << msg;
    msg = ioErrorOf([&] { OutputLock other(out, {.index = 0, .count = 3, .owned = {}}); });
    EXPECT_TRUE(contains(msg, "shard 1 of 2 of another split")) << msg;
    EXPECT_FALSE(stdfs::exists(shardLockPath(out, 0, 3)));  // the refused run leaves no lock behind
  }
  EXPECT_FALSE(stdfs::exists(shardLockPath(out, 0, 2)));
  EXPECT_FALSE(stdfs::exists(out / ".rescan.lock"));  // the last shard out removes it
  {
    const OutputLock whole(out);  // free again for a whole-folder run (rescan report)
    const std::string msg = ioErrorOf([&] { OutputLock shard(out, {.index = 0, .count = 2, .owned = {}}); });
    EXPECT_TRUE(contains(msg, "in use by another rescan run (pid " + me + ", lock " + (out / ".rescan.lock").string()))
        << msg;
  }
  // The lock file of a killed shard is taken over by the next run of that shard ...
  writeText(shardLockPath(out, 1, 2), std::to_string(deadPid()) + "\n");
  {
    const OutputLock taken(out, {.index = 1, .count = 2, .owned = {}});
    std::ifstream in(shardLockPath(out, 1, 2));
    long pid = 0;
    in >> pid;
    EXPECT_EQ(pid, static_cast<long>(::getpid()));
  }
  // ... and removed by a whole-folder run, which no shard can run beside.
  writeText(shardLockPath(out, 0, 3), std::to_string(deadPid()) + "\n");
  const OutputLock whole(out);
  EXPECT_FALSE(stdfs::exists(shardLockPath(out, 0, 3)));
  EXPECT_EQ(whole.debrisRemoved(), 1u);
}

// A shard removes debris only among what it writes itself: a staging file of another shard (on another
// machine its pid is not running here) is left alone.
TEST(OutputFolder, AShardRemovesOnlyItsOwnDebris) {
  const auto out = fixtures::freshDir() / "out";
  const std::string dead = std::to_string(deadPid());
  writeText(out / "mine" / "steps" / ("mine_1.json.tmp-" + dead + "-0"), "{");
  writeText(out / "mine" / ("model.old.tmp-" + dead + "-2") / "model.json", "{");
  writeText(out / "baseline" / ("mine_1.ply.tmp-" + dead + "-1"), "half");
  writeText(out / ("report.shard-1-of-2.json.tmp-" + dead + "-4"), "{");
  writeText(out / "theirs" / "steps" / ("theirs_1.json.tmp-" + dead + "-0"), "{");
  writeText(out / "baseline" / ("theirs_1.ply.tmp-" + dead + "-1"), "half");
  writeText(out / "baseline" / ("mine_10.ply.tmp-" + dead + "-1"), "half");  // another file whose name starts alike
  writeText(out / ("report.shard-2-of-2.json.tmp-" + dead + "-4"), "{");
  const OutputLock lock(out, {.index = 0,
                              .count = 2,
                              .owned = {out / "mine", out / "baseline" / "mine_1.ply", out / "report.shard-1-of-2.json"}});
  EXPECT_EQ(lock.debrisRemoved(), 4u);
  EXPECT_FALSE(stdfs::exists(out / "mine" / "steps" / ("mine_1.json.tmp-" + dead + "-0")));
  EXPECT_FALSE(stdfs::exists(out / "mine" / ("model.old.tmp-" + dead + "-2")));
  EXPECT_FALSE(stdfs::exists(out / "baseline" / ("mine_1.ply.tmp-" + dead + "-1")));
  EXPECT_FALSE(stdfs::exists(out / ("report.shard-1-of-2.json.tmp-" + dead + "-4")));
  EXPECT_TRUE(stdfs::exists(out / "theirs" / "steps" / ("theirs_1.json.tmp-" + dead + "-0")));
  EXPECT_TRUE(stdfs::exists(out / "baseline" / ("theirs_1.ply.tmp-" + dead + "-1")));
  EXPECT_TRUE(stdfs::exists(out / "baseline" / ("mine_10.ply.tmp-" + dead + "-1")));
  EXPECT_TRUE(stdfs::exists(out / ("report.shard-2-of-2.json.tmp-" + dead + "-4")));
}

TEST(OutputFolder, LinksOutOfTheFolderAreRefused) {
  const auto dir = fixtures::freshDir();
  const auto out = dir / "out";
  stdfs::create_directories(out / "scene");
  stdfs::create_directories(dir / "elsewhere");
  stdfs::create_directory_symlink(out / "scene", out / "inside");  // stays inside: fine
  EXPECT_NO_THROW(refuseLinksOutOf(out));
  stdfs::create_directory_symlink(dir / "elsewhere", out / "scene" / "predictions");
  std::string msg = invalidArgumentOf([&] { refuseLinksOutOf(out); });
  EXPECT_TRUE(contains(msg, (out / "scene" / "predictions").string() + ": a symbolic link to")) << msg;
  msg = invalidArgumentOf([&] { OutputLock lock(out); });
  EXPECT_TRUE(contains(msg, "outside the output folder")) << msg;
  EXPECT_FALSE(stdfs::exists(out / ".rescan.lock"));
}

}  // namespace
}  // namespace rescan::store
