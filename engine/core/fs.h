#pragma once
// File helpers with the engine's error policy: every failure is an IoError naming the path.
// Writes are atomic: data goes to a temporary file beside the target, is flushed, then renamed over it,
// so a reader (or a crash) sees either the old file or the complete new one, never a half-written one.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <ostream>
#include <string>
#include <string_view>

#include "engine/core/error.h"

namespace rescan::fs {

namespace stdfs = std::filesystem;

// A failure of the machine rather than of the input: no space left, permission denied, a read-only file
// system, a file size limit, an I/O error. It is an IoError (callers that handle every file failure alike
// still catch it), but the CLI exits 1 for it and 2 for other IoErrors. The message names the target
// path (never a temporary one); `reason` is the system's word for it ("No space left on device").
struct EnvironmentError : IoError {
  EnvironmentError(const std::string& message, std::string why) : IoError(message), reason(std::move(why)) {}
  std::string reason;
};

// True for the errno values of environment failures (EACCES, EPERM, EROFS, ENOSPC, EDQUOT, EFBIG, EIO,
// EMFILE, ENFILE, ENOMEM).
bool isEnvironmentErrno(int err);
// Throws EnvironmentError (isEnvironmentErrno(err)) or IoError: "<path>: <what> (<strerror(err)>)".
[[noreturn]] void throwFileError(const stdfs::path& path, const std::string& what, int err);

// Whole file into memory. Throws IoError when it cannot be opened or read, or exceeds `max_bytes`, and
// for anything but a regular file (a folder, a FIFO, a device, a socket: refused without blocking).
std::string readFile(const stdfs::path& path, std::uint64_t max_bytes = (1ull << 36));

// A read-only view of a whole file, memory-mapped (no copy, no zero fill): the fast path for large
// binary inputs. Move-only; the view is valid while the object lives. Same errors as readFile.
class MappedFile {
 public:
  explicit MappedFile(const stdfs::path& path, std::uint64_t max_bytes = (1ull << 36));
  ~MappedFile();
  MappedFile(MappedFile&& o) noexcept;
  MappedFile& operator=(MappedFile&& o) noexcept;
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;
  std::string_view view() const { return {data_, size_}; }

 private:
  const char* data_ = nullptr;
  std::size_t size_ = 0;
};

// Calls `write` with a binary stream on a temporary file in the target's folder, then flushes, fsyncs
// and renames it to `path`. If `write` throws or the stream fails, the temporary is removed, `path` is
// untouched and the error propagates (stream failures as IoError or EnvironmentError naming `path`).
// Parent folders are created.
void writeFileAtomic(const stdfs::path& path, const std::function<void(std::ostream&)>& write);
void writeFileAtomic(const stdfs::path& path, std::string_view bytes);

// A unique, not yet existing path beside `target` ("<target>.tmp-<pid>-<n>"), for staging.
stdfs::path stagingPath(const stdfs::path& target);

// Makes the fully written folder `staged` appear at `target` in one step: atomic exchange of the two
// folders where the file system supports it (renameat2 RENAME_EXCHANGE), else rename the old one aside
// first. The old contents are removed afterwards. `staged` must be on the same file system as `target`.
void replaceDirectory(const stdfs::path& staged, const stdfs::path& target);

}  // namespace rescan::fs
