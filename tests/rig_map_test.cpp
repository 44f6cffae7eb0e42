// skeleton/rig_map: rigs without a map first, then detection and the interpolated joints, then
// the real Bandai-Namco and CMU clips mapped to the 22 SMPL joints (metres, Y up, 20 fps).
#include "skeleton/rig_map.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "shared_data.h"
#include "skeleton/error.h"
#include "skeleton/skeleton_def.h"

namespace fs = std::filesystem;

namespace {

const char* const kBandaiWalk = "data/bandai-namco/dataset-1/data/dataset-1_walk_normal_001.bvh.gz";

fs::path cmu_dir() {
  if (const char* env = std::getenv("T2M_CMU_BVH_DIR"); env && *env) return env;
  return "/usr/share/assimp/models/BVH";  // Debian's assimp-testmodels package
}

void expect_error(const std::function<void()>& fn, const std::vector<std::string>& parts) {
  try {
    fn();
    ADD_FAILURE() << "no error";
  } catch (const t2m::Error& e) {
    const std::string msg = e.what();
    for (const std::string& part : parts)
      EXPECT_NE(msg.find(part), std::string::npos) << "message lacks '" << part << "': " << msg;
  }
}

// A BVH with the given joint names, each a child of the previous one, 1 unit apart in y.
std::string chain_bvh(const std::vector<std::string>& names, int frames) {
  std::string t = "HIERARCHY\n";
  for (std::size_t i = 0; i < names.size(); ++i)
    t += std::string(i ? "JOINT " : "ROOT ") + names[i] + "\n{\nOFFSET 0 " + (i ? "1" : "0") + " 0\n" +
         (i ? "CHANNELS 3 Zrotation Xrotation Yrotation\n" : "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n");
  for (std::size_t i = 0; i < names.size(); ++i) t += "}\n";
  t += "MOTION\nFrames: " + std::to_string(frames) + "\nFrame Time: 0.05\n";
  for (int f = 0; f < frames; ++f) {
    for (std::size_t c = 0; c < 3 + 3 * names.size(); ++c) t += c ? " 0" : "0";
    t += "\n";
  }
  return t;
}

const std::vector<std::string> kBandaiNames = {
    "joint_Root", "Hips",       "Spine",      "Chest",   "Neck",       "Head",       "Shoulder_L", "UpperArm_L",
    "LowerArm_L", "Hand_L",     "Shoulder_R", "UpperArm_R", "LowerArm_R", "Hand_R",   "UpperLeg_L", "LowerLeg_L",
    "Foot_L",     "Toes_L",     "UpperLeg_R", "LowerLeg_R", "Foot_R",     "Toes_R"};

// ---------------------------------------------------------------------------------------------
// Invalid inputs

TEST(RigMap, RigWithoutAMapNamesFileAndMissingJoints) {
  const t2m::BvhMotion m = t2m::parse_bvh(chain_bvh({"Root", "Torso", "Skull"}, 2), "robot.bvh");
  expect_error([&] { t2m::detect_rig(m); },
               {"robot.bvh", "rig", "no joint map for this rig", "Root, Torso, Skull", "closest known rig", "lacks"});
  expect_error([&] { t2m::bvh_to_t2m_joints(m); }, {"robot.bvh", "no joint map"});
  // Almost a Bandai-Namco rig: the closest map is named with exactly the joints that are missing.
  std::vector<std::string> names = kBandaiNames;
  names.erase(std::remove(names.begin(), names.end(), "Toes_R"), names.end());
  names.erase(std::remove(names.begin(), names.end(), "Chest"), names.end());
  const t2m::BvhMotion almost = t2m::parse_bvh(chain_bvh(names, 1), "almost.bvh");
  expect_error([&] { t2m::detect_rig(almost); }, {"almost.bvh", "'bandai-namco' lacks Chest, Toes_R"});
  // Forcing a map onto the wrong rig.
  const t2m::RigMap& cmu = t2m::known_rig_maps()[1];
  ASSERT_EQ(cmu.name, "cmu-cgspeed");
  const t2m::BvhMotion bandai = t2m::parse_bvh(chain_bvh(kBandaiNames, 1), "bandai.bvh");
  expect_error([&] { t2m::map_rig(bandai, cmu); }, {"bandai.bvh", "not a 'cmu-cgspeed' rig", "LeftUpLeg", "RightToeBase"});
  // No frames.
  const t2m::BvhMotion empty = t2m::parse_bvh(chain_bvh(kBandaiNames, 0), "empty.bvh");
  expect_error([&] { t2m::bvh_to_t2m_joints(empty); }, {"empty.bvh", "no frames"});
}

// ---------------------------------------------------------------------------------------------
// Edges

TEST(RigMap, KnownMapsAreComplete) {
  const auto& maps = t2m::known_rig_maps();
  ASSERT_EQ(maps.size(), 3u);
  EXPECT_EQ(maps[0].name, "bandai-namco");
  EXPECT_EQ(maps[2].name, "t2m-smpl22");
  EXPECT_DOUBLE_EQ(maps[0].metres_per_unit, 0.01);
  EXPECT_NEAR(maps[1].metres_per_unit, 0.056444, 1e-6);
  EXPECT_EQ(maps[2].required_joints().size(), 22u);
  for (const auto& m : maps)
    for (const auto& s : m.joints) {
      EXPECT_FALSE(s.path.empty()) << m.name;
      EXPECT_GE(s.fraction, 0.0);
      EXPECT_LE(s.fraction, 1.0);
    }
  // The Bandai map uses 21 of its 22 joints (not joint_Root, which stays at the origin).
  const auto req = maps[0].required_joints();
  EXPECT_EQ(req.size(), 21u);
  EXPECT_FALSE(std::binary_search(req.begin(), req.end(), "joint_Root"));
  EXPECT_TRUE(std::is_sorted(req.begin(), req.end()));
}

TEST(RigMap, DetectsRigsFromJointNames) {
  struct Case {
    std::vector<std::string> names;
    const char* rig;
  };
  const std::vector<Case> cases = {
      {kBandaiNames, "bandai-namco"},
      {t2m::t2m_skeleton().joint_names, "t2m-smpl22"},
      {{"Hips", "LHipJoint", "LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToeBase", "RightUpLeg", "RightLeg", "RightFoot",
        "RightToeBase", "Spine", "Spine1", "Neck1", "Head", "LeftArm", "LeftForeArm", "LeftHand", "RightArm",
        "RightForeArm", "RightHand"},
       "cmu-cgspeed"},
  };
  for (const Case& c : cases) {
    const t2m::BvhMotion m = t2m::parse_bvh(chain_bvh(c.names, 1), "x.bvh");
    EXPECT_EQ(t2m::detect_rig(m).name, c.rig);
  }
}

TEST(RigMap, InterpolatedSpineJointsLieAlongTheSourceSpine) {
  // A straight Bandai-named chain, 1 cm per bone: Hips at y = 1, Spine 2, Chest 3, Neck 4 (cm).
  const t2m::BvhMotion m = t2m::parse_bvh(chain_bvh(kBandaiNames, 3), "line.bvh");
  const t2m::JointMotion j = t2m::bvh_to_t2m_joints(m);
  EXPECT_EQ(j.num_joints, 22);
  EXPECT_FLOAT_EQ(j.fps, 20.0f);
  EXPECT_EQ(j.num_frames, 3);
  // Arc Hips -> Neck is 3 cm long: spine1/2/3 at 0.22, 0.48, 0.58 of it (metres).
  EXPECT_NEAR(j.at(0, 0).y, 0.01f, 1e-7f);
  EXPECT_NEAR(j.at(0, 3).y, 0.01f + 0.22f * 0.03f, 1e-7f);
  EXPECT_NEAR(j.at(0, 6).y, 0.01f + 0.48f * 0.03f, 1e-7f);
  EXPECT_NEAR(j.at(0, 9).y, 0.01f + 0.58f * 0.03f, 1e-7f);
  EXPECT_NEAR(j.at(0, 12).y, 0.04f, 1e-7f);
  EXPECT_NEAR(j.at(0, 21).y, 0.13f, 1e-6f);  // Hand_R is joint 13 of the chain
}

// ---------------------------------------------------------------------------------------------
// Real clips

float lowest_foot(const t2m::JointMotion& j, int f) {
  return std::min({j.at(f, 7).y, j.at(f, 8).y, j.at(f, 10).y, j.at(f, 11).y});
}

// Average over frames of the cosine between cross(left_hip - right_hip, up) and the horizontal
// direction the feet point (ankle -> toe): > 0 when "left" is the body's left (SMPL: left is +x
// when facing +z).
float sidedness(const t2m::JointMotion& j) {
  double s = 0.0;
  for (int f = 0; f < j.num_frames; ++f) {
    const glm::vec3 across = j.at(f, 1) - j.at(f, 2);
    const glm::vec3 fwd = glm::cross(across, glm::vec3(0, 1, 0));
    glm::vec3 feet = (j.at(f, 10) - j.at(f, 7)) + (j.at(f, 11) - j.at(f, 8));
    feet.y = 0.0f;
    s += glm::dot(glm::normalize(fwd), glm::normalize(feet));
  }
  return static_cast<float>(s / j.num_frames);
}

TEST(RigMapReal, BandaiNamcoWalk) {
  T2M_REQUIRE_SHARED(kBandaiWalk);
  const t2m::BvhMotion m = t2m::read_bvh(t2m::test::shared_path(kBandaiWalk));
  EXPECT_EQ(t2m::detect_rig(m).name, "bandai-namco");
  const t2m::JointMotion j = t2m::bvh_to_t2m_joints(m);
  EXPECT_EQ(j.num_joints, 22);
  EXPECT_EQ(j.num_frames, 130);  // 195 frames at 30 fps
  EXPECT_FLOAT_EQ(j.fps, 20.0f);
  // Metres: pelvis at ~0.9 m, head at ~1.4 m, feet on the floor, spine joints in order.
  EXPECT_NEAR(j.at(0, 0).y, 0.9027f, 1e-4f);
  EXPECT_NEAR(j.at(0, 15).y, 1.377f, 0.01f);
  for (int f = 0; f < j.num_frames; ++f) {
    ASSERT_LT(lowest_foot(j, f), 0.12f) << f;
    ASSERT_GT(lowest_foot(j, f), -0.02f) << f;
    ASSERT_LT(j.at(f, 0).y, j.at(f, 3).y);
    ASSERT_LT(j.at(f, 3).y, j.at(f, 6).y);
    ASSERT_LT(j.at(f, 6).y, j.at(f, 9).y);
    ASSERT_LT(j.at(f, 9).y, j.at(f, 12).y);
    ASSERT_LT(j.at(f, 12).y, j.at(f, 15).y);
  }
  EXPECT_GT(sidedness(j), 0.8f);
  // Walks ~8 m along +z in 6.5 s.
  EXPECT_GT(j.at(j.num_frames - 1, 0).z - j.at(0, 0).z, 7.0f);
  // Frame 2 of the output is source frame 3 exactly.
  const t2m::JointMotion src = t2m::bvh_positions(m, {0.0, false, 0.01});
  EXPECT_NEAR(glm::length(j.at(2, 20) - src.at(3, 9)), 0.0f, 1e-6f);  // Hand_L
}

TEST(RigMapReal, CmuClipsHavePlausibleHeightAndFeetOnTheFloor) {
  if (!fs::exists(cmu_dir() / "01_01.bvh")) GTEST_SKIP() << "CMU clips absent in " << cmu_dir();
  for (const char* name : {"01_01.bvh", "01_03.bvh"}) {
    SCOPED_TRACE(name);
    const t2m::BvhMotion m = t2m::read_bvh(cmu_dir() / name);
    EXPECT_EQ(t2m::detect_rig(m).name, "cmu-cgspeed");
    const t2m::JointMotion j = t2m::bvh_to_t2m_joints(m);
    EXPECT_EQ(j.num_frames, t2m::resampled_frame_count(m.num_frames, 120.0, 20.0));
    // Frame 0 is a T-pose: stature from the source's head top, and the SMPL head joint.
    const int top = m.find("Head_End");
    t2m::BvhPositionOptions all;
    all.include_end_sites = true;
    all.scale = t2m::known_rig_maps()[1].metres_per_unit;
    const t2m::JointMotion src = t2m::bvh_positions(m, all);
    const float floor0 = lowest_foot(j, 0);
    const float stature = src.at(0, top).y - floor0;
    EXPECT_GT(stature, 1.4f);
    EXPECT_LT(stature, 2.0f);
    EXPECT_GT(j.at(0, 15).y - floor0, 1.3f);
    EXPECT_LT(j.at(0, 15).y - floor0, 1.9f);
    EXPECT_GT(j.at(0, 0).y - floor0, 0.8f);  // pelvis height of an adult
    EXPECT_LT(j.at(0, 0).y - floor0, 1.1f);
    // Feet near the floor: the lowest foot joint over the clip is within a few cm of y = 0, and
    // frame 0 stands on it.
    float lowest = 1e9f;
    for (int f = 0; f < j.num_frames; ++f) lowest = std::min(lowest, lowest_foot(j, f));
    EXPECT_NEAR(lowest, 0.0f, 0.05f);
    EXPECT_NEAR(floor0, 0.0f, 0.08f);
    EXPECT_GT(sidedness(j), 0.5f);
    // Collars between the neck base and the shoulders.
    const float spine_to_shoulder = glm::length(j.at(0, 16) - j.at(0, 9));
    EXPECT_LT(glm::length(j.at(0, 13) - j.at(0, 9)), spine_to_shoulder);
    EXPECT_LT(glm::length(j.at(0, 13) - j.at(0, 16)), spine_to_shoulder);
  }
}

}  // namespace
