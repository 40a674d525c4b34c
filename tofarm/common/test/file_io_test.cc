#include "tofarm/common/file_io.h"

#include <gtest/gtest.h>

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

TEST_F(FileIoTest, ReadErrorsNameTheFile) {
  try {
    ReadFile(dir_ / "missing.txt");
    FAIL();
  } catch (const std::runtime_error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("missing.txt: cannot open for reading"), std::string::npos) << msg;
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
  // The target is a non-empty directory: rename fails, the temporary is removed.
  fs::create_directories(dir_ / "d" / "sub");
  try {
    WriteFileAtomically(dir_ / "d", "new");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot replace"), std::string::npos) << e.what();
  }
  EXPECT_EQ(ReadFile(dir_ / "keep.txt"), "old");
  EXPECT_EQ(EntryCount(), 2);  // keep.txt and d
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
