#include "engine/core/fs.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <stdio.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <ostream>
#include <streambuf>

#include "engine/core/error.h"

namespace rescan::fs {
namespace {
std::atomic<std::uint64_t> g_counter{0};

// A stream buffer writing to a descriptor that keeps the errno of the first failed write (an ofstream
// loses it), so a full disk is told as one.
struct FdBuf : std::streambuf {
  explicit FdBuf(int f) : fd(f) { setp(buffer, buffer + sizeof buffer); }
  int fd;
  int error = 0;
  char buffer[1 << 16];
  int release() {
    const int f = fd;
    fd = -1;
    return f;
  }
  bool drain() {
    const char* p = pbase();
    while (p < pptr()) {
      const ::ssize_t n = ::write(fd, p, static_cast<std::size_t>(pptr() - p));
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) {
        if (!error) error = n < 0 ? errno : EIO;
        return false;
      }
      p += n;
    }
    setp(buffer, buffer + sizeof buffer);
    return true;
  }
  int_type overflow(int_type c) override {
    if (error || !drain()) return traits_type::eof();
    if (!traits_type::eq_int_type(c, traits_type::eof())) {
      *pptr() = traits_type::to_char_type(c);
      pbump(1);
    }
    return traits_type::not_eof(c);
  }
  int sync() override { return (error || !drain()) ? -1 : 0; }
};

void fsyncPath(const stdfs::path& p, bool directory) {
  const int fd = ::open(p.c_str(), directory ? O_RDONLY | O_DIRECTORY : O_RDONLY);
  if (fd < 0) return;  // best effort: durability, not correctness
  (void)::fsync(fd);
  ::close(fd);
}
}  // namespace

bool isEnvironmentErrno(int err) {
  switch (err) {
    case EACCES: case EPERM: case EROFS: case ENOSPC: case EDQUOT: case EFBIG: case EIO: case EMFILE: case ENFILE:
    case ENOMEM:
      return true;
    default:
      return false;
  }
}

void throwFileError(const stdfs::path& path, const std::string& what, int err) {
  const std::string reason = err ? std::strerror(err) : "unknown reason";
  const std::string message = path.string() + ": " + what + " (" + reason + ")";
  if (isEnvironmentErrno(err)) throw EnvironmentError(message, reason);
  throw IoError(message);
}

namespace {
// Opens `path` for reading without blocking (a FIFO would block in open) and refuses anything but a
// regular file of at most `max_bytes`. Returns the descriptor and fills `st`.
int openRegular(const stdfs::path& path, struct stat& st, std::uint64_t max_bytes) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) throwFileError(path, "cannot open", errno);
  if (::fstat(fd, &st) != 0) {
    const int err = errno;
    ::close(fd);
    throwFileError(path, "cannot stat", err);
  }
  const char* kind = S_ISREG(st.st_mode)    ? nullptr
                     : S_ISDIR(st.st_mode)  ? "is a folder"
                     : S_ISFIFO(st.st_mode) ? "is a FIFO (named pipe)"
                     : S_ISSOCK(st.st_mode) ? "is a socket"
                                            : "is a device";
  if (kind) {
    ::close(fd);
    throw IoError(path.string() + ": " + kind + ", expected a file");
  }
  if (static_cast<std::uint64_t>(st.st_size) > max_bytes) {
    ::close(fd);
    throw IoError(path.string() + ": file of " + std::to_string(st.st_size) + " bytes exceeds the limit of " +
                  std::to_string(max_bytes));
  }
  return fd;
}
}  // namespace

std::string readFile(const stdfs::path& path, std::uint64_t max_bytes) {
  struct stat st {};
  const int fd = openRegular(path, st, max_bytes);
  std::string data(static_cast<std::size_t>(st.st_size), '\0');
  std::size_t got = 0;
  while (got < data.size()) {
    const ::ssize_t n = ::read(fd, data.data() + got, data.size() - got);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int err = n < 0 ? errno : 0;
      ::close(fd);
      if (err) throwFileError(path, "read failed", err);
      throw IoError(path.string() + ": read failed (file shrank while reading)");
    }
    got += static_cast<std::size_t>(n);
  }
  ::close(fd);
  return data;
}

MappedFile::MappedFile(const stdfs::path& path, std::uint64_t max_bytes) {
  struct stat st {};
  const int fd = openRegular(path, st, max_bytes);
  size_ = static_cast<std::size_t>(st.st_size);
  if (size_ > 0) {
    void* p = ::mmap(nullptr, size_, PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, 0);
    if (p == MAP_FAILED) {
      const int err = errno;
      ::close(fd);
      throwFileError(path, "cannot map", err);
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
    if (ec) throwFileError(path.parent_path(), "cannot create folder", ec.value());
  }
  // Every failure names `path`, the file the caller asked for, never the temporary beside it.
  const stdfs::path tmp = stagingPath(path);
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  if (fd < 0) throwFileError(path, "cannot write", errno);
  FdBuf buf(fd);
  try {
    {
      std::ostream out(&buf);
      write(out);
      out.flush();
      if (!out || buf.error) throwFileError(path, "write failed", buf.error ? buf.error : EIO);
    }
    // Delayed write errors (a full disk on some file systems) show up in fsync and close.
    if (::fsync(fd) != 0 && (errno == ENOSPC || errno == EDQUOT || errno == EIO)) throwFileError(path, "write failed", errno);
    const int closed = ::close(buf.release());
    if (closed != 0) throwFileError(path, "write failed", errno);
    if (::rename(tmp.c_str(), path.c_str()) != 0) throwFileError(path, "cannot replace", errno);
  } catch (...) {
    if (buf.fd >= 0) ::close(buf.release());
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
    if (::rename(staged.c_str(), target.c_str()) != 0) throwFileError(target, "cannot move staged folder into place", errno);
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
  if (::rename(target.c_str(), old.c_str()) != 0) throwFileError(target, "cannot move old folder aside", errno);
  if (::rename(staged.c_str(), target.c_str()) != 0) {
    const int err = errno;
    (void)::rename(old.c_str(), target.c_str());
    throwFileError(target, "cannot move staged folder into place", err);
  }
  stdfs::remove_all(old, ec);
}

}  // namespace rescan::fs
