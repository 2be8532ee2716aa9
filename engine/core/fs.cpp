#include "engine/core/fs.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <stdio.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>

#include "engine/core/error.h"

namespace rescan::fs {
namespace {
std::atomic<std::uint64_t> g_counter{0};

std::string why() { return std::strerror(errno); }

void fsyncPath(const stdfs::path& p, bool directory) {
  const int fd = ::open(p.c_str(), directory ? O_RDONLY | O_DIRECTORY : O_RDONLY);
  if (fd < 0) return;  // best effort: durability, not correctness
  (void)::fsync(fd);
  ::close(fd);
}
}  // namespace

std::string readFile(const stdfs::path& path, std::uint64_t max_bytes) {
  std::error_code ec;
  if (stdfs::is_directory(path, ec)) throw IoError(path.string() + ": is a folder, expected a file");
  std::ifstream f(path, std::ios::binary);
  if (!f) throw IoError(path.string() + ": cannot open (" + why() + ")");
  f.seekg(0, std::ios::end);
  const std::streamoff size = f.tellg();
  if (size < 0) throw IoError(path.string() + ": cannot determine file size");
  if (static_cast<std::uint64_t>(size) > max_bytes)
    throw IoError(path.string() + ": file of " + std::to_string(size) + " bytes exceeds the limit of " +
                  std::to_string(max_bytes));
  f.seekg(0, std::ios::beg);
  std::string data(static_cast<std::size_t>(size), '\0');
  if (size > 0 && !f.read(data.data(), size)) throw IoError(path.string() + ": read failed");
  return data;
}

MappedFile::MappedFile(const stdfs::path& path, std::uint64_t max_bytes) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw IoError(path.string() + ": cannot open (" + why() + ")");
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    const std::string reason = why();
    ::close(fd);
    throw IoError(path.string() + ": cannot stat (" + reason + ")");
  }
  if (S_ISDIR(st.st_mode)) {
    ::close(fd);
    throw IoError(path.string() + ": is a folder, expected a file");
  }
  if (static_cast<std::uint64_t>(st.st_size) > max_bytes) {
    ::close(fd);
    throw IoError(path.string() + ": file of " + std::to_string(st.st_size) + " bytes exceeds the limit of " +
                  std::to_string(max_bytes));
  }
  size_ = static_cast<std::size_t>(st.st_size);
  if (size_ > 0) {
    void* p = ::mmap(nullptr, size_, PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, 0);
    if (p == MAP_FAILED) {
      const std::string reason = why();
      ::close(fd);
      throw IoError(path.string() + ": cannot map (" + reason + ")");
    }
    data_ = static_cast<const char*>(p);
  }
  ::close(fd);
}

MappedFile::~MappedFile() {
  if (data_) ::munmap(const_cast<char*>(data_), size_);
}
MappedFile::MappedFile(MappedFile&& o) noexcept : data_(o.data_), size_(o.size_) {
  o.data_ = nullptr;
  o.size_ = 0;
}
MappedFile& MappedFile::operator=(MappedFile&& o) noexcept {
  if (this != &o) {
    if (data_) ::munmap(const_cast<char*>(data_), size_);
    data_ = o.data_;
    size_ = o.size_;
    o.data_ = nullptr;
    o.size_ = 0;
  }
  return *this;
}

stdfs::path stagingPath(const stdfs::path& target) {
  for (;;) {
    stdfs::path p = target;
    p += ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(g_counter.fetch_add(1));
    std::error_code ec;
    if (!stdfs::exists(p, ec)) return p;
  }
}

void writeFileAtomic(const stdfs::path& path, const std::function<void(std::ostream&)>& write) {
  std::error_code ec;
  if (path.has_parent_path()) {
    stdfs::create_directories(path.parent_path(), ec);
    if (ec) throw IoError(path.parent_path().string() + ": cannot create folder (" + ec.message() + ")");
  }
  const stdfs::path tmp = stagingPath(path);
  try {
    {
      std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
      if (!out) throw IoError(path.string() + ": cannot create temporary file " + tmp.string() + " (" + why() + ")");
      write(out);
      out.flush();
      if (!out) throw IoError(path.string() + ": write failed (disk full?)");
    }
    fsyncPath(tmp, false);
    if (::rename(tmp.c_str(), path.c_str()) != 0) throw IoError(path.string() + ": cannot rename temporary file (" + why() + ")");
  } catch (...) {
    stdfs::remove(tmp, ec);
    throw;
  }
  fsyncPath(path.has_parent_path() ? path.parent_path() : stdfs::path("."), true);
}

void writeFileAtomic(const stdfs::path& path, std::string_view bytes) {
  writeFileAtomic(path, [&](std::ostream& out) { out.write(bytes.data(), static_cast<std::streamsize>(bytes.size())); });
}

void replaceDirectory(const stdfs::path& staged, const stdfs::path& target) {
  std::error_code ec;
  if (!stdfs::is_directory(staged, ec)) throw IoError(staged.string() + ": staged folder does not exist");
  if (!stdfs::exists(target, ec)) {
    if (::rename(staged.c_str(), target.c_str()) != 0)
      throw IoError(target.string() + ": cannot move staged folder into place (" + why() + ")");
    return;
  }
  if (!stdfs::is_directory(target, ec)) throw IoError(target.string() + ": exists and is not a folder");
#ifdef RENAME_EXCHANGE
  if (::renameat2(AT_FDCWD, staged.c_str(), AT_FDCWD, target.c_str(), RENAME_EXCHANGE) == 0) {
    stdfs::remove_all(staged, ec);  // now holds the old contents
    return;
  }
#endif
  // Fallback: two renames. A crash between them leaves the old store at "<target>.old-*".
  const stdfs::path old = stagingPath(stdfs::path(target.string() + ".old"));
  if (::rename(target.c_str(), old.c_str()) != 0) throw IoError(target.string() + ": cannot move old folder aside (" + why() + ")");
  if (::rename(staged.c_str(), target.c_str()) != 0) {
    const std::string reason = why();
    (void)::rename(old.c_str(), target.c_str());
    throw IoError(target.string() + ": cannot move staged folder into place (" + reason + ")");
  }
  stdfs::remove_all(old, ec);
}

}  // namespace rescan::fs
