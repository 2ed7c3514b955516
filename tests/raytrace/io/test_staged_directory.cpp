// Output directories replaced as a whole and short temporary names (docs/design.md §8; issue 11
// items 8-10): every state a kill can leave is recovered by the next run.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>
#include <warpcheck/raytrace/io/atomic_file.h>
#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/raytrace/io/staged_directory.h>

#include <filesystem>
#include <set>
#include <string>

#include "test_files.h"

namespace warpcheck {
namespace {

namespace fs = std::filesystem;

class StagedDirectoryTest : public test::ScratchDirTest {
 protected:
  StagedDirectoryTest() : ScratchDirTest("test_staged_directory") {}
  const std::vector<std::string> owned_ = {"results.json", "frames.csv", "sequences"};
  std::string out() const { return path("out"); }
  /// The names in the scratch directory (hidden ones included).
  std::set<std::string> entries(const fs::path& dir) const {
    std::set<std::string> names;
    for (const auto& e : fs::directory_iterator(dir)) names.insert(e.path().filename().string());
    return names;
  }
};

TEST_F(StagedDirectoryTest, CommitReplacesTheWholeDirectory) {
  fs::create_directories(out() + "/sequences/old");
  write("out/frames.csv", "old");
  write("out/results.json", "old");
  {
    StagedDirectory staged(out(), "--out", owned_);
    EXPECT_EQ(test::readText(out() + "/frames.csv"), "old");  // untouched until commit
    test::writeText(staged.path() + "/results.json", "new");
    staged.commit();
  }
  EXPECT_EQ(entries(out()), std::set<std::string>{"results.json"});  // no older file survives
  EXPECT_EQ(test::readText(out() + "/results.json"), "new");
  EXPECT_EQ(entries(dir_), std::set<std::string>{"out"});  // no side directory left
}

TEST_F(StagedDirectoryTest, AFailedRunLeavesThePreviousRunAndNoStagingDirectory) {
  fs::create_directories(out());
  write("out/results.json", "old");
  {
    StagedDirectory staged(out(), "--out", owned_);
    test::writeText(staged.path() + "/results.json", "half");
  }  // no commit: an exception unwound past it
  EXPECT_EQ(test::readText(out() + "/results.json"), "old");
  EXPECT_EQ(entries(dir_), std::set<std::string>{"out"});
}

TEST_F(StagedDirectoryTest, NextRunRecoversEveryStateAKillLeaves) {
  const auto [stage, old] = stagedSideNames(out());
  EXPECT_LE(fs::path(stage).filename().string().size(), 30u);
  // Killed between renaming the old run away and renaming the new one in: restore the old.
  fs::create_directories(old);
  test::writeText(old + "/results.json", "previous");
  fs::create_directories(stage);
  test::writeText(stage + "/results.json", "partial");
  {
    StagedDirectory staged(out(), "--out", owned_);
    EXPECT_EQ(test::readText(out() + "/results.json"), "previous");
    EXPECT_EQ(entries(staged.path()), std::set<std::string>{});  // the partial run is gone
  }
  // Killed after the new run moved in, before the old one was removed: drop the old.
  fs::create_directories(old);
  test::writeText(old + "/results.json", "older");
  { StagedDirectory staged(out(), "--out", owned_); }
  EXPECT_EQ(test::readText(out() + "/results.json"), "previous");
  EXPECT_EQ(entries(dir_), std::set<std::string>{"out"});
}

TEST_F(StagedDirectoryTest, RefusesToReplaceADirectoryOfOtherFiles) {
  fs::create_directories(out());
  write("out/results.json", "old");
  write("out/thesis.tex", "precious");
  try {
    StagedDirectory staged(out(), "--out", owned_);
    FAIL() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("thesis.tex"), std::string::npos) << e.what();
  }
  EXPECT_EQ(test::readText(out() + "/thesis.tex"), "precious");
  write("a-file", "x");
  EXPECT_THROW(StagedDirectory(path("a-file"), "--out", owned_), InputError);
}

TEST_F(StagedDirectoryTest, ALegalLongFileNameIsWrittenWithAShortTemporary) {
  const std::string name = std::string(245, 'n') + ".exr";  // 249 bytes, NAME_MAX is 255
  AtomicOutput out(path(name));
  EXPECT_LE(fs::path(out.tempPath()).filename().string().size(), 40u);
  EXPECT_EQ(fs::path(out.tempPath()).extension(), ".exr");  // writers pick the format from it
  writeFileAtomically(path(name), "bytes");
  EXPECT_EQ(test::readText(path(name)), "bytes");
}

TEST_F(StagedDirectoryTest, TemporariesOfAKilledWriterAreRemovedByTheNextOne) {
  const pid_t child = ::fork();
  if (child == 0) ::_exit(0);
  ASSERT_GT(child, 0);
  ::waitpid(child, nullptr, 0);  // a process id that no longer exists
  const std::string dead = fmt::format(".wc-tmp-{}-0.exr", child);
  const std::string earlier = fmt::format(".frame.tmp-{}-3.exr", child);
  const std::string alive = fmt::format(".wc-tmp-{}-0.exr", ::getppid());
  fs::create_directories(path("d"));
  for (const std::string& n : {dead, earlier, alive}) write("d/" + n, "x");
  writeFileAtomically(path("d/frame.exr"), "y");
  EXPECT_EQ(entries(path("d")), (std::set<std::string>{"frame.exr", alive}));
}

// Issue 25 item 14: a second run into the same directory removed the first one's staging
// directory. Now it is refused while the first holds the lock (flock: a second descriptor,
// even in this process, cannot take it), and the lock file goes with the first.
TEST_F(StagedDirectoryTest, ASecondRunIntoTheSameDirectoryIsRefusedWhileTheFirstHoldsIt) {
  {
    StagedDirectory first(out(), "--out", owned_);
    test::writeText(first.path() + "/results.json", "first");
    ASSERT_TRUE(fs::exists(stagedLockName(out())));
    try {
      StagedDirectory second(out(), "--out", owned_);
      FAIL() << "no RuntimeFailure";
    } catch (const RuntimeFailure& e) {
      EXPECT_NE(std::string(e.what()).find(
                    fmt::format("--out is in use by another warpcheck (pid {})", ::getpid())),
                std::string::npos)
          << e.what();
    }
    EXPECT_EQ(test::readText(first.path() + "/results.json"), "first");  // untouched
    first.commit();
  }
  EXPECT_EQ(test::readText(out() + "/results.json"), "first");
  EXPECT_EQ(entries(dir_), std::set<std::string>{"out"});  // the lock file is gone too
  { StagedDirectory again(out(), "--out", owned_); }      // and the directory is free
}

// Issue 25 item 16: one rule for an output directory that is a link, dangling or not.
TEST_F(StagedDirectoryTest, AnOutputDirectoryThatIsASymbolicLinkIsRefused) {
  fs::create_directories(path("real"));
  fs::create_directory_symlink(path("real"), path("link"));
  fs::create_symlink(path("nowhere"), path("dangling"));
  for (const char* name : {"link", "dangling"}) {
    try {
      StagedDirectory staged(path(name), "--out", owned_);
      FAIL() << name << ": no InputError";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("is a symbolic link"), std::string::npos) << e.what();
    }
  }
  EXPECT_TRUE(fs::is_symlink(path("link")));
  EXPECT_TRUE(fs::is_empty(path("real")));
  EXPECT_EQ(entries(dir_), (std::set<std::string>{"real", "link", "dangling"}));
}

}  // namespace
}  // namespace warpcheck
