// SPDX-License-Identifier: MIT
#include "pneutune/io/atomic_file.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "pneutune/io/error.h"

namespace pneutune {
namespace {

namespace fs = std::filesystem;

class AtomicFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ =
        fs::path(::testing::TempDir()) /
        ("atomic_file_test_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) +
         "_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  std::size_t FilesInDir() const {
    std::size_t n = 0;
    for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir_)) ++n;
    return n;
  }
  fs::path dir_;
};

TEST_F(AtomicFileTest, UncommittedLeavesOldFileIntact) {
  const std::string path = Path("out.csv");
  WriteFileAtomic(path, "old\n");
  {
    AtomicFile f(path);
    f.Write("new content that must never appear\n");
    EXPECT_EQ(ReadFile(path), "old\n");  // not yet renamed
  }                                      // destroyed without Commit (an exception on the way out, say)
  EXPECT_EQ(ReadFile(path), "old\n");
  EXPECT_EQ(FilesInDir(), 1u);  // the temporary is gone
}

TEST_F(AtomicFileTest, CommitReplaces) {
  const std::string path = Path("out.csv");
  WriteFileAtomic(path, "old\n");
  AtomicFile f(path);
  f.Write("new\n");
  f.Commit();
  EXPECT_EQ(ReadFile(path), "new\n");
  EXPECT_EQ(FilesInDir(), 1u);
}

TEST_F(AtomicFileTest, UnwritableTargetNamesThePath) {
  const std::string path = Path("no-such-dir/out.csv");
  try {
    AtomicFile f(path);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), path + ": cannot open for writing: No such file or directory");
  }
}

TEST_F(AtomicFileTest, SameFile) {
  const std::string log = Path("log.csv");
  WriteFileAtomic(log, "t,u,y\n");
  EXPECT_TRUE(SameFile(log, log));
  EXPECT_TRUE(SameFile(log, (dir_ / "." / "log.csv").string()));  // another spelling
  fs::create_hard_link(log, Path("hard.csv"));
  EXPECT_TRUE(SameFile(log, Path("hard.csv")));  // same inode
  WriteFileAtomic(Path("copy.csv"), "t,u,y\n");
  EXPECT_FALSE(SameFile(log, Path("copy.csv")));  // same content, another file
  EXPECT_TRUE(SameFile(Path("new.json"), (dir_ / "sub" / ".." / "new.json").string()));  // neither exists
  EXPECT_FALSE(SameFile(Path("new.json"), Path("other.json")));
}

TEST_F(AtomicFileTest, RefuseOverwrite) {
  const std::string log = Path("log.csv"), plant = Path("plant.json");
  WriteFileAtomic(log, "t,u,y\n");
  WriteFileAtomic(plant, "{}");
  const auto refused = [&](const std::string& out) {
    try {
      RefuseOverwrite(out, {plant, log});
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("output would overwrite the input"), std::string::npos)
          << e.what();
      return true;
    }
    return false;
  };
  EXPECT_TRUE(refused(log));                                               // same path
  EXPECT_TRUE(refused((dir_ / "." / "sub" / ".." / "log.csv").string()));  // same path, other spelling
  fs::create_directory(dir_ / "sub");
  EXPECT_TRUE(refused((dir_ / "sub" / ".." / "log.csv").string()));
  fs::create_symlink(log, Path("link.csv"));
  EXPECT_TRUE(refused(Path("link.csv")));  // a symlink to an input
  fs::create_hard_link(plant, Path("hard.json"));
  EXPECT_TRUE(refused(Path("hard.json")));  // a hard link: same inode, different name
  EXPECT_FALSE(refused(Path("sim.csv")));   // a new file
  WriteFileAtomic(Path("other.csv"), "x");
  EXPECT_FALSE(refused(Path("other.csv")));  // an existing unrelated file may be replaced
  // A relative spelling of an input.
  const fs::path cwd = fs::current_path();
  fs::current_path(dir_);
  EXPECT_TRUE(refused("log.csv"));
  fs::current_path(cwd);
}

}  // namespace
}  // namespace pneutune
