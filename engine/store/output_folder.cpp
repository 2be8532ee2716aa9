// Output folders claimed for one run (output_folder.h).
#include "engine/store/output_folder.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <set>
#include <string>
#include <string_view>
#include <tuple>
#include <system_error>

#include "engine/core/error.h"
#include "engine/core/fs.h"
#include "engine/core/text.h"

namespace rescan::store {
namespace stdfs = std::filesystem;
namespace {

// `p` made absolute with every existing link resolved (the part that does not exist yet kept as written).
stdfs::path resolved(const stdfs::path& p) {
  std::error_code ec;
  stdfs::path r = stdfs::weakly_canonical(stdfs::absolute(p, ec), ec);
  if (ec) r = stdfs::absolute(p).lexically_normal();
  return r;
}

// True when `inner` is `outer` or lies inside it (both resolved).
bool within(const stdfs::path& inner, const stdfs::path& outer) {
  auto i = inner.begin();
  for (auto o = outer.begin(); o != outer.end(); ++o, ++i) {
    if (o->empty()) continue;  // a trailing separator
    if (i == inner.end() || *i != *o) return false;
  }
  return true;
}

std::string shown(const stdfs::path& p) { return text::printable(p.string()); }

bool alive(long pid) {
  if (pid <= 0) return false;
  return ::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM;
}

// The pid of a staging name "<name>.tmp-<pid>-<n>", or -1 when `name` is not one.
long stagingPid(std::string_view name) {
  const std::size_t at = name.rfind(".tmp-");
  if (at == std::string_view::npos || at == 0) return -1;
  const std::string_view rest = name.substr(at + 5);
  const std::size_t dash = rest.find('-');
  if (dash == std::string_view::npos || dash == 0 || dash + 1 >= rest.size()) return -1;
  long pid = 0;
  for (std::size_t i = 0; i < rest.size(); ++i) {
    const char c = rest[i];
    if (i == dash) continue;
    if (c < '0' || c > '9') return -1;
    if (i < dash && pid < 100000000) pid = pid * 10 + (c - '0');
  }
  return pid;
}

}  // namespace

void refuseOutputInInputs(const stdfs::path& out, const OutputInputs& inputs) {
  const stdfs::path o = resolved(out);
  std::vector<stdfs::path> folders = inputs.folders;
  for (const auto& f : inputs.apart) {  // a dataset root above an input file is an input folder
    std::error_code ec;
    for (stdfs::path d = resolved(f).parent_path(); !d.empty() && d != d.root_path(); d = d.parent_path())
      if (stdfs::is_regular_file(d / "scene_list.txt", ec)) {
        folders.push_back(d);
        break;
      }
  }
  for (const auto& f : folders) {
    const stdfs::path in = resolved(f);
    if (within(o, in))
      throw InvalidArgument(shown(out) + ": output folder is " + (o == in ? "the" : "inside the") + " input " +
                            shown(f) + "; outputs never go into an input: choose another --out");
    if (within(in, o))
      throw InvalidArgument(shown(out) + ": output folder holds the input " + shown(f) +
                            "; outputs never go around an input: choose another --out");
  }
  for (const auto& f : inputs.apart) {
    const stdfs::path in = resolved(f);
    if (within(in, o))
      throw InvalidArgument(shown(out) + ": output folder holds the input " + shown(f) +
                            ", which the run would overwrite; choose another --out");
  }
}

void refuseLinksOutOf(const stdfs::path& folder) {
  std::error_code ec;
  if (!stdfs::is_directory(folder, ec)) return;
  const stdfs::path root = resolved(folder);
  stdfs::recursive_directory_iterator it(folder, stdfs::directory_options::skip_permission_denied, ec), end;
  for (; !ec && it != end; it.increment(ec)) {
    if (!it->is_symlink(ec)) continue;
    const stdfs::path target = resolved(it->path());
    if (!within(target, root))
      throw InvalidArgument(shown(it->path()) + ": a symbolic link to " + shown(target) + ", outside the output folder " +
                            shown(folder) + "; outputs never follow a link out of --out: remove it");
  }
}

std::size_t removeStagingDebris(const stdfs::path& folder) {
  std::error_code ec;
  if (!stdfs::is_directory(folder, ec)) return 0;
  std::vector<stdfs::path> debris;
  stdfs::recursive_directory_iterator it(folder, stdfs::directory_options::skip_permission_denied, ec), end;
  for (; !ec && it != end; it.increment(ec)) {
    const long pid = stagingPid(it->path().filename().string());
    if (pid < 0 || pid == static_cast<long>(::getpid()) || alive(pid)) continue;
    debris.push_back(it->path());
    if (it->is_directory(ec) && !it->is_symlink(ec)) it.disable_recursion_pending();
  }
  for (const auto& d : debris) stdfs::remove_all(d, ec);
  return debris.size();
}

std::size_t removeStagingDebrisBeside(const stdfs::path& target) {
  const stdfs::path t = stdfs::absolute(target).lexically_normal();
  const stdfs::path parent = t.has_filename() ? t.parent_path() : t.parent_path().parent_path();
  const std::string prefix = (t.has_filename() ? t.filename() : t.parent_path().filename()).string() + ".";
  std::error_code ec;
  std::vector<stdfs::path> debris;
  for (stdfs::directory_iterator it(parent, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.rfind(prefix, 0) != 0) continue;
    // "<name>.tmp-<pid>-<n>" or, from replaceDirectory's fallback, "<name>.old.tmp-<pid>-<n>"
    const std::string rest = name.substr(prefix.size());
    if (rest.rfind("tmp-", 0) != 0 && rest.rfind("old.tmp-", 0) != 0) continue;
    const long pid = stagingPid(name);
    if (pid < 0 || pid == static_cast<long>(::getpid()) || alive(pid)) continue;
    debris.push_back(it->path());
  }
  for (const auto& d : debris) stdfs::remove_all(d, ec);
  return debris.size();
}

std::size_t removeStagingDebrisOf(const std::vector<stdfs::path>& owned) {
  std::map<stdfs::path, std::set<std::string>> beside;  // parent folder -> names owned in it
  std::size_t removed = 0;
  std::error_code ec;
  for (const auto& o : owned) {
    const stdfs::path p = stdfs::absolute(o).lexically_normal();
    const stdfs::path t = p.has_filename() ? p : p.parent_path();
    beside[t.parent_path()].insert(t.filename().string());
    if (stdfs::is_directory(stdfs::symlink_status(t, ec))) removed += removeStagingDebris(t);
  }
  for (const auto& [parent, names] : beside) {
    std::vector<stdfs::path> debris;
    for (stdfs::directory_iterator it(parent, ec), end; !ec && it != end; it.increment(ec)) {
      const std::string name = it->path().filename().string();
      const long pid = stagingPid(name);
      if (pid < 0 || pid == static_cast<long>(::getpid()) || alive(pid)) continue;
      // "<name>.tmp-<pid>-<n>" or, from replaceDirectory's fallback, "<name>.old.tmp-<pid>-<n>"
      std::string base = name.substr(0, name.rfind(".tmp-"));
      if (!names.count(base) && base.size() > 4 && base.ends_with(".old")) base.resize(base.size() - 4);
      if (names.count(base)) debris.push_back(it->path());
    }
    for (const auto& d : debris) stdfs::remove_all(d, ec);
    removed += debris.size();
  }
  return removed;
}

stdfs::path shardLockPath(const stdfs::path& folder, int index, int count) {
  return folder / (".rescan.shard-" + std::to_string(index + 1) + "-of-" + std::to_string(count) + ".lock");
}

namespace {

// Opens `path` (created when missing) and takes the flock `how` (LOCK_SH or LOCK_EX) on it without waiting.
// Returns the descriptor, or -1 when another process holds a conflicting lock. The holder before us may
// have removed the file after we opened it: then our lock is on a file no one else sees, so the lock is
// taken again on the file that is there now. Throws IoError (EnvironmentError) for other failures.
int lockFile(const stdfs::path& path, int how) {
  for (int attempt = 0;; ++attempt) {
    const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0644);
    if (fd < 0) fs::throwFileError(path, "cannot create the lock file", errno);
    if (::flock(fd, how | LOCK_NB) != 0) {
      const int err = errno;
      ::close(fd);
      if (err != EWOULDBLOCK) fs::throwFileError(path, "cannot lock", err);
      return -1;
    }
    struct stat mine {}, there {};
    if (::fstat(fd, &mine) == 0 && ::stat(path.c_str(), &there) == 0 && mine.st_ino == there.st_ino &&
        mine.st_dev == there.st_dev)
      return fd;
    ::close(fd);
    if (attempt > 100) throw IoError(shown(path) + ": lock file keeps changing; is another run starting?");
  }
}

// The pid written in a lock file, as text ("" when there is none).
std::string lockHolder(const stdfs::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW);
  if (fd < 0) return {};
  char buf[32] = {};
  const ::ssize_t n = ::pread(fd, buf, sizeof buf - 1, 0);
  ::close(fd);
  if (n <= 0) return {};
  const long pid = std::strtol(buf, nullptr, 10);
  return pid > 0 ? std::to_string(pid) : std::string();
}

// Shard lock files in `folder`: (path, index 0-based, count) of every ".rescan.shard-<i>-of-<n>.lock".
struct ShardLockFile {
  stdfs::path path;
  int index = 0, count = 0;
};
std::vector<ShardLockFile> shardLockFiles(const stdfs::path& folder) {
  std::vector<ShardLockFile> out;
  std::error_code ec;
  for (stdfs::directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    int i = 0, n = 0, used = 0;
    if (std::sscanf(name.c_str(), ".rescan.shard-%d-of-%d.lock%n", &i, &n, &used) == 2 &&
        used == static_cast<int>(name.size()) && i >= 1 && i <= n)
      out.push_back({it->path(), i - 1, n});
  }
  std::sort(out.begin(), out.end(), [](const ShardLockFile& a, const ShardLockFile& b) {
    return std::tie(a.count, a.index) < std::tie(b.count, b.index);
  });
  return out;
}

[[noreturn]] void throwInUse(const stdfs::path& folder, const std::string& holder, const stdfs::path& lock,
                             const std::string& what = "") {
  throw IoError(shown(folder) + ": output folder is in use by another rescan run (pid " +
                (holder.empty() ? std::string("unknown") : holder) + ", lock " + shown(lock) + what +
                "); wait for it to finish or choose another --out");
}

void writePid(int fd, const stdfs::path& path) {
  const std::string pid = std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd, 0) != 0 || ::pwrite(fd, pid.data(), pid.size(), 0) != static_cast<::ssize_t>(pid.size()))
    fs::throwFileError(path, "cannot write the lock file", errno);
}

void createFolder(const stdfs::path& folder) {
  std::error_code ec;
  stdfs::create_directories(folder, ec);
  if (ec) fs::throwFileError(folder, "cannot create output folder", ec.value());
}

}  // namespace

OutputLock::OutputLock(const stdfs::path& folder) : path_(folder / ".rescan.lock") {
  createFolder(folder);
  fd_ = lockFile(path_, LOCK_EX);
  if (fd_ < 0) {
    std::string holder = lockHolder(path_);
    if (!holder.empty()) throwInUse(folder, holder, path_);
    // Shards hold it shared and leave it empty: name them by their own lock files.
    std::string shards;
    for (const auto& f : shardLockFiles(folder)) {
      const std::string pid = lockHolder(f.path);
      if (pid.empty()) continue;
      shards += std::string(shards.empty() ? "" : ", ") + pid + " (shard " + std::to_string(f.index + 1) + " of " +
                std::to_string(f.count) + ")";
    }
    throwInUse(folder, shards, path_, shards.empty() ? "" : ", shards of a batch");
  }
  try {
    writePid(fd_, path_);
    refuseLinksOutOf(folder);
    debris_ = removeStagingDebris(folder);
    // Every live shard holds .rescan.lock shared, so with it held exclusively a shard's lock file is
    // one left by a killed shard.
    for (const auto& f : shardLockFiles(folder))
      if (::unlink(f.path.c_str()) == 0) ++debris_;
  } catch (...) {
    ::unlink(path_.c_str());
    ::close(fd_);
    throw;
  }
}

OutputLock::OutputLock(const stdfs::path& folder, const OutputShard& shard)
    : path_(folder / ".rescan.lock"), shard_path_(shardLockPath(folder, shard.index, shard.count)) {
  if (shard.count < 2 || shard.index < 0 || shard.index >= shard.count)
    throw InvalidArgument("store::OutputLock: shard " + std::to_string(shard.index) + " of " +
                          std::to_string(shard.count) + " is not a shard of a split folder");
  createFolder(folder);
  fd_ = lockFile(path_, LOCK_SH);
  if (fd_ < 0) throwInUse(folder, lockHolder(path_), path_);
  try {
    // A pid left by a killed whole-folder run would be taken for a holder: the shared file names no one.
    if (::ftruncate(fd_, 0) != 0) fs::throwFileError(path_, "cannot write the lock file", errno);
    shard_fd_ = lockFile(shard_path_, LOCK_EX);
    if (shard_fd_ < 0) throwInUse(folder, lockHolder(shard_path_), shard_path_, ", the same shard");
    writePid(shard_fd_, shard_path_);
    // A live shard of another split writes some of this shard's scenes too. Its lock is held exclusively
    // while it runs, so a shared lock on it fails; one that is free is left from a killed run.
    for (const auto& f : shardLockFiles(folder)) {
      if (f.count == shard.count) continue;
      const int probe = ::open(f.path.c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW);
      if (probe < 0) continue;
      const bool held = ::flock(probe, LOCK_SH | LOCK_NB) != 0 && errno == EWOULDBLOCK;
      ::close(probe);
      if (held)
        throwInUse(folder, lockHolder(f.path), f.path,
                   ", shard " + std::to_string(f.index + 1) + " of " + std::to_string(f.count) +
                       " of another split; shards share a folder only with shards of the same --shard i/" +
                       std::to_string(shard.count));
    }
    refuseLinksOutOf(folder);
    debris_ = removeStagingDebrisOf(shard.owned);
  } catch (...) {
    if (shard_fd_ >= 0) {
      ::unlink(shard_path_.c_str());
      ::close(shard_fd_);
    }
    ::close(fd_);
    throw;
  }
}

OutputLock::~OutputLock() {
  if (shard_fd_ >= 0) {
    ::unlink(shard_path_.c_str());  // while still holding it, as below
    ::close(shard_fd_);
    // The last shard out removes .rescan.lock: only when it can have it alone (no other shard holds it).
    struct stat mine {}, there {};
    if (::flock(fd_, LOCK_EX | LOCK_NB) == 0 && ::fstat(fd_, &mine) == 0 && ::stat(path_.c_str(), &there) == 0 &&
        mine.st_ino == there.st_ino && mine.st_dev == there.st_dev)
      ::unlink(path_.c_str());
    ::close(fd_);
    return;
  }
  if (fd_ < 0) return;
  ::unlink(path_.c_str());  // while still holding it: a waiting run then locks a fresh file
  ::close(fd_);
}

}  // namespace rescan::store
