// t2m hands `train` and `eval` to t2m-torch beside it (app/torch_commands.h), and loads no libtorch
// itself: bad hand-overs first (t2m-torch missing), then help and a real `t2m eval` of the bundled
// model through t2m, and that t2m's own commands map no libtorch library (the loader's log).
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "cli_run.h"

#include "train_fixture.h"

namespace fs = std::filesystem;

namespace {

using t2m::test::CliRun;
using t2m::test::run_shell;
using t2m::test::shell_quote;

class TorchCommands : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("t2m_torch_commands_test_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  CliRun t2m(const std::string& args, const std::string& program = T2M_CLI) {
    return run_shell(shell_quote(program) + " " + args, dir_ / "log.txt");
  }
  fs::path dir_;
};

TEST_F(TorchCommands, AMissingT2mTorchIsAnErrorNamingIt) {
  const fs::path alone = dir_ / "bin" / "t2m";
  fs::create_directories(alone.parent_path());
  fs::copy_file(T2M_CLI, alone);
  for (const char* command : {"train autoencoder", "eval --help"}) {
    const CliRun r = t2m(command, alone.string());
    EXPECT_EQ(r.code, 1) << command << ": " << r.out;
    EXPECT_NE(r.out.find((alone.parent_path() / "t2m-torch").string()), std::string::npos) << r.out;
  }
  // Its own commands still run.
  EXPECT_EQ(t2m("--version", alone.string()).code, 0);
}

TEST_F(TorchCommands, HelpComesFromT2mTorchUnderT2msName) {
  for (const char* command : {"train", "eval"}) {
    const CliRun r = t2m(std::string(command) + " --help");
    EXPECT_EQ(r.code, 0) << r.out;
    EXPECT_NE(r.out.find(std::string("Usage: t2m ") + command), std::string::npos) << r.out;
  }
  const CliRun root = t2m("--help");
  EXPECT_EQ(root.code, 0);
  for (const char* listed : {"train", "eval", "sample", "view"}) EXPECT_NE(root.out.find(listed), std::string::npos) << listed;
  // t2m info reports what t2m-torch's own process finds.
  const CliRun info = t2m("info");
  EXPECT_EQ(info.code, 0);
  EXPECT_NE(info.out.find("t2m-torch (train, eval): libtorch 1."), std::string::npos) << info.out;
  // A bad stage is t2m-torch's error, through t2m.
  const CliRun bad = t2m("train nothing");
  EXPECT_NE(bad.code, 0);
  EXPECT_NE(bad.out.find("nothing"), std::string::npos) << bad.out;
}

TEST_F(TorchCommands, EvalOfTheBundledModelRunsThroughT2m) {
  // R-precision needs whole batches of 32 test motions: the tiny dataset's train and val clips.
  const t2m::test::TinyDataset data = t2m::test::make_tiny_dataset(dir_ / "data", 24, 8);
  {
    std::ifstream train(data.dir / "train.txt"), val(data.dir / "val.txt");
    std::ofstream test(data.dir / "test.txt");
    test << train.rdbuf() << val.rdbuf();
  }
  const fs::path json = dir_ / "metrics.json";
  const CliRun r = t2m("eval --data " + shell_quote(data.dir.string()) + " --replications 1 --diversity-times 3 --mm-samples 2 --mm-repeats 2 --mm-times 1 --json " +
                       shell_quote(json.string()));
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_TRUE(fs::exists(json)) << r.out;
  EXPECT_NE(r.out.find("FID"), std::string::npos) << r.out;
}

TEST_F(TorchCommands, T2msOwnCommandsLoadNoLibtorch) {
  // The dynamic loader lists every library it maps (LD_DEBUG=files); `t2m info` quotes what
  // t2m-torch's own process (which inherits LD_DEBUG) prints, prefixed "t2m-torch": not t2m's.
  for (const char* command : {"--version", "info", "sample --text 'a person walks forward' -n 1 --length 40 --out out"}) {
    const CliRun r = run_shell("cd " + shell_quote(dir_.string()) + " && LD_DEBUG=files " + shell_quote(T2M_CLI) + " " + command,
                               dir_ / "log.txt");
    EXPECT_EQ(r.code, 0) << command << ": " << r.out.substr(r.out.size() > 2000 ? r.out.size() - 2000 : 0);
    std::istringstream lines(r.out);
    for (std::string line; std::getline(lines, line);)
      for (const char* library : {"file=libtorch", "file=libc10", "file=libgomp"})
        EXPECT_TRUE(line.rfind("t2m-torch", 0) == 0 || line.find(library) == std::string::npos) << command << ": " << line;
  }
}

}  // namespace
