// Atomic writes: complete file or nothing, never a partial file or a stray temporary.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <unistd.h>

#include <csignal>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "io/atomic_file.h"

namespace fs = std::filesystem;
using namespace sp::io;

namespace {

fs::path freshDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("sandpile_io_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

size_t entries(const fs::path& d) {
  size_t n = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(d)) ++n;
  return n;
}

}  // namespace

TEST(AtomicFile, WritesAndReplaces) {
  const fs::path d = freshDir("atomic_write");
  const std::string path = (d / "a.txt").string();
  std::string error;
  ASSERT_TRUE(writeFileAtomically(path, "first", error)) << error;
  EXPECT_EQ(slurp(path), "first");
  const std::string big(1 << 20, 'x');
  ASSERT_TRUE(writeFileAtomically(path, big, error)) << error;
  EXPECT_EQ(slurp(path), big);
  EXPECT_EQ(entries(d), 1u) << "a temporary file was left behind";
  fs::remove_all(d);
}

TEST(AtomicFile, TemporaryIsInTheSameFolder) {
  const std::string tmp = temporaryPathFor("/some/dir/frame.vtu");
  EXPECT_EQ(fs::path(tmp).parent_path(), fs::path("/some/dir"));
  EXPECT_NE(tmp, temporaryPathFor("/some/dir/frame.vtu"));
}

TEST(AtomicFile, FailedRenameLeavesTargetAndNoTemporary) {
  // Simulated failure: the target is a non-empty folder, so the final rename fails.
  const fs::path d = freshDir("atomic_fail");
  const fs::path target = d / "energy.csv";
  fs::create_directories(target / "inside");
  std::string error;
  EXPECT_FALSE(writeFileAtomically(target.string(), "partial?", error));
  EXPECT_NE(error.find(target.string()), std::string::npos) << error;
  EXPECT_TRUE(fs::is_directory(target / "inside"));
  EXPECT_EQ(entries(d), 1u) << "a temporary file was left behind";
  EXPECT_THROW(writeFileAtomically(target.string(), "x"), std::runtime_error);
  fs::remove_all(d);
}

TEST(AtomicFile, MissingFolderFails) {
  std::string error;
  EXPECT_FALSE(writeFileAtomically("/nonexistent/sandpile/x.txt", "x", error));
  EXPECT_NE(error.find("/nonexistent/sandpile/x.txt"), std::string::npos);
  EXPECT_FALSE(fs::exists("/nonexistent/sandpile/x.txt"));
}

TEST(AtomicFile, ReadOnlyFolderKeepsOldContent) {
  const fs::path d = freshDir("atomic_ro");
  const std::string path = (d / "run.json").string();
  std::string error;
  ASSERT_TRUE(writeFileAtomically(path, "old", error)) << error;
  fs::permissions(d, fs::perms::owner_read | fs::perms::owner_exec);
  if (::access(d.c_str(), W_OK) == 0) {
    fs::permissions(d, fs::perms::owner_all);
    fs::remove_all(d);
    GTEST_SKIP() << "running with privileges that ignore folder permissions (root); covered by the rename test";
  }
  EXPECT_FALSE(writeFileAtomically(path, "new content", error));
  EXPECT_EQ(slurp(path), "old");
  fs::permissions(d, fs::perms::owner_all);
  EXPECT_EQ(entries(d), 1u);
  fs::remove_all(d);
}

TEST(AtomicFile, FailedWriteMidFileKeepsOldContent) {
  // Simulated full disk: a file-size limit makes write() fail part-way through.
  const fs::path d = freshDir("atomic_full");
  const std::string path = (d / "energy.csv").string();
  std::string error;
  ASSERT_TRUE(writeFileAtomically(path, "old", error)) << error;
  rlimit saved{};
  ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &saved), 0);
  const auto oldHandler = std::signal(SIGXFSZ, SIG_IGN);
  rlimit small = saved;
  small.rlim_cur = 4096;
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &small), 0);
  const bool ok = writeFileAtomically(path, std::string(1 << 20, 'y'), error);
  ::setrlimit(RLIMIT_FSIZE, &saved);
  std::signal(SIGXFSZ, oldHandler);
  EXPECT_FALSE(ok);
  EXPECT_NE(error.find(path), std::string::npos) << error;
  EXPECT_EQ(slurp(path), "old") << "the target must keep its complete old content";
  EXPECT_EQ(entries(d), 1u) << "the partial temporary must be removed";
  fs::remove_all(d);
}
