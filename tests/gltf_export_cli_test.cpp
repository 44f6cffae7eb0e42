// glTF export through the CLI (t2m motion convert, t2m sample): bad output names, rates, folders
// and motions are errors that leave no file; then every kind of file the project writes (.glb and
// .gltf, from convert and from sample, at 20 and 30 fps) passes the Khronos glTF Validator with 0
// errors and 0 warnings (skipped with a message where node or the npm package is absent), and a
// generated sample's glTF puts every joint where its BVH does.
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include "cli_run.h"
#include "shared_data.h"
#include "skeleton/motion_file.h"
#include "skeleton/npy.h"

namespace fs = std::filesystem;

namespace {

const char* const kHumanML3D = "data/humanml3d/new_joints/012314.npy";

using t2m::test::CliRun;
using t2m::test::run_shell;
using t2m::test::shell_quote;

class GltfExportCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("t2m_gltf_cli_test_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "out");
    // A small walking motion of our own (the golden data may be absent).
    t2m::JointMotion m(12, 22);
    const t2m::SkeletonDef& s = t2m::t2m_skeleton();
    for (int f = 0; f < m.num_frames; ++f)
      for (int j = 0; j < 22; ++j) {
        const int p = s.parents[static_cast<std::size_t>(j)];
        m.at(f, j) = p < 0 ? glm::vec3(0.0f, 0.95f, 0.04f * f) : m.at(f, p) + s.target_offsets[static_cast<std::size_t>(j)];
      }
    for (int f = 0; f < m.num_frames; ++f) m.at(f, 20).z += 0.02f * f;  // a moving hand
    motion_ = dir_ / "walk.npy";
    t2m::write_joints_npy(motion_, m);
    t2m::JointMotion one(1, 22);
    for (int j = 0; j < 22; ++j) one.at(0, j) = m.at(0, j);
    t2m::write_joints_npy(dir_ / "one.npy", one);
  }
  void TearDown() override { fs::remove_all(dir_); }

  CliRun t2m(const std::string& args) { return run_shell(shell_quote(T2M_CLI) + " " + args, dir_ / "log.txt"); }
  std::vector<std::string> outputs() const {
    std::vector<std::string> files;
    for (const auto& e : fs::recursive_directory_iterator(dir_ / "out")) files.push_back(e.path().filename().string());
    return files;
  }
  fs::path dir_, motion_;
};

TEST_F(GltfExportCli, BadOutputsAreErrorsAndLeaveNoFile) {
  const std::string in = shell_quote(motion_.string());
  struct Case { std::string args, message; };
  const fs::path out = dir_ / "out";
  const std::vector<Case> cases = {
      {"motion convert " + in + " " + shell_quote((out / "m.fbx").string()), "cannot write this file type"},
      {"motion convert " + in + " " + shell_quote((out / "m.bvh.gz").string()), "uncompressed"},
      {"motion convert " + in + " " + shell_quote((out / "m.txt").string()), "cannot write this file type"},
      {"motion convert " + in + " " + shell_quote((out / "m.glb").string()) + " --to joints", "--to joints is written as .npy"},
      {"motion convert " + in + " " + shell_quote((out / "m.npy").string()) + " --to gltf", ".glb or .gltf"},
      {"motion convert " + in + " " + shell_quote((out / "m.glb").string()) + " --fps 0", "--fps: 0 fps is out of range"},
      {"motion convert " + in + " " + shell_quote((out / "m.glb").string()) + " --fps=-30", "--fps: -30 fps is out of range"},
      {"motion convert " + in + " " + shell_quote((out / "m.glb").string()) + " --fps 241", "--fps: 241 fps is out of range"},
      {"motion convert " + in + " " + shell_quote((out / "m.bvh").string()) + " --fps 0", "out of range"},
      {"motion convert " + in + " " + shell_quote((out / "m.npy").string()) + " --to features --fps 30", "features are the model's own frames"},
      {"motion convert " + shell_quote((dir_ / "one.npy").string()) + " " + shell_quote((out / "m.glb").string()), "1 frame(s)"},
      {"motion convert " + shell_quote((dir_ / "one.npy").string()) + " " + shell_quote((out / "m.bvh").string()) + " --fps 30", "1 frame(s)"},
      {"motion convert " + in + " " + shell_quote((dir_ / "missing" / "m.glb").string()), (dir_ / "missing" / "m.glb").string()},
      {"motion convert " + in + " " + shell_quote((dir_ / "walk.npy" / "m.glb").string()), (dir_ / "walk.npy" / "m.glb").string()},
      {"sample --text 'a person walks' --out " + shell_quote(out.string()) + " --format npy,fbx", "unknown format 'fbx'"},
      {"sample --text 'a person walks' --out " + shell_quote(out.string()) + " --fps 0", "--fps: 0 fps"},
  };
  for (const Case& c : cases) {
    const CliRun r = t2m(c.args);
    EXPECT_EQ(r.code, 1) << c.args << "\n" << r.out;
    EXPECT_NE(r.out.find("t2m: error: "), std::string::npos) << r.out;
    EXPECT_NE(r.out.find(c.message), std::string::npos) << c.args << "\n" << r.out;
    EXPECT_TRUE(outputs().empty()) << c.args << " left " << outputs().front();
  }
  if (::geteuid() != 0) {  // root writes anywhere
    fs::create_directories(dir_ / "ro");
    fs::permissions(dir_ / "ro", fs::perms::owner_read | fs::perms::owner_exec);
    const CliRun r = t2m("motion convert " + in + " " + shell_quote((dir_ / "ro" / "m.glb").string()));
    EXPECT_EQ(r.code, 1) << r.out;
    EXPECT_TRUE(fs::is_empty(dir_ / "ro"));
    fs::permissions(dir_ / "ro", fs::perms::owner_all);
  }
}

TEST_F(GltfExportCli, ConvertWritesGltfNotNpyUnderAGlbName) {
  const CliRun r = t2m("motion convert " + shell_quote(motion_.string()) + " " + shell_quote((dir_ / "out" / "m.glb").string()));
  ASSERT_EQ(r.code, 0) << r.out;
  std::ifstream in(dir_ / "out" / "m.glb", std::ios::binary);
  char magic[4] = {};
  in.read(magic, 4);
  EXPECT_EQ(std::string(magic, 4), "glTF");
  // And glTF is a motion the project reads: info, and back to joints.
  const CliRun info = t2m("motion info " + shell_quote((dir_ / "out" / "m.glb").string()));
  ASSERT_EQ(info.code, 0) << info.out;
  EXPECT_NE(info.out.find("form:      gltf"), std::string::npos) << info.out;
  EXPECT_NE(info.out.find("frames:    12 at 20 fps"), std::string::npos) << info.out;
}

TEST_F(GltfExportCli, EveryWrittenGltfPassesTheKhronosValidator) {
  const fs::path script = t2m::test::source_path("tests/gltf_validate.mjs");
  if (run_shell("node --version", dir_ / "node.txt").code != 0) GTEST_SKIP() << "node is not installed (scripts/setup.sh)";
  const fs::path out = dir_ / "out";
  fs::path in = motion_;
  if (fs::exists(t2m::test::shared_path(kHumanML3D))) in = t2m::test::shared_path(kHumanML3D);
  std::vector<fs::path> files;
  for (const std::string& name : {"m.glb", "m.gltf", "m30.glb", "m60.gltf"}) {
    const std::string fps = name.find("30") != std::string::npos ? " --fps 30" : name.find("60") != std::string::npos ? " --fps 60" : "";
    const CliRun r = t2m("motion convert " + shell_quote(in.string()) + " " + shell_quote((out / name).string()) + fps);
    ASSERT_EQ(r.code, 0) << r.out;
    files.push_back(out / name);
  }
  // From the sampler with the bundled model: both forms, at 20 and at 30 fps.
  for (const std::string& fps : {"", "30"}) {
    const fs::path d = out / ("sample" + fps);
    const CliRun r = t2m("sample --text 'a person walks forward and waves' --length 40 --seed 3 --out " + shell_quote(d.string()) +
                      " --format npy,bvh,glb,gltf" + (fps.empty() ? "" : " --fps " + fps));
    ASSERT_EQ(r.code, 0) << r.out;
    files.push_back(d / "sample_00.glb");
    files.push_back(d / "sample_00.gltf");
  }
  std::string args;
  for (const fs::path& f : files) args += " " + shell_quote(f.string());
  const CliRun v = run_shell("node " + shell_quote(script.string()) + args, dir_ / "validator.txt");
  if (v.code == 77) GTEST_SKIP() << v.out;
  EXPECT_EQ(v.code, 0) << v.out;
  for (const fs::path& f : files) EXPECT_NE(v.out.find(f.string() + ": 0 errors, 0 warnings"), std::string::npos) << v.out;
  std::printf("%s", v.out.c_str());
}

TEST_F(GltfExportCli, SampledGltfPutsEveryJointWhereItsBvhDoes) {
  const fs::path d = dir_ / "out" / "s";
  const CliRun r = t2m("sample --text 'a person walks forward' --length 60 --seed 5 --out " + shell_quote(d.string()) +
                    " --format joints,bvh,glb");
  ASSERT_EQ(r.code, 0) << r.out;
  const t2m::LoadedMotion gltf = t2m::load_motion(d / "sample_00.glb");
  const t2m::LoadedMotion bvh = t2m::load_motion(d / "sample_00.bvh");
  const t2m::JointMotion joints = t2m::read_joints_npy(d / "sample_00_joints.npy");
  ASSERT_EQ(gltf.joints.num_frames, joints.num_frames);
  ASSERT_EQ(bvh.joints.num_frames, joints.num_frames);
  float worst = 0.0f;
  for (std::size_t i = 0; i < joints.positions.size(); ++i)
    worst = std::max(worst, glm::length(gltf.joints.positions[i] - bvh.joints.positions[i]));
  EXPECT_LT(worst, 1e-3f);
  std::printf("glTF vs BVH of a generated sample: %.3g m at worst over %d frames\n", worst, joints.num_frames);
}

// A real importer: Blender's own glTF importer (optional, not a build dependency) puts the head
// of every SMPL bone on every frame where the project's reader puts the joint.
TEST_F(GltfExportCli, BlenderImportsEveryJointWhereTheProjectReadsIt) {
  if (run_shell("command -v blender", dir_ / "blender.txt").code != 0)
    GTEST_SKIP() << "blender is not installed (optional: apt-get install blender)";
  fs::path in = motion_;
  if (fs::exists(t2m::test::shared_path(kHumanML3D))) in = t2m::test::shared_path(kHumanML3D);
  const fs::path glb = dir_ / "out" / "m.glb", back = dir_ / "out" / "back.npy";
  ASSERT_EQ(t2m("motion convert " + shell_quote(in.string()) + " " + shell_quote(glb.string()) + " --fps 30").code, 0);
  ASSERT_EQ(t2m("motion convert " + shell_quote(glb.string()) + " " + shell_quote(back.string()) + " --to joints").code, 0);
  const CliRun r = run_shell("blender -b --factory-startup -P " +
                                 shell_quote(t2m::test::source_path("tools/render_gltf_blender.py").string()) + " -- " +
                                 shell_quote(glb.string()) + " - 0 " + shell_quote(back.string()),
                             dir_ / "blender_log.txt");
  const auto at = r.out.find("t2m: Blender import vs t2m joints: ");
  ASSERT_NE(at, std::string::npos) << r.out;
  const std::string line = r.out.substr(at, r.out.find('\n', at) - at);
  const double worst = std::stod(line.substr(line.find("max ") + 4));
  EXPECT_LT(worst, 1e-3) << line;
  std::printf("%s\n", line.c_str());
}

}  // namespace
