#include "src/core/file_io.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "src/core/error.h"
#include "tests/core/test_util.h"

namespace dlppf {
namespace {
namespace fs = std::filesystem;

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected a dlppf::Error";
  return "";
}

TEST(FileIoTest, WriteAndReadRoundTripBinaryBytes) {
  const std::string dir = testing_util::MakeTempDir();
  const std::string path = dir + "/a/b/c/data.bin";  // parents are created
  std::string bytes("hello\0world\n\xff\x01", 14);
  WriteFileAtomic(path, bytes);
  EXPECT_TRUE(FileExists(path));
  EXPECT_TRUE(DirectoryExists(dir + "/a/b/c"));
  EXPECT_EQ(ReadFileToString(path), bytes);
  WriteFileAtomic(path, "second");  // overwrite
  EXPECT_EQ(ReadFileToString(path), "second");
  WriteFileAtomic(path, "");
  EXPECT_EQ(ReadFileToString(path), "");
  // No temporary files are left next to the target.
  int entries = 0;
  for (const auto& e : fs::directory_iterator(dir + "/a/b/c")) {
    ++entries;
    EXPECT_EQ(e.path().filename(), "data.bin");
  }
  EXPECT_EQ(entries, 1);
}

TEST(FileIoTest, ReadErrorsNameThePath) {
  const std::string dir = testing_util::MakeTempDir();
  const std::string missing = dir + "/missing.json";
  std::string msg = ErrorOf([&] { ReadFileToString(missing); });
  EXPECT_NE(msg.find(missing), std::string::npos) << msg;
  EXPECT_NE(msg.find("not found"), std::string::npos) << msg;
  msg = ErrorOf([&] { ReadFileToString(dir); });
  EXPECT_NE(msg.find(dir), std::string::npos) << msg;
  EXPECT_NE(msg.find("directory"), std::string::npos) << msg;
  EXPECT_FALSE(FileExists(missing));
  EXPECT_FALSE(FileExists(dir));
  EXPECT_TRUE(DirectoryExists(dir));
  EXPECT_FALSE(DirectoryExists(missing));
}

TEST(FileIoTest, WriteOntoADirectoryFails) {
  const std::string dir = testing_util::MakeTempDir();
  MakeDirectories(dir + "/target");
  const std::string msg = ErrorOf([&] { WriteFileAtomic(dir + "/target", "x"); });
  EXPECT_NE(msg.find("target"), std::string::npos) << msg;
  EXPECT_TRUE(DirectoryExists(dir + "/target"));
}

TEST(FileIoTest, FailedWriterLeavesOldFileAndNoTemporary) {
  const std::string dir = testing_util::MakeTempDir();
  const std::string path = dir + "/image.png";
  WriteFileAtomic(path, "old");
  std::string tmp_seen;
  EXPECT_THROW(WriteFileAtomicWith(path,
                                   [&](const std::string& tmp) {
                                     tmp_seen = tmp;
                                     std::ofstream(tmp) << "half-written";
                                     ThrowError(path, "", "encoder failed");
                                   }),
               Error);
  EXPECT_EQ(ReadFileToString(path), "old");
  EXPECT_FALSE(tmp_seen.empty());
  EXPECT_NE(tmp_seen, path);
  EXPECT_EQ(fs::path(tmp_seen).parent_path(), fs::path(path).parent_path());  // same directory
  EXPECT_FALSE(fs::exists(tmp_seen));
}

TEST(FileIoTest, WriteFileAtomicWithRenamesIntoPlace) {
  const std::string path = testing_util::MakeTempDir() + "/out.txt";
  WriteFileAtomicWith(path, [](const std::string& tmp) { std::ofstream(tmp) << "via callback"; });
  EXPECT_EQ(ReadFileToString(path), "via callback");
}

TEST(FileIoTest, MakeDirectories) {
  const std::string dir = testing_util::MakeTempDir();
  MakeDirectories(dir + "/x/y/z");
  EXPECT_TRUE(DirectoryExists(dir + "/x/y/z"));
  MakeDirectories(dir + "/x/y/z");  // existing: fine
  MakeDirectories("");              // nothing to do
  WriteFileAtomic(dir + "/file", "f");
  const std::string msg = ErrorOf([&] { MakeDirectories(dir + "/file/sub"); });
  EXPECT_NE(msg.find(dir + "/file"), std::string::npos) << msg;
}

TEST(ErrorTest, MessageFormatSkipsEmptyParts) {
  EXPECT_EQ(ErrorOf([] { ThrowError("a.json", "field", "bad"); }), "a.json: field: bad");
  EXPECT_EQ(ErrorOf([] { ThrowError("", "field", "bad"); }), "field: bad");
  EXPECT_EQ(ErrorOf([] { ThrowError("a.json", "", "bad"); }), "a.json: bad");
  EXPECT_EQ(ErrorOf([] { Require(false, "f", "g", "h"); }), "f: g: h");
  EXPECT_NO_THROW(Require(true, "f", "g", "h"));
  // dlppf::Error is a std::runtime_error.
  EXPECT_THROW(ThrowError("", "", "x"), std::runtime_error);
}

}  // namespace
}  // namespace dlppf
