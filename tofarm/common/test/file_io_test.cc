#include "tofarm/common/file_io.h"

#include <gtest/gtest.h>

#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include <filesystem>
#include <string>

namespace tofarm::common {
namespace {

namespace fs = std::filesystem;

class FileIoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("tofarm_file_io_test_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  int EntryCount() const {
    int n = 0;
    for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir_)) ++n;
    return n;
  }
  fs::path dir_;
};

TEST_F(FileIoTest, WriteThenReadIsExactAndLeavesNoTemporary) {
  std::string bytes;
  for (int i = 0; i < 100000; ++i) bytes += static_cast<char>(i * 31);
  bytes[5] = '\0';
  WriteFileAtomically(dir_ / "a.bin", bytes);
  EXPECT_EQ(ReadFile(dir_ / "a.bin"), bytes);
  WriteFileAtomically(dir_ / "a.bin", "short");  // replaces
  EXPECT_EQ(ReadFile(dir_ / "a.bin"), "short");
  WriteFileAtomically(dir_ / "empty", "");
  EXPECT_EQ(ReadFile(dir_ / "empty"), "");
  EXPECT_EQ(EntryCount(), 2);
}

/// Expects ReadFile(path) to throw std::runtime_error whose message holds `text`.
void ExpectReadRefused(const fs::path& path, const std::string& text) {
  try {
    ReadFile(path);
    ADD_FAILURE() << path << " was read";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
  }
}

// Issue #15 (8, 14): a FIFO given as an input blocked for ever, /dev/zero ended in
// std::bad_alloc. Neither is a regular file: refused at once, naming the file.
TEST_F(FileIoTest, ReadRefusesWhatIsNotARegularFileWithoutBlocking) {
  const fs::path fifo = dir_ / "pipe";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  ExpectReadRefused(fifo, "pipe: is a FIFO, expected a regular file");  // would block for ever
  const fs::path zero = dir_ / "zero";
  if (::mknod(zero.c_str(), S_IFCHR | 0600, makedev(1, 5)) != 0) {  // /dev/zero's numbers
    GTEST_SKIP() << "mknod needs root; the device case is not checked";
  }
  ExpectReadRefused(zero, "zero: is a character device");
}

TEST_F(FileIoTest, ReadRefusesAFileOverTheLimit) {
  const fs::path big = dir_ / "big.dat";
  WriteFileAtomically(big, "");
  fs::resize_file(big, kMaxInputFileBytes + 1);  // sparse: nothing is written
  ExpectReadRefused(big, "big.dat: larger than 256 MiB");
}

TEST_F(FileIoTest, FileSetIsWrittenWholeIntoANewFolder) {
  const fs::path set = dir_ / "run" / "set";
  WriteFileSet(set, {{"a.txt", "one"}, {"b.txt", "two"}});
  EXPECT_EQ(ReadFile(set / "a.txt"), "one");
  EXPECT_EQ(ReadFile(set / "b.txt"), "two");
  int entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(set)) ++entries;
  EXPECT_EQ(entries, 2);  // no staging folder left
}

// Issue #15 (5): a failure half-way left new files beside the previous run's. Now a folder in
// the way refuses the set before anything is written: the previous run stays whole.
TEST_F(FileIoTest, FailedFileSetLeavesThePreviousSetWhole) {
  const fs::path set = dir_ / "set";
  WriteFileSet(set, {{"c0.png", "old c0"}, {"truth.yaml", "old truth"}});
  fs::remove(set / "truth.yaml");
  fs::create_directory(set / "truth.yaml");  // in the way of the second file
  EXPECT_THROW(WriteFileSet(set, {{"c0.png", "new c0"}, {"truth.yaml", "new truth"}}),
               std::runtime_error);
  EXPECT_EQ(ReadFile(set / "c0.png"), "old c0");
  const fs::path fifo = set / "cloud.ply";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  fs::remove(set / "truth.yaml");
  try {
    WriteFileSet(set, {{"c0.png", "new c0"}, {"cloud.ply", "x"}});
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("cloud.ply: is a FIFO"), std::string::npos) << e.what();
  }
  EXPECT_EQ(ReadFile(set / "c0.png"), "old c0");
  int entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(set)) ++entries;
  EXPECT_EQ(entries, 2);  // c0.png and the FIFO: no staging folder, no new file
  // A file in the way of the folder itself.
  WriteFileAtomically(dir_ / "plain", "x");
  EXPECT_THROW(WriteFileSet(dir_ / "plain", {{"a", "b"}}), std::runtime_error);
}

TEST_F(FileIoTest, ReadErrorsNameTheFile) {
  try {
    ReadFile(dir_ / "missing.txt");
    FAIL();
  } catch (const std::runtime_error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("missing.txt: no such file"), std::string::npos) << msg;
  }
  try {
    ReadFile(dir_);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("is a directory"), std::string::npos);
  }
}

TEST_F(FileIoTest, FailedWriteKeepsTheOldFileAndLeavesNothingBehind) {
  WriteFileAtomically(dir_ / "keep.txt", "old");
  // A missing folder: nothing is created.
  EXPECT_THROW(WriteFileAtomically(dir_ / "no" / "x.txt", "new"), std::runtime_error);
  // The target is a directory: refused before anything is written.
  fs::create_directories(dir_ / "d" / "sub");
  try {
    WriteFileAtomically(dir_ / "d", "new");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("is a directory"), std::string::npos) << e.what();
  }
  EXPECT_EQ(ReadFile(dir_ / "keep.txt"), "old");
  EXPECT_EQ(EntryCount(), 2);  // keep.txt and d
}

// Issue #15: an output path that is a device was replaced by a regular file (as root, even
// /dev/null). Reproduced with a device node made in the test's own folder (the machine's
// /dev/null and /dev/full are never touched).
TEST_F(FileIoTest, DevicesFifosAndFoldersAreNeverReplaced) {
  const fs::path fifo = dir_ / "fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  try {
    WriteFileAtomically(fifo, "x");
    FAIL() << "a FIFO was replaced";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("is a FIFO; refusing to replace it"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(fs::is_fifo(fifo));
  EXPECT_THROW(WriteFileAtomically(dir_, "x"), std::runtime_error);
  const fs::path full = dir_ / "full";
  if (::mknod(full.c_str(), S_IFCHR | 0600, makedev(1, 7)) == 0) {  // /dev/full's numbers; needs root
    EXPECT_THROW(WriteFileAtomically(full, "x"), std::runtime_error);
    EXPECT_TRUE(fs::is_character_file(full));
  }
  EXPECT_EQ(EntryCount(), fs::exists(full) ? 2 : 1);  // no temporary left
  // A symbolic link is followed: the file it names is replaced, the link stays a link.
  const fs::path target = dir_ / "target.txt", link = dir_ / "link.txt";
  WriteFileAtomically(target, "old");
  fs::create_symlink(target, link);
  WriteFileAtomically(link, "new");
  EXPECT_TRUE(fs::is_symlink(fs::symlink_status(link)));
  EXPECT_EQ(ReadFile(target), "new");
}

TEST_F(FileIoTest, RelativePathWithoutFolderWritesInTheWorkingDirectory) {
  const fs::path old = fs::current_path();
  fs::current_path(dir_);
  WriteFileAtomically("plain.txt", "here");
  fs::current_path(old);
  EXPECT_EQ(ReadFile(dir_ / "plain.txt"), "here");
}

}  // namespace
}  // namespace tofarm::common
