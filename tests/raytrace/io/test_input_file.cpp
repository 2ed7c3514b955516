// The input-file rule every reader shares (raytrace/io/input_file.h, docs/input-checks.md): a
// regular file under the reader's cap, checked before anything is opened or read.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>

#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/raytrace/io/input_file.h>
#include <warpcheck/raytrace/io/strict_json.h>

#include "test_files.h"

namespace warpcheck {
namespace {

class InputFileTest : public test::ScratchDirTest {
 protected:
  InputFileTest() : ScratchDirTest("test_input_file") {}
};

std::string problemOf(const std::string& path, std::uintmax_t cap = kMaxJsonFileBytes) {
  return inputFileProblem(path, cap).value_or("");
}

TEST_F(InputFileTest, RegularFileUnderTheCapIsReadWhole) {
  const std::string file = write("a.json", "{\"a\": 1}");
  EXPECT_FALSE(inputFileProblem(file, kMaxJsonFileBytes));
  EXPECT_EQ(readInputFile(file, kMaxJsonFileBytes), "{\"a\": 1}");
  EXPECT_EQ(readInputFile(write("empty", ""), 0), "");
}

TEST_F(InputFileTest, SpecialFilesAreNamedForWhatTheyAre) {
  EXPECT_EQ(problemOf(path("missing.json")), "does not exist");
  EXPECT_EQ(problemOf(dir_.string()), "is a directory, expected a file");
  EXPECT_EQ(problemOf("/dev/zero"), "is a character device, expected a regular file");
  ASSERT_EQ(::mkfifo(path("fifo").c_str(), 0600), 0);
  // Would block forever in open(2) or read(2) if it were opened.
  EXPECT_EQ(problemOf(path("fifo")), "is a FIFO, expected a regular file");
  EXPECT_THROW(readInputFile(path("fifo"), kMaxJsonFileBytes), InputError);
  EXPECT_EQ(problemOf(""), "no file name given");
}

TEST_F(InputFileTest, SizeCapIsCheckedBeforeReading) {
  // A sparse file: the size check must come from stat, not from reading 65 MiB.
  const std::string file = path("big.json");
  { std::ofstream(file) << ""; }
  std::filesystem::resize_file(file, kMaxJsonFileBytes + 1);
  EXPECT_EQ(problemOf(file), "is 67108865 bytes, above the cap of 67108864 bytes (64 MiB)");
  const InputError e = [&] {
    try {
      loadJsonFile(file);
    } catch (const InputError& error) {
      return error;
    }
    return InputError("", "", "no error");
  }();
  EXPECT_EQ(e.file(), file);
  EXPECT_NE(e.whatPart().find("above the cap"), std::string::npos) << e.what();
  EXPECT_EQ(problemOf(write("ten", "0123456789"), 9), "is 10 bytes, above the cap of 9 bytes");
}

TEST_F(InputFileTest, JsonReaderSaysDirectoryNotInvalidJson) {
  try {
    loadJsonFile(dir_.string());
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.whatPart(), "is a directory, expected a file");
  }
}

}  // namespace
}  // namespace warpcheck
