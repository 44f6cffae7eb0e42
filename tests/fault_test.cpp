// Faults while writing outputs: a writer killed with SIGKILL in the middle of a large write
// (features .npy, BVH, a PNG-sized buffer through the FILE* that stb/giflib use) leaves only
// complete files or none, and its temporary files are cleaned by the next run; and the `t2m` CLI
// (when built) under a full disk, an unwritable or missing output folder and a missing input:
// a clear error naming the path, a non-zero exit, and no temporary files left.
#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <ostream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <fcntl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include "skeleton/atomic_file.h"
#include "skeleton/bvh.h"
#include "skeleton/bvh_writer.h"
#include "skeleton/error.h"
#include "skeleton/npy.h"

namespace fs = std::filesystem;

namespace {

fs::path fresh_dir(const std::string& tag) {
  const fs::path d = fs::temp_directory_path() / ("t2m_fault_" + std::to_string(::getpid()) + "_" + tag);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::vector<std::string> names_in(const fs::path& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) out.push_back(e.path().filename().string());
  std::sort(out.begin(), out.end());
  return out;
}

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

[[maybe_unused]] bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

// One kind of output: `write(path, k)` writes version k; `verify(path)` returns the version a
// file holds after checking that it is complete and consistent (throws or fails otherwise).
struct OutputKind {
  const char* name;
  const char* file;
  void (*write)(const fs::path&, int);
  int (*verify)(const fs::path&);
};

// ~8 MB of features whose every value is the version number.
constexpr int kFeatureFrames = 8000, kFeatureDim = 263;
void write_features(const fs::path& p, int k) {
  t2m::FeatureMotion m(kFeatureFrames, kFeatureDim);
  std::fill(m.values.begin(), m.values.end(), static_cast<float>(k));
  t2m::write_features_npy(p, m);
}
int verify_features(const fs::path& p) {
  const t2m::FeatureMotion m = t2m::read_features_npy(p);  // throws for a truncated file
  EXPECT_EQ(m.num_frames, kFeatureFrames);
  EXPECT_EQ(m.dim, kFeatureDim);
  const float k = m.values.front();
  EXPECT_TRUE(std::all_of(m.values.begin(), m.values.end(), [&](float v) { return v == k; }));
  return static_cast<int>(k);
}

// A BVH of 5 joints x 6000 frames (~1.5 MB of text); the root's X position is the version.
constexpr int kBvhFrames = 6000;
void write_bvh_file(const fs::path& p, int k) {
  t2m::BvhMotion m;
  m.source = p.string();
  for (int j = 0; j < 5; ++j) {
    t2m::BvhJoint jt;
    jt.name = "j" + std::to_string(j);
    jt.parent = j - 1;
    jt.offset = glm::dvec3(0, j == 0 ? 0 : 10, 0);
    jt.channels = {t2m::BvhChannel::Xposition, t2m::BvhChannel::Yposition, t2m::BvhChannel::Zposition,
                   t2m::BvhChannel::Zrotation, t2m::BvhChannel::Xrotation, t2m::BvhChannel::Yrotation};
    jt.first_channel = 6 * j;
    m.joints.push_back(jt);
  }
  m.channels_per_frame = 30;
  m.num_frames = kBvhFrames;
  m.frame_time = 1.0 / 30.0;
  m.values.assign(static_cast<std::size_t>(kBvhFrames) * 30, 1.5);
  for (int f = 0; f < kBvhFrames; ++f) m.values[static_cast<std::size_t>(f) * 30] = k;
  t2m::write_bvh(p, m);
}
int verify_bvh(const fs::path& p) {
  const t2m::BvhMotion m = t2m::read_bvh(p);  // throws for a truncated file (frame count mismatch)
  EXPECT_EQ(m.num_frames, kBvhFrames);
  const double k = m.frame(0)[0];
  for (int f = 0; f < m.num_frames; ++f) EXPECT_EQ(m.frame(f)[0], k);
  return static_cast<int>(k);
}

// A 1920x1080 RGBA image's worth of bytes (8 MB), written in rows through the FILE* as stb does.
constexpr std::size_t kRow = 1920 * 4, kRows = 1080;
void write_png_sized(const fs::path& p, int k) {
  t2m::AtomicFile f(p);
  const std::string row(kRow, static_cast<char>('a' + k % 26));
  for (std::size_t r = 0; r < kRows; ++r)
    if (std::fwrite(row.data(), 1, row.size(), f.stream()) != row.size()) t2m::fail(p.string(), "", "fwrite");
  f.commit();
}
int verify_png_sized(const fs::path& p) {
  const std::string b = read_file(p);
  EXPECT_EQ(b.size(), kRow * kRows);
  EXPECT_TRUE(!b.empty() && std::all_of(b.begin(), b.end(), [&](char c) { return c == b[0]; }));
  return b.empty() ? -1 : b[0] - 'a';
}

void PrintTo(const OutputKind& kind, std::ostream* os) { *os << kind.name; }  // test names, not bytes

const OutputKind kKinds[] = {
    {"features_npy", "m.npy", write_features, verify_features},
    {"bvh", "m.bvh", write_bvh_file, verify_bvh},
    {"png_sized", "frame.png", write_png_sized, verify_png_sized},
};

class KilledWriter : public ::testing::TestWithParam<OutputKind> {};

// The child rewrites the target in a loop (versions 1..20); the parent kills it with SIGKILL at a
// different moment each trial: the first trial before anything can be complete, the others at
// various delays after the child reported its first complete write (so slow builds such as ASan
// still kill mid-rewrite). Afterwards the target is absent or a complete version, and the only
// other files are the dead child's hidden temporaries, which the clean-up of the next run removes.
TEST_P(KilledWriter, LeavesOnlyCompleteFilesOrNone) {
  const OutputKind& kind = GetParam();
  const fs::path dir = fresh_dir(kind.name);
  const fs::path target = dir / kind.file;
  int killed_mid_write = 0, complete_seen = 0;
  // Under sanitizers most of the time goes into filling and formatting before the temporary
  // exists, so trials continue (delays cycling) until two kills landed inside a write.
  const int delays_ms[] = {1, 0, 7, 25, 60, 120, 250, 3, 15, 40, 90, 180};
  constexpr int kMinTrials = 7, kMaxTrials = 48;
  int trials = 0;
  for (; trials < kMaxTrials && (trials < kMinTrials || killed_mid_write < 2); ++trials) {
    const int trial = trials;
    const int delay = delays_ms[static_cast<std::size_t>(trial) % std::size(delays_ms)];
    SCOPED_TRACE("trial " + std::to_string(trial) + ": kill after " + std::to_string(delay) + " ms");
    int ready[2];
    ASSERT_EQ(::pipe(ready), 0);
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      ::close(ready[0]);
      for (int k = 1;; ++k) {
        try {
          kind.write(target, k % 20 + 1);
        } catch (...) {
          ::_exit(3);
        }
        if (k == 1) (void)!::write(ready[1], "w", 1);
      }
    }
    ::close(ready[1]);
    char byte = 0;
    if (trial > 0) {
      ASSERT_EQ(::read(ready[0], &byte, 1), 1) << "the writer failed before its first write";
    }
    ::close(ready[0]);
    if (trial % 2 == 1) {
      // Every other trial kills the moment the child's temporary file exists, so a kill inside a
      // write is certain even where formatting dominates (sanitizer builds) and the window is short.
      const std::string prefix = std::string(".") + kind.file + ".tmp." + std::to_string(pid) + ".";
      const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(10);
      bool seen = false;
      while (!seen && std::chrono::steady_clock::now() < give_up) {
        std::error_code ec;
        for (const auto& e : fs::directory_iterator(dir, ec))
          if (e.path().filename().string().rfind(prefix, 0) == 0) seen = true;
      }
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(delay));
    }
    ASSERT_EQ(::kill(pid, SIGKILL), 0);
    int status = 0;
    ASSERT_EQ(::waitpid(pid, &status, 0), pid);
    ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << "the writer stopped by itself: " << status;

    bool temp_left = false;
    for (const std::string& n : names_in(dir)) {
      if (n == kind.file) continue;
      EXPECT_EQ(t2m::temp_file_pid(n), static_cast<long>(pid)) << "unexpected file " << n;
      EXPECT_EQ(n.rfind(std::string(".") + kind.file + ".tmp.", 0), 0u) << n;
      temp_left = true;
    }
    killed_mid_write += temp_left;
    if (fs::exists(target)) {
      const int version = kind.verify(target);
      EXPECT_GE(version, 1);
      EXPECT_LE(version, 20);
      ++complete_seen;
    }
    // The next run cleans what the killed one could not.
    t2m::remove_stale_temp_files(dir);
    const std::vector<std::string> left = names_in(dir);
    EXPECT_TRUE(left.empty() || left == std::vector<std::string>{kind.file});
  }
  // The kills did land inside writes (a temporary was left), and the rewrites that were killed
  // left the previous complete version in place.
  EXPECT_GE(killed_mid_write, 2);
  EXPECT_GE(complete_seen, trials - 1);
  RecordProperty("trials", trials);
  RecordProperty("killed_mid_write", killed_mid_write);
  fs::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(Outputs, KilledWriter, ::testing::ValuesIn(kKinds),
                         [](const auto& info) { return std::string(info.param.name); });

#ifdef T2M_CLI
struct CliResult {
  int exit_code = -1;  // -1: killed by a signal
  std::string err;
};

// Runs the t2m binary with `args`; max_file_bytes > 0 limits every file it writes (ulimit -f).
CliResult run_cli(const std::vector<std::string>& args, const fs::path& err_file, rlim_t max_file_bytes = 0) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int fd = ::open(err_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fd, 2);
    const int null = ::open("/dev/null", O_WRONLY);
    ::dup2(null, 1);
    if (max_file_bytes) {
      // As a shell's `ulimit -f` leaves it: SIGXFSZ at its default (kill); t2m must ignore it itself.
      std::signal(SIGXFSZ, SIG_DFL);
      rlimit lim{max_file_bytes, max_file_bytes};
      ::setrlimit(RLIMIT_FSIZE, &lim);
    }
    std::vector<char*> argv;
    std::string exe = T2M_CLI;
    argv.push_back(exe.data());
    std::vector<std::string> copy = args;
    for (std::string& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(exe.c_str(), argv.data());
    ::_exit(127);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  CliResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.err = read_file(err_file);
  return r;
}

class CliFaults : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fresh_dir(std::string("cli_") + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    in_ = dir_ / "in";
    fs::create_directories(in_);
    // 4000 frames of the 22 t2m joints (~1 MB): large enough for the 64 KiB disk below.
    t2m::JointMotion m(4000, 22);
    for (std::size_t i = 0; i < m.positions.size(); ++i) m.positions[i] = glm::vec3(0.01f * (i % 22), 1.0f, 0.0f);
    t2m::write_joints_npy(in_ / "walk.npy", m);
    t2m::write_joints_npy(in_ / "run.npy", m);
  }
  void TearDown() override { fs::remove_all(dir_); }
  CliResult run(const std::vector<std::string>& args, rlim_t max_file_bytes = 0) {
    return run_cli(args, dir_ / "stderr.txt", max_file_bytes);
  }
  fs::path dir_, in_;
};

TEST_F(CliFaults, MissingInputFileIsAnErrorNamingIt) {
  const fs::path missing = in_ / "missing.npy";
  const CliResult r = run({"motion", "convert", missing.string(), (dir_ / "o.npy").string(), "--to", "joints"});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_TRUE(contains(r.err, missing.string() + ": no such file")) << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "o.npy"));
}

TEST_F(CliFaults, MissingInputFolderIsAnErrorNamingIt) {
  const fs::path missing = dir_ / "no_such_folder";
  const CliResult r = run({"motion", "convert", missing.string() + "/", (dir_ / "out").string()});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_TRUE(contains(r.err, missing.string())) << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "out"));
}

TEST_F(CliFaults, MissingOutputFolderIsAnErrorNamingIt) {
  const fs::path out = dir_ / "missing" / "o.npy";
  const CliResult r = run({"motion", "convert", (in_ / "walk.npy").string(), out.string(), "--to", "joints"});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_TRUE(contains(r.err, out.string())) << r.err;
  EXPECT_TRUE(contains(r.err, "output folder does not exist")) << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "missing"));
}

// Tests run as root (chmod does not stop root): sysfs refuses new files to everyone.
TEST_F(CliFaults, UnwritableOutputFolderIsAnErrorNamingIt) {
  if (!fs::is_directory("/sys")) GTEST_SKIP() << "no /sys";
  const fs::path out = "/sys/t2m_fault_test.npy";
  const CliResult r = run({"motion", "convert", (in_ / "walk.npy").string(), out.string(), "--to", "joints"});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_TRUE(contains(r.err, out.string())) << r.err;
  EXPECT_TRUE(contains(r.err, "cannot create a file in /sys")) << r.err;
  EXPECT_FALSE(fs::exists(out));
}

TEST_F(CliFaults, OutputFolderUnderARegularFileIsAnErrorNamingIt) {
  std::ofstream(dir_ / "file.txt") << "x";
  const fs::path out = dir_ / "file.txt" / "out";
  const CliResult r = run({"motion", "convert", in_.string(), out.string(), "--to", "joints"});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_TRUE(contains(r.err, out.string())) << r.err;
}

TEST_F(CliFaults, FullDiskFailsNamingTheFileAndLeavesNoTemporaries) {
  const fs::path out = dir_ / "out";
  fs::create_directories(out);
  const CliResult one =
      run({"motion", "convert", (in_ / "walk.npy").string(), (out / "walk.npy").string(), "--to", "joints"}, 64 << 10);
  EXPECT_NE(one.exit_code, 0);
  EXPECT_TRUE(contains(one.err, (out / "walk.npy").string())) << one.err;
  EXPECT_TRUE(contains(one.err, "File too large")) << one.err;
  EXPECT_TRUE(names_in(out).empty());
  // A folder conversion on its worker threads: every file fails the same way, nothing is left.
  const CliResult all = run({"motion", "convert", in_.string(), out.string(), "--to", "joints", "--threads", "2"},
                            64 << 10);
  EXPECT_NE(all.exit_code, 0);
  EXPECT_TRUE(contains(all.err, (out / "walk.npy").string())) << all.err;
  EXPECT_TRUE(contains(all.err, (out / "run.npy").string())) << all.err;
  EXPECT_TRUE(names_in(out).empty());
}

// A folder conversion killed mid-way, then run again: the second run removes the first one's
// temporary files and completes every output.
TEST_F(CliFaults, KilledFolderConversionIsCleanedAndCompletedByTheNextRun) {
  const fs::path out = dir_ / "out";
  fs::create_directories(out);
  std::ofstream(out / ".walk.npy.tmp.999999999.0") << "stale";  // pid 999999999 cannot exist (> pid_max)
  const CliResult r = run({"motion", "convert", in_.string(), out.string(), "--to", "joints", "--threads", "2"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(names_in(out), (std::vector<std::string>{"run.npy", "walk.npy"}));
  EXPECT_EQ(t2m::read_joints_npy(out / "walk.npy").num_frames, 4000);
}
#endif

}  // namespace
