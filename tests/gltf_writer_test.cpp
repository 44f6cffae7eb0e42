// glTF export (skeleton/gltf_writer.h): bad input first, then the file read back with tinygltf's
// loader (Debian libtinygltf-dev; independent of the writer's own JSON) and forward kinematics of
// its nodes and animation: every joint of every frame within 1 mm of the motion, at 20, 30 and 60
// fps, for HumanML3D 012314, a Bandai-Namco take and a generated fixture motion; the skinned body
// follows the bones; the project's own reader (gltf_reader.h) gets the motion back too.
#include "skeleton/gltf_writer.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>

#define TINYGLTF_IMPLEMENTATION
#define TINYGLTF_NO_STB_IMAGE
#define TINYGLTF_NO_STB_IMAGE_WRITE
#define TINYGLTF_NO_EXTERNAL_IMAGE
#include <tiny_gltf.h>

#include "expect_error.h"
#include "shared_data.h"
#include "skeleton/bvh.h"
#include "skeleton/bvh_writer.h"
#include "skeleton/gltf_reader.h"
#include "skeleton/kinematics.h"
#include "skeleton/npy.h"
#include "skeleton/resample.h"
#include "skeleton/rig_map.h"
#include "skeleton/skeleton_def.h"

namespace fs = std::filesystem;

namespace {

const char* const kHumanML3D = "data/humanml3d/new_joints/012314.npy";
const char* const kBandaiWalk = "data/bandai-namco/dataset-1/data/dataset-1_walk_normal_001.bvh.gz";
constexpr double kMillimetre = 1e-3;

class GltfWriterTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("t2m_gltf_writer_test_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

// ---- a test-only glTF evaluator over tinygltf's model ------------------------------------------

tinygltf::Model load(const fs::path& p) {
  tinygltf::TinyGLTF loader;
  tinygltf::Model model;
  std::string err, warn;
  const bool ok = p.extension() == ".glb" ? loader.LoadBinaryFromFile(&model, &err, &warn, p.string())
                                          : loader.LoadASCIIFromFile(&model, &err, &warn, p.string());
  EXPECT_TRUE(ok) << err;
  EXPECT_EQ(err, "");
  EXPECT_EQ(warn, "");
  return model;
}

template <typename T>
std::vector<T> read_accessor(const tinygltf::Model& m, int index, int width) {
  const tinygltf::Accessor& a = m.accessors[static_cast<std::size_t>(index)];
  const tinygltf::BufferView& v = m.bufferViews[static_cast<std::size_t>(a.bufferView)];
  const auto& data = m.buffers[static_cast<std::size_t>(v.buffer)].data;
  const std::size_t stride = v.byteStride ? v.byteStride : sizeof(T) * static_cast<std::size_t>(width);
  std::vector<T> out(a.count * static_cast<std::size_t>(width));
  for (std::size_t i = 0; i < a.count; ++i)
    std::memcpy(&out[i * static_cast<std::size_t>(width)], data.data() + v.byteOffset + a.byteOffset + i * stride,
                sizeof(T) * static_cast<std::size_t>(width));
  return out;
}

// World matrices of every node at animation key k (the writer keys every frame).
struct Evaluated {
  std::vector<float> times;
  std::vector<std::vector<glm::dmat4>> world;  // [key][node]
};

Evaluated evaluate(const tinygltf::Model& m) {
  Evaluated e;
  const std::size_t N = m.nodes.size();
  std::vector<int> parent(N, -1);
  for (std::size_t n = 0; n < N; ++n)
    for (int c : m.nodes[n].children) parent[static_cast<std::size_t>(c)] = static_cast<int>(n);
  EXPECT_EQ(m.animations.size(), 1u);
  if (m.animations.empty()) return e;
  const tinygltf::Animation& anim = m.animations[0];
  std::map<std::pair<int, std::string>, std::vector<float>> tracks;
  for (const auto& ch : anim.channels) {
    const auto& s = anim.samplers[static_cast<std::size_t>(ch.sampler)];
    EXPECT_EQ(s.interpolation, "LINEAR");
    const std::vector<float> t = read_accessor<float>(m, s.input, 1);
    if (e.times.empty()) e.times = t;
    EXPECT_EQ(t, e.times);  // one shared key time line
    tracks[{ch.target_node, ch.target_path}] = read_accessor<float>(m, s.output, ch.target_path == "rotation" ? 4 : 3);
  }
  for (std::size_t k = 0; k < e.times.size(); ++k) {
    std::vector<glm::dmat4> world(N);
    for (std::size_t n = 0; n < N; ++n) {  // the writer puts parents first
      const auto& node = m.nodes[n];
      glm::dvec3 t(0.0);
      glm::dquat r(1, 0, 0, 0);
      if (node.translation.size() == 3) t = {node.translation[0], node.translation[1], node.translation[2]};
      if (node.rotation.size() == 4) r = glm::dquat(node.rotation[3], node.rotation[0], node.rotation[1], node.rotation[2]);
      EXPECT_TRUE(node.matrix.empty());
      EXPECT_TRUE(node.scale.empty());
      if (auto it = tracks.find({static_cast<int>(n), "translation"}); it != tracks.end())
        t = {it->second[3 * k], it->second[3 * k + 1], it->second[3 * k + 2]};
      if (auto it = tracks.find({static_cast<int>(n), "rotation"}); it != tracks.end())
        r = glm::dquat(it->second[4 * k + 3], it->second[4 * k], it->second[4 * k + 1], it->second[4 * k + 2]);
      const glm::dmat4 local = glm::translate(glm::dmat4(1.0), t) * glm::mat4_cast(r);
      if (parent[n] >= 0) EXPECT_LT(parent[n], static_cast<int>(n));
      world[n] = parent[n] < 0 ? local : world[static_cast<std::size_t>(parent[n])] * local;
    }
    e.world.push_back(std::move(world));
  }
  return e;
}

// The 22 t2m joints of every key, found by node name.
t2m::JointMotion joints_of(const tinygltf::Model& m, const Evaluated& e) {
  const t2m::SkeletonDef& s = t2m::t2m_skeleton();
  std::vector<int> node(22, -1);
  for (std::size_t n = 0; n < m.nodes.size(); ++n)
    for (int j = 0; j < 22; ++j)
      if (m.nodes[n].name == s.joint_names[static_cast<std::size_t>(j)]) node[static_cast<std::size_t>(j)] = static_cast<int>(n);
  for (int j = 0; j < 22; ++j) EXPECT_GE(node[static_cast<std::size_t>(j)], 0) << s.joint_names[static_cast<std::size_t>(j)];
  const double fps = e.times.size() > 1 ? (e.times.size() - 1) / static_cast<double>(e.times.back()) : 20.0;
  t2m::JointMotion out(static_cast<int>(e.world.size()), 22, static_cast<float>(fps));
  for (int f = 0; f < out.num_frames; ++f)
    for (int j = 0; j < 22; ++j)
      if (node[static_cast<std::size_t>(j)] >= 0)
        out.at(f, j) = glm::vec3(e.world[static_cast<std::size_t>(f)][static_cast<std::size_t>(node[static_cast<std::size_t>(j)])][3]);
  return out;
}

double max_distance(const t2m::JointMotion& a, const t2m::JointMotion& b) {
  EXPECT_EQ(a.num_frames, b.num_frames);
  EXPECT_EQ(a.num_joints, b.num_joints);
  if (a.positions.size() != b.positions.size()) return std::numeric_limits<double>::infinity();
  double d = 0.0;
  for (std::size_t i = 0; i < a.positions.size(); ++i)
    d = std::max(d, static_cast<double>(glm::length(a.positions[i] - b.positions[i])));
  return d;
}

// What the rig holds: the official FK of the official IK with the target offsets.
t2m::JointMotion on_target_skeleton(const t2m::JointMotion& m) {
  const t2m::SkeletonDef& s = t2m::t2m_skeleton();
  std::vector<glm::vec3> roots;
  for (int f = 0; f < m.num_frames; ++f) roots.push_back(m.at(f, 0));
  return t2m::forward_kinematics(t2m::inverse_kinematics(m, s, false), roots, s.target_offsets, s, m.fps);
}

// A generated motion: every joint swinging on its own sine, the root walking forward and bobbing,
// on the target skeleton (so the rig holds it exactly).
t2m::JointMotion fixture_motion(int frames = 60) {
  const t2m::SkeletonDef& s = t2m::t2m_skeleton();
  std::vector<glm::quat> rot;
  std::vector<glm::vec3> roots;
  for (int f = 0; f < frames; ++f) {
    const float t = f / 20.0f;
    for (int j = 0; j < 22; ++j) {
      const glm::vec3 axis = glm::normalize(glm::vec3(std::sin(1.0f + j), std::cos(2.0f * j), 0.5f + 0.1f * j));
      rot.push_back(glm::angleAxis(0.9f * std::sin(2.0f * t + 0.7f * j), axis));
    }
    roots.emplace_back(0.05f * std::sin(t), 0.9f + 0.03f * std::sin(6.0f * t), 1.2f * t);
  }
  return t2m::forward_kinematics(rot, roots, s.target_offsets, s, 20.0f);
}

t2m::RigAnimation at_fps(const t2m::RigAnimation& rig, double fps) {
  t2m::ResampleJob job;
  job.rig = &rig;
  job.fps = fps;
  return job.run();
}

// Writes the rig, reads it back with tinygltf and checks FK against `expected` (same rate).
void expect_round_trip(const fs::path& path, const t2m::RigAnimation& rig, const t2m::JointMotion& expected) {
  t2m::write_gltf(path, rig);
  const tinygltf::Model m = load(path);
  const Evaluated e = evaluate(m);
  const t2m::JointMotion got = joints_of(m, e);
  EXPECT_LT(max_distance(got, expected), kMillimetre) << path;
  ASSERT_FALSE(e.times.empty());
  EXPECT_NEAR(e.times.back(), rig.duration(), 1e-5);
}

// For each rate: the file at that rate against the resampled joints; the duration equals the
// source's within one output frame; at 20 fps, the motion itself.
void expect_all_rates(const fs::path& dir, const t2m::JointMotion& motion, const t2m::JointMotion& held) {
  const t2m::RigAnimation rig = t2m::t2m_rig_animation(motion);
  EXPECT_LT(max_distance(t2m::rig_joints(rig), held), 0.05 * kMillimetre);
  for (double fps : {20.0, 30.0, 60.0}) {
    SCOPED_TRACE(fps);
    const t2m::RigAnimation r = at_fps(rig, fps);
    EXPECT_NEAR(r.duration(), (motion.num_frames - 1) / 20.0, 1.0 / fps);
    const t2m::JointMotion expected = fps == 20.0 ? held : t2m::rig_joints(r);
    for (const char* ext : {".glb", ".gltf"}) expect_round_trip(dir / ("m" + std::string(ext)), r, expected);
    // Where the rates meet (every frame at 20, every 3rd at 60, every 3rd at 30 against every
    // 2nd at 20) the resampled motion is the original's frame.
    const int step_out = fps == 30.0 ? 3 : static_cast<int>(fps / 20.0), step_in = fps == 30.0 ? 2 : 1;
    const t2m::JointMotion res = t2m::rig_joints(r);
    for (int k = 0; k * step_in < motion.num_frames && k * step_out < res.num_frames; ++k)
      for (int j = 0; j < 22; ++j)
        ASSERT_LT(glm::length(res.at(k * step_out, j) - held.at(k * step_in, j)), kMillimetre) << k << " " << j;
  }
}

// ---------------------------------------------------------------------------------------------
// Invalid inputs

TEST_F(GltfWriterTest, InvalidRigsAreErrors) {
  using t2m::test::expect_error_with;
  t2m::GltfExportJob job;
  job.source = "x.glb";
  expect_error_with([&] { job.run(); }, {"x.glb", "no motion"});
  t2m::RigAnimation rig = t2m::t2m_rig_animation(fixture_motion(3));
  for (int frames : {0, 1}) {
    t2m::RigAnimation r = rig;
    r.num_frames = frames;
    r.local.resize(static_cast<std::size_t>(frames) * r.num_nodes());
    r.root.resize(static_cast<std::size_t>(frames));
    job.rig = &r;
    expect_error_with([&] { job.run(); }, {"x.glb", "frames", std::to_string(frames) + " frame(s)", "at least 2"});
  }
  {
    t2m::RigAnimation r = rig;
    r.fps = 0.0;
    job.rig = &r;
    expect_error_with([&] { job.run(); }, {"fps", "positive"});
  }
  {
    t2m::RigAnimation r = rig;
    r.local.pop_back();
    job.rig = &r;
    expect_error_with([&] { job.run(); }, {"do not match"});
  }
  {
    t2m::RigAnimation r = rig;
    r.frame(1)[4] = glm::dquat(2, 0, 0, 0);
    job.rig = &r;
    expect_error_with([&] { job.run(); }, {"node 4 at frame 1", "unit quaternion"});
    r.frame(1)[4] = glm::dquat(std::nan(""), 0, 0, 0);
    expect_error_with([&] { job.run(); }, {"node 4 at frame 1"});
  }
  {
    t2m::RigAnimation r = rig;
    r.nodes[3].parent = 5;
    job.rig = &r;
    expect_error_with([&] { job.run(); }, {"node 3", "after its parent"});
    r.nodes[3].parent = -1;
    expect_error_with([&] { job.run(); }, {"only node 0 is a root"});
  }
}

TEST_F(GltfWriterTest, UnwritablePathsAreErrorsAndLeaveNoFile) {
  using t2m::test::expect_error_with;
  const t2m::RigAnimation rig = t2m::t2m_rig_animation(fixture_motion(5));
  for (const char* name : {"out.fbx", "out.glb.gz", "out", "out.gltf.json"}) {
    expect_error_with([&] { t2m::write_gltf(dir_ / name, rig); }, {(dir_ / name).string(), ".glb or .gltf"});
  }
  const fs::path missing = dir_ / "no" / "such" / "out.glb";
  expect_error_with([&] { t2m::write_gltf(missing, rig); }, {missing.string()});
  std::ofstream(dir_ / "afile") << "x";
  expect_error_with([&] { t2m::write_gltf(dir_ / "afile" / "out.glb", rig); }, {(dir_ / "afile" / "out.glb").string()});
  if (::geteuid() != 0) {  // root writes anywhere
    fs::create_directories(dir_ / "ro");
    fs::permissions(dir_ / "ro", fs::perms::owner_read | fs::perms::owner_exec);
    expect_error_with([&] { t2m::write_gltf(dir_ / "ro" / "out.glb", rig); }, {(dir_ / "ro" / "out.glb").string()});
    fs::permissions(dir_ / "ro", fs::perms::owner_all);
  }
  t2m::RigAnimation one = rig;
  one.num_frames = 1;
  one.local.resize(one.num_nodes());
  one.root.resize(1);
  expect_error_with([&] { t2m::write_gltf(dir_ / "one.glb", one); }, {(dir_ / "one.glb").string(), "1 frame(s)"});
  // Nothing at all was left behind, not even a temporary file.
  std::vector<std::string> left;
  for (const auto& e : fs::recursive_directory_iterator(dir_))
    if (e.is_regular_file() && e.path().filename() != "afile") left.push_back(e.path().string());
  EXPECT_TRUE(left.empty()) << left.front();
}

// ---------------------------------------------------------------------------------------------
// The file

TEST_F(GltfWriterTest, GlbContainerIsWellFormed) {
  const t2m::RigAnimation rig = t2m::t2m_rig_animation(fixture_motion(10));
  t2m::GltfExportJob job;
  job.rig = &rig;
  const std::string glb = job.run();
  auto u32 = [&](std::size_t at) {
    std::uint32_t v;
    std::memcpy(&v, glb.data() + at, 4);
    return v;
  };
  ASSERT_GE(glb.size(), 28u);
  EXPECT_EQ(glb.substr(0, 4), "glTF");
  EXPECT_EQ(u32(4), 2u);
  EXPECT_EQ(u32(8), glb.size());
  const std::uint32_t json_len = u32(12);
  EXPECT_EQ(json_len % 4, 0u);
  EXPECT_EQ(u32(16), 0x4E4F534Au);
  EXPECT_EQ(u32(20 + json_len + 4), 0x004E4942u);
  EXPECT_EQ(20 + json_len + 8 + u32(20 + json_len), glb.size());
  job.binary = false;
  const std::string text = job.run();
  EXPECT_EQ(text.front(), '{');
  EXPECT_NE(text.find("data:application/octet-stream;base64,"), std::string::npos);
}

TEST_F(GltfWriterTest, SkinIsTheNamedRigInItsRestPoseWithACapsuleBody) {
  const t2m::SkeletonDef& s = t2m::t2m_skeleton();
  const t2m::RigAnimation rig = t2m::t2m_rig_animation(fixture_motion(10));
  t2m::write_gltf(dir_ / "m.glb", rig);
  const tinygltf::Model m = load(dir_ / "m.glb");
  EXPECT_EQ(m.asset.version, "2.0");
  ASSERT_EQ(m.skins.size(), 1u);
  ASSERT_EQ(m.nodes.size(), rig.num_nodes() + 1);  // the rig and the body
  EXPECT_EQ(m.skins[0].joints.size(), rig.num_nodes());
  // Every SMPL joint is a node of that name whose rest translation is the target offset.
  for (int j = 1; j < 22; ++j) {
    const auto it = std::find_if(m.nodes.begin(), m.nodes.end(),
                                 [&](const tinygltf::Node& n) { return n.name == s.joint_names[static_cast<std::size_t>(j)]; });
    ASSERT_NE(it, m.nodes.end()) << s.joint_names[static_cast<std::size_t>(j)];
    ASSERT_EQ(it->translation.size(), 3u);
    for (int k = 0; k < 3; ++k) EXPECT_FLOAT_EQ(static_cast<float>(it->translation[static_cast<std::size_t>(k)]), s.target_offsets[static_cast<std::size_t>(j)][k]);
    EXPECT_TRUE(it->rotation.empty());  // the rest pose has no rotation
  }
  // One rotation track per rotating node and the root's translation.
  int rotating = 0;
  for (const auto& n : rig.nodes) rotating += n.end_site ? 0 : 1;
  ASSERT_EQ(m.animations.size(), 1u);
  EXPECT_EQ(m.animations[0].channels.size(), static_cast<std::size_t>(rotating) + 1);
  // The body: a skinned mesh on a root node without a transform, a few thousand triangles, every
  // vertex bound to one joint with weight 1.
  const tinygltf::Node& body = m.nodes.back();
  EXPECT_EQ(body.skin, 0);
  EXPECT_EQ(body.mesh, 0);
  EXPECT_TRUE(body.translation.empty() && body.rotation.empty());
  EXPECT_EQ(m.scenes[0].nodes, (std::vector<int>{0, static_cast<int>(rig.num_nodes())}));
  const auto& prim = m.meshes[0].primitives[0];
  const std::size_t triangles = m.accessors[static_cast<std::size_t>(prim.indices)].count / 3;
  EXPECT_GE(triangles, 2000u);
  EXPECT_LE(triangles, 8000u);
  const auto joints = read_accessor<std::uint8_t>(m, prim.attributes.at("JOINTS_0"), 4);
  const auto weights = read_accessor<float>(m, prim.attributes.at("WEIGHTS_0"), 4);
  ASSERT_EQ(joints.size(), weights.size());
  for (std::size_t v = 0; v < joints.size(); v += 4) {
    ASSERT_EQ(weights[v], 1.0f);
    ASSERT_EQ(weights[v + 1] + weights[v + 2] + weights[v + 3], 0.0f);
    ASSERT_LT(joints[v], rig.num_nodes());
    ASSERT_FALSE(rig.nodes[joints[v]].end_site);
  }
}

TEST_F(GltfWriterTest, SkinnedBodyFollowsTheBonesOnEveryFrame) {
  const t2m::RigAnimation rig = t2m::t2m_rig_animation(fixture_motion(40));
  t2m::write_gltf(dir_ / "m.glb", rig);
  const tinygltf::Model m = load(dir_ / "m.glb");
  const Evaluated e = evaluate(m);
  const auto& prim = m.meshes[0].primitives[0];
  const auto pos = read_accessor<float>(m, prim.attributes.at("POSITION"), 3);
  const auto joints = read_accessor<std::uint8_t>(m, prim.attributes.at("JOINTS_0"), 4);
  const auto ibm = read_accessor<float>(m, m.skins[0].inverseBindMatrices, 16);
  // Bones as the FK puts them: each node to its children.
  for (std::size_t k = 0; k < e.world.size(); k += 7) {
    std::vector<std::pair<glm::dvec3, glm::dvec3>> bones;
    for (std::size_t n = 1; n < rig.num_nodes(); ++n)
      bones.emplace_back(glm::dvec3(e.world[k][static_cast<std::size_t>(rig.nodes[n].parent)][3]), glm::dvec3(e.world[k][n][3]));
    double worst = 0.0;
    for (std::size_t v = 0; v < pos.size() / 3; ++v) {
      const int j = m.skins[0].joints[joints[4 * v]];
      glm::dmat4 inv;
      for (int c = 0; c < 16; ++c) inv[c / 4][c % 4] = ibm[16 * static_cast<std::size_t>(joints[4 * v]) + c];
      const glm::dvec3 p(e.world[k][static_cast<std::size_t>(j)] * inv * glm::dvec4(pos[3 * v], pos[3 * v + 1], pos[3 * v + 2], 1.0));
      double nearest = 1e9;
      for (const auto& [a, b] : bones) {
        const glm::dvec3 ab = b - a;
        const double len2 = glm::dot(ab, ab);
        const double t = len2 > 0 ? std::clamp(glm::dot(p - a, ab) / len2, 0.0, 1.0) : 0.0;
        nearest = std::min(nearest, glm::length(p - (a + t * ab)));
      }
      worst = std::max(worst, nearest);
    }
    EXPECT_LT(worst, 0.121) << "key " << k;  // within the widest radius (the chest's) of some bone
    EXPECT_GT(worst, 0.03) << "key " << k;  // and a body, not a stick figure
  }
}

// ---------------------------------------------------------------------------------------------
// Every joint of every frame within 1 mm, at 20, 30 and 60 fps

TEST_F(GltfWriterTest, GeneratedMotionAtEveryRate) {
  const t2m::JointMotion m = fixture_motion();
  expect_all_rates(dir_, m, m);
}

TEST_F(GltfWriterTest, HumanML3DMotionAtEveryRate) {
  T2M_REQUIRE_SHARED(kHumanML3D);
  const t2m::JointMotion m = t2m::read_joints_npy(t2m::test::shared_path(kHumanML3D));
  // new_joints already have the target bone lengths: the file holds the motion itself.
  expect_all_rates(dir_, m, m);
}

TEST_F(GltfWriterTest, BandaiNamcoTakeAtEveryRateAndWhereTheBvhPutsIt) {
  T2M_REQUIRE_SHARED(kBandaiWalk);
  const t2m::BvhMotion take = t2m::read_bvh(t2m::test::shared_path(kBandaiWalk));
  const t2m::JointMotion mapped = t2m::map_rig(take, t2m::detect_rig(take));
  // Bone directions are the take's, lengths the target skeleton's (as in the BVH export).
  expect_all_rates(dir_, mapped, on_target_skeleton(mapped));
  // The BVH of the same motion puts every joint in the same place as the glTF.
  const t2m::RigAnimation rig = t2m::t2m_rig_animation(mapped);
  const t2m::BvhMotion bvh = t2m::parse_bvh(t2m::format_bvh(t2m::rig_to_bvh(rig)), "rig.bvh");
  t2m::RigMapOptions keep;
  keep.fps = 0.0;
  t2m::write_gltf(dir_ / "m.glb", rig);
  const tinygltf::Model g = load(dir_ / "m.glb");
  EXPECT_LT(max_distance(joints_of(g, evaluate(g)), t2m::bvh_to_t2m_joints(bvh, keep)), kMillimetre);
}

// The project's own reader: glTF is a motion the project reads (at 20 fps, whatever the file's rate).
TEST_F(GltfWriterTest, ReaderGetsTheMotionBackAtTwentyFps) {
  const t2m::JointMotion m = fixture_motion();
  const t2m::RigAnimation rig = t2m::t2m_rig_animation(m);
  for (double fps : {20.0, 60.0}) {
    for (const char* name : {"m.glb", "m.gltf"}) {
      t2m::write_gltf(dir_ / name, at_fps(rig, fps));
      EXPECT_NEAR(t2m::gltf_animation_fps(dir_ / name), fps, 1e-3);
      const t2m::JointMotion back = t2m::read_gltf_joints(dir_ / name, 20.0);
      EXPECT_LT(max_distance(back, m), kMillimetre) << name << " at " << fps;
      EXPECT_EQ(back.fps, 20.0f);
    }
  }
  using t2m::test::expect_error_with;
  expect_error_with([&] { t2m::read_gltf_joints(dir_ / "missing.glb"); }, {"missing.glb", "no such file"});
  std::ofstream(dir_ / "bad.gltf") << "{ not json";
  expect_error_with([&] { t2m::read_gltf_joints(dir_ / "bad.gltf"); }, {"bad.gltf", "json"});
  std::ofstream(dir_ / "empty.gltf") << R"({"asset": {"version": "2.0"}, "nodes": [{"name": "pelvis"}]})";
  expect_error_with([&] { t2m::read_gltf_joints(dir_ / "empty.gltf"); }, {"empty.gltf", "left_hip"});
  // Damaged copies of a good file: a cycle, an accessor past its buffer, a huge count, no animation.
  t2m::write_gltf(dir_ / "good.gltf", rig);
  std::ifstream in(dir_ / "good.gltf");
  const nlohmann::json good = nlohmann::json::parse(in);
  auto damaged = [&](const std::function<void(nlohmann::json&)>& edit) {
    nlohmann::json j = good;
    edit(j);
    std::ofstream(dir_ / "d.gltf") << j.dump();
    return dir_ / "d.gltf";
  };
  const int times = good["animations"][0]["samplers"][0]["input"];
  expect_error_with([&] { t2m::read_gltf_joints(damaged([](nlohmann::json& j) { j["nodes"][1]["children"].push_back(0); })); },
                    {"d.gltf", "nodes"});
  expect_error_with([&] { t2m::read_gltf_joints(damaged([&](nlohmann::json& j) { j["accessors"][times]["count"] = 10000000; })); },
                    {"d.gltf", "runs past its buffer"});
  expect_error_with([&] {
    t2m::read_gltf_joints(damaged([&](nlohmann::json& j) { j["accessors"][times]["count"] = 1000000000000000000ull; }));
  }, {"d.gltf", "runs past its buffer"});
  expect_error_with([&] { t2m::read_gltf_joints(damaged([](nlohmann::json& j) { j.erase("animations"); })); },
                    {"d.gltf", "no animation"});
  expect_error_with([&] { t2m::read_gltf_joints(damaged([](nlohmann::json& j) { j["bufferViews"][0]["buffer"] = 7; })); },
                    {"d.gltf", "missing buffer"});
}

}  // namespace
