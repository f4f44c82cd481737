#include "oat/common/file_io.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>

#include "oat/common/error.h"

namespace oat {
namespace {

namespace fs = std::filesystem;

class FileIoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("oat_file_io_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
            "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(FileIoTest, WriteThenReadRoundTripsAndCreatesDirectories) {
  const std::string path = (dir_ / "a" / "b" / "file.txt").string();
  WriteFileAtomically(path, "hello\nworld\n");
  EXPECT_EQ(ReadFile(path), "hello\nworld\n");
  WriteFileAtomically(path, "replaced");
  EXPECT_EQ(ReadFile(path), "replaced");
}

TEST_F(FileIoTest, LeavesNoTemporaryFilesBehind) {
  const std::string path = (dir_ / "file.txt").string();
  WriteFileAtomically(path, "x");
  int count = 0;
  for ([[maybe_unused]] const auto& entry : fs::directory_iterator(dir_)) ++count;
  EXPECT_EQ(count, 1);
}

TEST_F(FileIoTest, MissingFileErrorNamesThePath) {
  const std::string path = (dir_ / "missing.yaml").string();
  try {
    ReadFile(path);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr(path));
  }
}

TEST_F(FileIoTest, FailedWriteKeepsThePreviousFile) {
  fs::create_directories(dir_);
  const std::string path = (dir_ / "keep.txt").string();
  WriteFileAtomically(path, "original");
  // A target whose "parent directory" is a regular file cannot be written.
  EXPECT_THROW(WriteFileAtomically(path + "/child.txt", "new"), Error);
  EXPECT_EQ(ReadFile(path), "original");
}

}  // namespace
}  // namespace oat
