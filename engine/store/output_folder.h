#pragma once
// An output folder claimed for one run (docs/cli.md, "Output folders"):
//   - inputs are never outputs: the folder may not be, or lie inside, a folder the run reads (a dataset,
//     a model store), nor hold a file or store the run reads;
//   - no symbolic link inside it leads out of it (outputs would land elsewhere);
//   - one run at a time: <out>/.rescan.lock holds the pid of the run, locked with flock(2), so a lock left
//     by a killed run is free again and is taken over;
//   - or, for the shards of one batch (`rescan batch --shard i/n`, engine/pipeline/batch.h), one run per
//     shard: every shard holds .rescan.lock shared (so no whole-folder run starts beside them) and its own
//     <out>/.rescan.shard-<i>-of-<n>.lock exclusively (so the same shard cannot run twice);
//   - the staging debris of earlier crashed runs (`<name>.tmp-<pid>-<n>`, fs::stagingPath) is removed: by a
//     whole-folder run anywhere in the folder, by a shard only among what that shard writes (its `owned`
//     paths), since the other shards may be writing beside it, on other machines whose pids mean nothing
//     here.
#include <cstddef>
#include <filesystem>
#include <vector>

namespace rescan::store {

struct OutputInputs {
  // Folders the run reads: the output may not be one of them or lie inside one (a dataset root).
  std::vector<std::filesystem::path> folders;
  // Files and folders the run reads that must also not lie inside the output (a scan, a model store):
  // the run would overwrite or replace them.
  std::vector<std::filesystem::path> apart;
};

// Throws InvalidArgument naming both paths when `out` is, or lies inside, one of inputs.folders, or one
// of inputs.folders / inputs.apart lies inside (or is) `out`. A dataset root above a file in inputs.apart
// (a folder holding scene_list.txt) counts as an input folder too. Paths are compared after resolving
// symbolic links, so another spelling of the same folder is caught.
void refuseOutputInInputs(const std::filesystem::path& out, const OutputInputs& inputs);

// Throws InvalidArgument naming the first symbolic link inside `folder` (searched recursively, links
// not followed) whose target lies outside it. Nothing to do when `folder` does not exist.
void refuseLinksOutOf(const std::filesystem::path& folder);

// Removes entries named `<name>.tmp-<pid>-<n>` under `folder` (recursively) whose process is not
// running. Returns how many were removed.
std::size_t removeStagingDebris(const std::filesystem::path& folder);
// The same for the staging siblings of one folder replaced as a whole (a model store written by
// saveModel): entries `<target name>.tmp-<pid>-<n>` beside `target`, not searched further.
std::size_t removeStagingDebrisBeside(const std::filesystem::path& target);
// The same for a set of paths one run alone writes (files or folders, existing or not): the staging
// siblings of each (`<name>.tmp-<pid>-<n>`, `<name>.old.tmp-<pid>-<n>`) and, in each owned folder, every
// staging entry inside (removeStagingDebris). Each folder holding owned paths is listed once.
std::size_t removeStagingDebrisOf(const std::vector<std::filesystem::path>& owned);

// One shard of a batch split across runs that share the output folder.
struct OutputShard {
  int index = 0;  // 0-based ...
  int count = 1;  // ... of this many (> 1; a count of 1 is the whole folder: use the one-argument OutputLock)
  // Everything this shard writes inside the folder (its scenes' folders, its baseline files and reports);
  // the shard removes staging debris there only (removeStagingDebrisOf).
  std::vector<std::filesystem::path> owned;
};

// "<folder>/.rescan.shard-<index + 1>-of-<count>.lock"
std::filesystem::path shardLockPath(const std::filesystem::path& folder, int index, int count);

// Holds <folder>/.rescan.lock for its lifetime: creates `folder`, takes the lock (IoError naming the
// holder's pid when another live process has it: another whole-folder run, or the shards of a batch), then
// checks links (refuseLinksOutOf) and removes debris (removeStagingDebris, and the lock files of killed
// shards). The lock file is removed again by the destructor.
//
// With a shard: takes .rescan.lock shared (IoError naming the pid of a whole-folder run that has it), then
// shardLockPath exclusively (IoError naming the pid of the other run of the same shard), refuses a folder
// in which a live shard of another split (another count) works (IoError naming it: its scenes overlap this
// shard's), checks links and removes the debris of `shard.owned` only. The destructor removes the shard's
// lock file, and .rescan.lock when no other shard holds it any more.
class OutputLock {
 public:
  explicit OutputLock(const std::filesystem::path& folder);
  OutputLock(const std::filesystem::path& folder, const OutputShard& shard);
  ~OutputLock();
  OutputLock(const OutputLock&) = delete;
  OutputLock& operator=(const OutputLock&) = delete;
  std::size_t debrisRemoved() const { return debris_; }

 private:
  std::filesystem::path path_;        // .rescan.lock
  std::filesystem::path shard_path_;  // the shard's lock file (empty: a whole-folder run)
  int fd_ = -1, shard_fd_ = -1;
  std::size_t debris_ = 0;
};

}  // namespace rescan::store
