#pragma once
// An output folder claimed for one run (docs/cli.md, "Output folders"):
//   - inputs are never outputs: the folder may not be, or lie inside, a folder the run reads (a dataset,
//     a model store), nor hold a file or store the run reads;
//   - no symbolic link inside it leads out of it (outputs would land elsewhere);
//   - one run at a time: <out>/.rescan.lock holds the pid of the run, locked with flock(2), so a lock left
//     by a killed run is free again and is taken over;
//   - the staging debris of earlier crashed runs (`<name>.tmp-<pid>-<n>`, fs::stagingPath) is removed.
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

// Holds <folder>/.rescan.lock for its lifetime: creates `folder`, takes the lock (IoError naming the
// holder's pid when another live process has it), then checks links (refuseLinksOutOf) and removes
// debris (removeStagingDebris). The lock file is removed again by the destructor.
class OutputLock {
 public:
  explicit OutputLock(const std::filesystem::path& folder);
  ~OutputLock();
  OutputLock(const OutputLock&) = delete;
  OutputLock& operator=(const OutputLock&) = delete;
  std::size_t debrisRemoved() const { return debris_; }

 private:
  std::filesystem::path path_;
  int fd_ = -1;
  std::size_t debris_ = 0;
};

}  // namespace rescan::store
