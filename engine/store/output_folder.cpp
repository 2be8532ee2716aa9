// Output folders claimed for one run (output_folder.h).
#include "engine/store/output_folder.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <string>
#include <string_view>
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

OutputLock::OutputLock(const stdfs::path& folder) : path_(folder / ".rescan.lock") {
  std::error_code ec;
  stdfs::create_directories(folder, ec);
  if (ec) fs::throwFileError(folder, "cannot create output folder", ec.value());
  for (int attempt = 0;; ++attempt) {
    fd_ = ::open(path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0644);
    if (fd_ < 0) fs::throwFileError(path_, "cannot create the lock file", errno);
    if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      const int err = errno;
      std::string holder;
      char buf[32] = {};
      if (::pread(fd_, buf, sizeof buf - 1, 0) > 0) holder = std::to_string(std::strtol(buf, nullptr, 10));
      ::close(fd_);
      fd_ = -1;
      if (err != EWOULDBLOCK) fs::throwFileError(path_, "cannot lock", err);
      throw IoError(shown(folder) + ": output folder is in use by another rescan run (pid " +
                    (holder.empty() ? std::string("unknown") : holder) + ", lock " + shown(path_) +
                    "); wait for it to finish or choose another --out");
    }
    // The holder before us may have removed the file after we opened it: then our lock is on a file no
    // one else sees. Lock again on the file that is there now.
    struct stat mine {}, there {};
    if (::fstat(fd_, &mine) == 0 && ::stat(path_.c_str(), &there) == 0 && mine.st_ino == there.st_ino &&
        mine.st_dev == there.st_dev)
      break;
    ::close(fd_);
    fd_ = -1;
    if (attempt > 100) throw IoError(shown(path_) + ": lock file keeps changing; is another run starting?");
  }
  const std::string pid = std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd_, 0) != 0 || ::pwrite(fd_, pid.data(), pid.size(), 0) != static_cast<::ssize_t>(pid.size())) {
    const int err = errno;
    ::close(fd_);
    fs::throwFileError(path_, "cannot write the lock file", err);
  }
  try {
    refuseLinksOutOf(folder);
    debris_ = removeStagingDebris(folder);
  } catch (...) {
    ::unlink(path_.c_str());
    ::close(fd_);
    throw;
  }
}

OutputLock::~OutputLock() {
  if (fd_ < 0) return;
  ::unlink(path_.c_str());  // while still holding it: a waiting run then locks a fresh file
  ::close(fd_);
}

}  // namespace rescan::store
