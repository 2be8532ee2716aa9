#include <gtest/gtest.h>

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
