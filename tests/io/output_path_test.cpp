// SPDX-License-Identifier: MIT
#include "pneutune/io/output_path.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "pneutune/io/error.h"

namespace pneutune {
namespace {

std::filesystem::path Scratch() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const auto dir = std::filesystem::path(::testing::TempDir()) /
                   ("output_path_test_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return dir;
}

std::string MessageOf(void (*check)(const std::string&, const std::string&), const std::string& flag,
                      const std::string& path) {
  try {
    check(flag, path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(OutputPath, FileInAMissingFolderIsRefusedNamingTheFlag) {
  const auto dir = Scratch();
  const std::string missing = (dir / "missing" / "fit.json").string();
  EXPECT_EQ(MessageOf(CheckOutputFile, "--out", missing),
            "--out " + missing + ": folder " + (dir / "missing").string() +
                " does not exist (create it first, or choose another --out)");
  EXPECT_EQ(MessageOf(CheckOutputFile, "--out", (dir / "ok.json").string()), "");
  EXPECT_EQ(MessageOf(CheckOutputFile, "--out", ""), "");        // not given: nothing to check
  EXPECT_EQ(MessageOf(CheckOutputFile, "--out", "x.json"), "");  // the current folder
  EXPECT_EQ(MessageOf(CheckOutputFile, "--report", dir.string()),
            "--report " + dir.string() + ": is a folder, expected a file name");
  std::ofstream(dir / "file") << "x";
  EXPECT_EQ(
      MessageOf(CheckOutputFile, "--out", (dir / "file" / "a.json").string()),
      "--out " + (dir / "file" / "a.json").string() + ": " + (dir / "file").string() + " is not a folder");
  std::filesystem::remove_all(dir);
}

TEST(OutputPath, FolderOutputsMayBeCreated) {
  const auto dir = Scratch();
  EXPECT_EQ(MessageOf(CheckOutputDir, "--plot", (dir / "new" / "deeper").string()), "");
  EXPECT_EQ(MessageOf(CheckOutputDir, "--plot", dir.string()), "");
  std::ofstream(dir / "file") << "x";
  EXPECT_EQ(MessageOf(CheckOutputDir, "--out-dir", (dir / "file").string()),
            "--out-dir " + (dir / "file").string() + ": exists and is not a folder");
  EXPECT_EQ(
      MessageOf(CheckOutputDir, "--out-dir", (dir / "file" / "sub").string()),
      "--out-dir " + (dir / "file" / "sub").string() + ": " + (dir / "file").string() + " is not a folder");
  std::filesystem::remove_all(dir);
}

TEST(OutputPath, AKernelFilesystemIsRefusedUpFront) {
  // /proc and /sys take no new file, though as root their folders pass access(W_OK): the
  // pre-check creates the writer's temporary. Without root the folder check refuses them first.
  for (const std::string path : {"/proc/pneutune-out.json", "/sys/pneutune-out.json"}) {
    if (!std::filesystem::is_directory(std::filesystem::path(path).parent_path())) continue;
    const std::string m = MessageOf(CheckOutputFile, "--out", path);
    EXPECT_EQ(m.rfind("--out " + path + ": ", 0), 0u) << m;
    EXPECT_NE(m, "") << path;
    const std::string d = MessageOf(CheckOutputDir, "--plot", path + ".d");
    EXPECT_EQ(d.rfind("--plot " + path + ".d: ", 0), 0u) << d;
  }
}

TEST(OutputPath, TheProbeLeavesNothingBehind) {
  const auto dir = Scratch();
  EXPECT_EQ(MessageOf(CheckOutputFile, "--out", (dir / "a.json").string()), "");
  EXPECT_EQ(MessageOf(CheckOutputDir, "--plot", dir.string()), "");
  EXPECT_EQ(MessageOf(CheckOutputDir, "--plot", (dir / "new" / "plots").string()), "");
  EXPECT_TRUE(std::filesystem::is_empty(dir));  // no temporary, no folder made
}

TEST(OutputPath, OneFailedWriteDoesNotDropTheOthers) {
  // The fit used to write --report, then --out: a failing report threw and the fitted plant was
  // lost. Every write is tried; the failures are reported together afterwards.
  OutputWrites writes;
  int written = 0;
  writes.Write([&] { throw InputError("r.txt: cannot open for writing"); });
  writes.Write([&] { ++written; });
  writes.Write([&] { throw InputError("m.json: disk full"); });
  EXPECT_EQ(written, 1);
  ASSERT_EQ(writes.failures().size(), 2u);
  try {
    writes.ThrowIfFailed();
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "r.txt: cannot open for writing; m.json: disk full");
  }
  EXPECT_NO_THROW(OutputWrites{}.ThrowIfFailed());
}

}  // namespace
}  // namespace pneutune
