#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/stat.h>

#include <csignal>
#include <stdexcept>

#include "engine/core/error.h"
#include "engine/core/fs.h"
#include "tests/support/fixtures.h"

using namespace rescan;
namespace stdfs = std::filesystem;

TEST(Fs, AtomicWriteReplacesWholeFile) {
  const auto dir = fixtures::freshDir();
  const auto p = dir / "sub" / "a.txt";
  fs::writeFileAtomic(p, "first");
  EXPECT_EQ(fs::readFile(p), "first");
  fs::writeFileAtomic(p, "second, longer");
  EXPECT_EQ(fs::readFile(p), "second, longer");
}

TEST(Fs, FailedWriteLeavesOldFileAndNoTemporary) {
  const auto dir = fixtures::freshDir();
  const auto p = dir / "a.txt";
  fs::writeFileAtomic(p, "keep me");
  EXPECT_THROW(fs::writeFileAtomic(p,
                                   [](std::ostream& out) {
                                     out << "half of it";
                                     throw std::runtime_error("interrupted");
                                   }),
               std::runtime_error);
  EXPECT_EQ(fs::readFile(p), "keep me");
  int files = 0;
  for ([[maybe_unused]] const auto& e : stdfs::directory_iterator(dir)) ++files;
  EXPECT_EQ(files, 1);
}

TEST(Fs, ReadFileErrorsNameThePath) {
  const auto dir = fixtures::freshDir();
  try {
    fs::readFile(dir / "missing.ply");
    FAIL();
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("missing.ply"), std::string::npos);
  }
  EXPECT_THROW(fs::readFile(dir), IoError);
  fs::writeFileAtomic(dir / "big", std::string(100, 'x'));
  EXPECT_THROW(fs::readFile(dir / "big", 10), IoError);
}

TEST(Fs, ReplaceDirectorySwapsWholeFolder) {
  const auto dir = fixtures::freshDir();
  const auto target = dir / "store";
  stdfs::create_directories(target);
  fs::writeFileAtomic(target / "old.txt", "old");
  const auto staged = fs::stagingPath(target);
  stdfs::create_directories(staged);
  fs::writeFileAtomic(staged / "new.txt", "new");
  fs::replaceDirectory(staged, target);
  EXPECT_TRUE(stdfs::exists(target / "new.txt"));
  EXPECT_FALSE(stdfs::exists(target / "old.txt"));
  EXPECT_FALSE(stdfs::exists(staged));
  // Into a place that does not exist yet.
  const auto staged2 = fs::stagingPath(dir / "fresh");
  stdfs::create_directories(staged2);
  fs::replaceDirectory(staged2, dir / "fresh");
  EXPECT_TRUE(stdfs::is_directory(dir / "fresh"));
}

TEST(Fs, MappedFileViewsWholeFile) {
  const auto dir = fixtures::freshDir();
  fs::writeFileAtomic(dir / "a.bin", std::string("abc\0def", 7));
  fs::MappedFile m(dir / "a.bin");
  EXPECT_EQ(m.view(), std::string_view("abc\0def", 7));
  fs::MappedFile moved = std::move(m);
  EXPECT_EQ(moved.view().size(), 7u);
  EXPECT_TRUE(m.view().empty());
  fs::writeFileAtomic(dir / "empty", "");
  EXPECT_TRUE(fs::MappedFile(dir / "empty").view().empty());
  EXPECT_THROW(fs::MappedFile(dir / "missing"), IoError);
  EXPECT_THROW(fs::MappedFile{dir}, IoError);
  EXPECT_THROW(fs::MappedFile(dir / "a.bin", 3), IoError);
}

// A FIFO given as input would block open(2) forever: refused at once, like a folder or a device.
TEST(Fs, FifoAndDevicesAreRefusedWithoutBlocking) {
  const auto dir = fixtures::freshDir();
  const auto fifo = dir / "scan.ply";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const std::string read = fixtures::ioErrorOf([&] { (void)fs::readFile(fifo); });
  EXPECT_TRUE(fixtures::startsWith(read, fifo.string() + ": is a FIFO")) << read;
  const std::string mapped = fixtures::ioErrorOf([&] { fs::MappedFile m(fifo); });
  EXPECT_TRUE(fixtures::startsWith(mapped, fifo.string() + ": is a FIFO")) << mapped;
  const std::string dev = fixtures::ioErrorOf([&] { (void)fs::readFile("/dev/null"); });
  EXPECT_TRUE(fixtures::contains(dev, "is a device")) << dev;
}

// A write that the machine refuses (here a file size limit, as a full disk would) is an EnvironmentError
// (the CLI exits 1 for it) naming the target, not the temporary file beside it; nothing is left behind.
TEST(Fs, RefusedWriteIsAnEnvironmentErrorNamingTheTarget) {
  const auto dir = fixtures::freshDir();
  const auto target = dir / "out" / "big.bin";
  rlimit old{};
  ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &old), 0);
  const auto previous_handler = std::signal(SIGXFSZ, SIG_IGN);  // EFBIG instead of a signal
  rlimit small = old;
  small.rlim_cur = 4096;
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &small), 0);
  std::string message;
  bool environment = false;
  try {
    fs::writeFileAtomic(target, std::string(1 << 20, 'x'));
  } catch (const fs::EnvironmentError& e) {
    environment = true;
    message = e.what();
  } catch (const std::exception& e) {
    message = e.what();
  }
  ::setrlimit(RLIMIT_FSIZE, &old);
  std::signal(SIGXFSZ, previous_handler);
  EXPECT_TRUE(environment) << message;
  EXPECT_TRUE(fixtures::startsWith(message, target.string() + ": write failed (")) << message;
  EXPECT_FALSE(fixtures::contains(message, ".tmp-")) << message;
  EXPECT_FALSE(stdfs::exists(target));
  int files = 0;
  for ([[maybe_unused]] const auto& e : stdfs::directory_iterator(dir / "out")) ++files;
  EXPECT_EQ(files, 0);
}
