// t2m::AtomicFile: the target is complete or absent, never half-written. Invalid destinations
// first (missing folder, a path under a regular file, a folder even root cannot write), then the
// protocol (temp name, abandon, replace, commit once), a full disk (RLIMIT_FSIZE in a child), and
// the clean-up of temporary files left by killed writers.
#include "skeleton/atomic_file.h"

#include <algorithm>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include "skeleton/error.h"

namespace fs = std::filesystem;

namespace {

class AtomicFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("t2m_atomic_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::vector<std::string> names() const {
    std::vector<std::string> out;
    for (const auto& e : fs::directory_iterator(dir_)) out.push_back(e.path().filename().string());
    std::sort(out.begin(), out.end());
    return out;
  }
  static std::string read(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  }
  fs::path dir_;
};

// The message of the t2m::Error `f` throws ("" when it throws nothing).
template <typename F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const t2m::Error& e) {
    return e.what();
  }
  return "";
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

}  // namespace

TEST_F(AtomicFileTest, MissingFolderIsAnErrorNamingThePath) {
  const fs::path target = dir_ / "missing" / "out.npy";
  const std::string e = error_of([&] { t2m::write_file_atomic(target, "x"); });
  EXPECT_TRUE(contains(e, target.string())) << e;
  EXPECT_TRUE(contains(e, "output folder does not exist")) << e;
  EXPECT_TRUE(names().empty());
}

TEST_F(AtomicFileTest, PathUnderARegularFileIsAnError) {
  t2m::write_file_atomic(dir_ / "file.txt", "x");
  const fs::path target = dir_ / "file.txt" / "out.npy";
  const std::string e = error_of([&] { t2m::write_file_atomic(target, "y"); });
  EXPECT_TRUE(contains(e, target.string())) << e;
  EXPECT_EQ(names(), std::vector<std::string>{"file.txt"});
}

// Tests run as root, where chmod does not stop writes; sysfs refuses new files even to root.
TEST_F(AtomicFileTest, UnwritableFolderIsAnErrorNamingThePath) {
  const fs::path target = "/sys/t2m_atomic_test.npy";
  if (!fs::is_directory("/sys")) GTEST_SKIP() << "no /sys";
  const std::string e = error_of([&] { t2m::write_file_atomic(target, "x"); });
  EXPECT_TRUE(contains(e, target.string())) << e;
  EXPECT_TRUE(contains(e, "cannot create a file in /sys")) << e;
  EXPECT_FALSE(fs::exists(target));
}

TEST_F(AtomicFileTest, WriteOrCommitAfterCommitIsAnError) {
  t2m::AtomicFile f(dir_ / "a.bin");
  f.write("abc");
  f.commit();
  EXPECT_TRUE(contains(error_of([&] { f.write("d"); }), "write after commit"));
  EXPECT_TRUE(contains(error_of([&] { f.commit(); }), "commit twice"));
  EXPECT_EQ(read(dir_ / "a.bin"), "abc");
}

TEST_F(AtomicFileTest, TempFileIsHiddenInTheTargetFolderAndNamedByPid) {
  t2m::AtomicFile f(dir_ / "m.npy");
  EXPECT_EQ(f.temp_path().parent_path(), dir_);  // same filesystem: rename is atomic
  const std::string name = f.temp_path().filename().string();
  EXPECT_EQ(name.rfind(".m.npy.tmp." + std::to_string(::getpid()) + ".", 0), 0u) << name;
  EXPECT_EQ(t2m::temp_file_pid(name), static_cast<long>(::getpid()));
  EXPECT_TRUE(fs::exists(f.temp_path()));
  EXPECT_FALSE(fs::exists(dir_ / "m.npy"));
}

TEST_F(AtomicFileTest, CommitPublishesTheWholeFileAndNothingElse) {
  const std::string big(3 << 20, 'q');
  t2m::AtomicFile f(dir_ / "big.bin");
  f.write(big.data(), big.size() / 2);
  std::fputs("-", f.stream());  // libraries writing through the FILE* (stb, giflib) land in order
  f.write(big.data(), big.size() / 2);
  f.commit();
  EXPECT_EQ(names(), std::vector<std::string>{"big.bin"});
  EXPECT_EQ(read(dir_ / "big.bin"), big.substr(0, big.size() / 2) + "-" + big.substr(0, big.size() / 2));
}

TEST_F(AtomicFileTest, AnAbandonedWriteKeepsTheOldFileAndRemovesItsTemp) {
  t2m::write_file_atomic(dir_ / "out.txt", "old");
  {
    t2m::AtomicFile f(dir_ / "out.txt");
    f.write("new, half");
    EXPECT_EQ(read(dir_ / "out.txt"), "old");  // readers see the old file until commit
  }  // e.g. an exception between write and commit
  EXPECT_EQ(read(dir_ / "out.txt"), "old");
  EXPECT_EQ(names(), std::vector<std::string>{"out.txt"});
  t2m::write_file_atomic(dir_ / "out.txt", "new");
  EXPECT_EQ(read(dir_ / "out.txt"), "new");
}

// A full disk, simulated as `ulimit -f` would: the child may write at most 64 KiB per file and
// ignores SIGXFSZ, so writes fail with EFBIG instead of killing it.
TEST_F(AtomicFileTest, FullDiskIsAnErrorNamingThePathAndLeavesNoFile) {
  const fs::path target = dir_ / "huge.npy";
  int pipe_fd[2];
  ASSERT_EQ(::pipe(pipe_fd), 0);
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::close(pipe_fd[0]);
    std::signal(SIGXFSZ, SIG_IGN);
    rlimit lim{64 << 10, 64 << 10};
    ::setrlimit(RLIMIT_FSIZE, &lim);
    std::string msg = error_of([&] { t2m::write_file_atomic(target, std::string(1 << 20, 'x')); });
    if (msg.empty()) msg = "no error";
    (void)!::write(pipe_fd[1], msg.data(), msg.size());
    ::_exit(0);
  }
  ::close(pipe_fd[1]);
  std::string msg;
  char buf[512];
  for (ssize_t n; (n = ::read(pipe_fd[0], buf, sizeof buf)) > 0;) msg.append(buf, static_cast<std::size_t>(n));
  ::close(pipe_fd[0]);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status)) << "child died of signal " << WTERMSIG(status);
  EXPECT_TRUE(contains(msg, target.string())) << msg;
  EXPECT_TRUE(contains(msg, "write failed: File too large")) << msg;
  EXPECT_TRUE(names().empty()) << "left behind: " << (names().empty() ? "" : names()[0]);
}

TEST_F(AtomicFileTest, TempFilePidParsesOnlyAtomicFileNames) {
  struct Case {
    const char* name;
    long pid;
  };
  for (const Case& c : std::vector<Case>{{".a.npy.tmp.123.0", 123},
                                         {".a.tmp.tmp.7.42", 7},
                                         {"a.npy.tmp.123.0", -1},  // not hidden: a real output
                                         {".a.npy.tmp.123.", -1},
                                         {".a.npy.tmp..0", -1},
                                         {".a.npy.tmp.12x.0", -1},
                                         {".a.npy.tmp.0.0", -1},
                                         {".tmp.5.1", -1},
                                         {".a.npy", -1},
                                         {".a.npy.tmp.123456789012.0", -1},
                                         {"", -1}}) {
    EXPECT_EQ(t2m::temp_file_pid(c.name), c.pid) << c.name;
  }
}

TEST_F(AtomicFileTest, StaleTempFilesOfDeadWritersAreRemovedOthersKept) {
  const pid_t dead = ::fork();
  ASSERT_GE(dead, 0);
  if (dead == 0) ::_exit(0);
  ASSERT_EQ(::waitpid(dead, nullptr, 0), dead);  // reaped: the pid no longer runs
  const std::string d = std::to_string(dead), me = std::to_string(::getpid());
  for (const std::string& n : std::vector<std::string>{".m.npy.tmp." + d + ".0", ".m.bvh.tmp." + d + ".3", ".m.npy.tmp." + me + ".1",
                               ".m.npy.tmp.1.0", "m.npy.tmp." + d + ".0", "m.npy"})
    std::ofstream(dir_ / n) << "x";
  EXPECT_EQ(t2m::remove_stale_temp_files(dir_), 2u);
  // Ours (being written) and pid 1's (alive) stay; so do files that are not temporaries.
  std::vector<std::string> kept{".m.npy.tmp." + me + ".1", ".m.npy.tmp.1.0", "m.npy", "m.npy.tmp." + d + ".0"};
  std::sort(kept.begin(), kept.end());
  EXPECT_EQ(names(), kept);
  EXPECT_EQ(t2m::remove_stale_temp_files(dir_ / "missing"), 0u);
}
