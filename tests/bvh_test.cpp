// skeleton/bvh: invalid files first (each error names the file, the line and the problem), then
// channel orders, position channels, end sites and resampling at the edges, then the real clips.
#include "skeleton/bvh.h"

#include <cmath>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "expect_error.h"
#include <unistd.h>
#include <zlib.h>

#include "shared_data.h"
#include "skeleton/atomic_file.h"
#include "skeleton/error.h"

namespace fs = std::filesystem;

namespace {

const char* const kBandaiWalk = "data/bandai-namco/dataset-1/data/dataset-1_walk_normal_001.bvh.gz";

fs::path cmu_dir() {
  if (const char* env = std::getenv("T2M_CMU_BVH_DIR"); env && *env) return env;
  return "/usr/share/assimp/models/BVH";  // Debian's assimp-testmodels package
}

#define REQUIRE_CMU(name)                                                                  \
  do {                                                                                     \
    if (!fs::exists(cmu_dir() / name))                                                     \
      GTEST_SKIP() << "CMU clip absent: " << cmu_dir() / name << " (set T2M_CMU_BVH_DIR)"; \
  } while (0)

class BvhTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("t2m_bvh_test_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path file(const std::string& name, const std::string& text) {
    const fs::path p = dir_ / name;
    t2m::write_file_atomic(p, text);
    return p;
  }
  fs::path gz_file(const std::string& name, const std::string& text) {
    const fs::path p = dir_ / name;
    gzFile g = gzopen(p.c_str(), "wb");
    EXPECT_NE(g, nullptr);
    EXPECT_EQ(gzwrite(g, text.data(), static_cast<unsigned>(text.size())), static_cast<int>(text.size()));
    gzclose(g);
    return p;
  }
  fs::path dir_;
};

// A root with 6 channels and one child with 3 (9 channels per frame).
const std::string kHierarchy =
    "HIERARCHY\n"                                                        // 1
    "ROOT Hips\n"                                                        // 2
    "{\n"                                                                // 3
    "  OFFSET 0 0 0\n"                                                   // 4
    "  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"  // 5
    "  JOINT Chest\n"                                                    // 6
    "  {\n"                                                              // 7
    "    OFFSET 0 10 0\n"                                                // 8
    "    CHANNELS 3 Zrotation Xrotation Yrotation\n"                     // 9
    "    End Site\n"                                                     // 10
    "    {\n"                                                            // 11
    "      OFFSET 0 5 0\n"                                               // 12
    "    }\n"                                                            // 13
    "  }\n"                                                              // 14
    "}\n";                                                               // 15

std::string with_motion(const std::string& frames_header, const std::string& rows) {
  return kHierarchy + "MOTION\n" + frames_header + "Frame Time: 0.05\n" + rows;  // rows start on line 19
}

void expect_error(const std::function<void()>& fn, const fs::path& path, std::vector<std::string> parts) {
  parts.insert(parts.begin(), path.string());
  t2m::test::expect_error_with(fn, parts);
}

// ---------------------------------------------------------------------------------------------
// Invalid inputs

TEST_F(BvhTest, MissingAndCorruptFiles) {
  const fs::path absent = dir_ / "absent.bvh";
  expect_error([&] { t2m::read_bvh(absent); }, absent, {"no such file"});
  const std::string good = with_motion("Frames: 1\n", "0 0 0 0 0 0 0 0 0\n");
  std::string gz;
  {
    const fs::path full = gz_file("full.bvh.gz", good + std::string(5000, ' '));
    std::FILE* f = std::fopen(full.c_str(), "rb");
    char buf[4096];
    const std::size_t n = std::fread(buf, 1, sizeof buf, f);
    std::fclose(f);
    gz.assign(buf, n / 2);  // cut the compressed stream in half
  }
  const fs::path truncated = file("truncated.bvh.gz", gz);
  expect_error([&] { t2m::read_bvh(truncated); }, truncated, {"truncated gzip"});
}

TEST_F(BvhTest, InvalidFilesNameFileLineAndProblem) {
  struct Case {
    const char* name;
    std::string text;
    std::vector<std::string> parts;
  };
  std::string no_offset = kHierarchy;
  no_offset.replace(no_offset.find("    OFFSET 0 10 0\n"), 18, "");
  const std::vector<Case> cases = {
      {"empty.bvh", "", {"line 1", "expected HIERARCHY"}},
      {"no_hierarchy.bvh", "ROOT Hips\n{\n}\n", {"line 1", "expected HIERARCHY"}},
      {"no_motion.bvh", kHierarchy, {"no MOTION section"}},
      {"no_motion_inside.bvh", "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n", {"no MOTION section"}},
      {"no_root.bvh", "HIERARCHY\nMOTION\nFrames: 0\nFrame Time: 0.1\n", {"line 2", "before any ROOT"}},
      {"too_few_values.bvh", with_motion("Frames: 2\n", "0 0 0 0 0 0 0 0 0\n0 0 0 0 0 0 0 0\n"),
       {"line 20", "wrong channel count", "frame 1 has 8 values", "declares 9 channels"}},
      {"too_many_values.bvh", with_motion("Frames: 1\n", "0 0 0 0 0 0 0 0 0 0\n"),
       {"line 19", "wrong channel count", "more than 9"}},
      {"bad_number.bvh", with_motion("Frames: 1\n", "0 0 0 0 1.2.3 0 0 0 0\n"),
       {"line 19", "bad number '1.2.3'", "frame 0, value 4"}},
      {"word_in_frame.bvh", with_motion("Frames: 1\n", "0 0 0 0 0 abc 0 0 0\n"), {"line 19", "bad number 'abc'"}},
      {"nan_in_frame.bvh", with_motion("Frames: 1\n", "0 0 0 0 0 nan 0 0 0\n"), {"line 19", "bad number 'nan'"}},
      {"inf_in_frame.bvh", with_motion("Frames: 1\n", "0 0 0 0 0 0 0 0 inf\n"), {"line 19", "bad number 'inf'"}},
      {"fewer_frames.bvh", with_motion("Frames: 3\n", "0 0 0 0 0 0 0 0 0\n0 0 0 0 0 0 0 0 0\n"),
       {"frame count mismatch", "header says 3 frames, file has 2"}},
      {"more_frames.bvh", with_motion("Frames: 1\n", "0 0 0 0 0 0 0 0 0\n0 0 0 0 0 0 0 0 0\n"),
       {"line 20", "frame count mismatch", "more frame lines"}},
      {"huge_frame_count.bvh", with_motion("Frames: 2000000000\n", "0 0 0 0 0 0 0 0 0\n"),
       {"frame count mismatch", "only"}},
      {"negative_frames.bvh", with_motion("Frames: -1\n", ""), {"line 17", "bad frame count"}},
      {"bad_frame_count.bvh", with_motion("Frames: many\n", ""), {"line 17", "bad integer for frame count"}},
      {"zero_frame_time.bvh", kHierarchy + "MOTION\nFrames: 0\nFrame Time: 0\n", {"line 18", "must be positive"}},
      {"no_frame_time.bvh", kHierarchy + "MOTION\nFrames: 0\n", {"expected 'Frame Time:'"}},
      {"unknown_channel.bvh",
       "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 3 Zrotation Wrotation Yrotation\n}\nMOTION\n",
       {"line 5", "unknown channel 'Wrotation'", "'Hips'"}},
      {"channel_count_7.bvh", "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 7 Xposition\n}\nMOTION\n",
       {"line 5", "channel count 7 out of range"}},
      {"duplicate_channel.bvh",
       "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 2 Xrotation Xrotation\n}\nMOTION\n",
       {"line 5", "'Xrotation' twice"}},
      {"channels_short.bvh",
       "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 3 Zrotation Xrotation\n}\nMOTION\n",
       {"line 6", "unknown channel '}'"}},
      {"bad_offset.bvh", "HIERARCHY\nROOT Hips\n{\n OFFSET 0 x 0\n}\nMOTION\n", {"line 4", "bad number for OFFSET: 'x'"}},
      {"missing_offset.bvh", with_motion("Frames: 0\n", ""), {}},  // replaced below
      {"end_site_channels.bvh",
       "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n End Site\n {\n  OFFSET 0 1 0\n  CHANNELS 1 Xrotation\n }\n}\nMOTION\n",
       {"line 8", "End Site cannot have CHANNELS"}},
      {"end_without_site.bvh", "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n End Sight\n", {"line 5", "expected 'End Site'"}},
      {"unexpected_word.bvh", "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n ROTATION 1\n}\nMOTION\n",
       {"line 5", "unexpected 'ROTATION'"}},
      {"unbalanced.bvh", "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\nMOTION\nFrames: 0\n", {"line 5", "unbalanced braces"}},
      {"no_brace.bvh", "HIERARCHY\nROOT Hips\n OFFSET 0 0 0\n", {"line 3", "expected '{' after 'Hips'"}},
      {"no_channels.bvh", "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n}\nMOTION\n", {"declares no channels"}},
      {"junk_after_time.bvh", kHierarchy + "MOTION\nFrames: 1\nFrame Time: 0.05 0 0 0 0 0 0 0 0 0\n",
       {"line 18", "after the frame time"}},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    if (std::string(c.name) == "missing_offset.bvh") {
      const fs::path p = file(c.name, no_offset + "MOTION\nFrames: 0\nFrame Time: 0.05\n");
      expect_error([&] { t2m::read_bvh(p); }, p, {"line 6", "joint 'Chest' has no OFFSET"});
      continue;
    }
    const fs::path p = file(c.name, c.text);
    expect_error([&] { t2m::read_bvh(p); }, p, c.parts);
    // The same text gzipped gives the same error.
    const fs::path g = gz_file(std::string(c.name) + ".gz", c.text);
    expect_error([&] { t2m::read_bvh(g); }, g, c.parts);
  }
}

TEST_F(BvhTest, DeeplyNestedHierarchyIsAnErrorNotACrash) {
  std::string text = "HIERARCHY\nROOT j\n{\nOFFSET 0 0 0\n";
  for (int i = 0; i < 100000; ++i) text += "JOINT j\n{\nOFFSET 0 1 0\n";
  const fs::path p = file("deep.bvh", text);
  expect_error([&] { t2m::read_bvh(p); }, p, {"nested deeper than"});
}

// A gzip bomb (a valid clip padded with spaces, ~1000:1) is refused before it inflates past the
// cap: 16 MiB for any file, else 64 times the compressed size (real clips are 3-5:1).
TEST_F(BvhTest, GzipBombIsRefusedNamingTheFile) {
  const std::string good = with_motion("Frames: 1\n", "0 0 0 0 0 0 0 0 0\n");
  const fs::path bomb = dir_ / "bomb.bvh.gz";
  {
    gzFile g = gzopen(bomb.c_str(), "wb9R");  // R: run-length, fast at ~1000:1
    ASSERT_NE(g, nullptr);
    gzwrite(g, good.data(), static_cast<unsigned>(good.size()));
    const std::string spaces(1 << 20, ' ');
    for (int i = 0; i < 24; ++i) ASSERT_EQ(gzwrite(g, spaces.data(), static_cast<unsigned>(spaces.size())), 1 << 20);
    gzclose(g);
  }
  ASSERT_LT(fs::file_size(bomb), 256u << 10);  // 16 MiB / 64: the floor, not the ratio, refuses it
  expect_error([&] { t2m::read_bvh(bomb); }, bomb, {"decompresses to more than 16 MiB", "refused as a gzip bomb"});
  // The same ratio under the floor is an odd but valid clip (a long constant pose compresses so).
  const fs::path padded = gz_file("padded.bvh.gz", good + std::string(std::size_t{4} << 20, ' '));
  EXPECT_EQ(t2m::read_bvh(padded).num_frames, 1);
}

// ---------------------------------------------------------------------------------------------
// Edges

// A two-joint chain: root at the origin with the given rotation channels and angles, child at
// (1, 0, 0). Returns the child's global position.
glm::vec3 child_position(const std::string& channels, const std::string& angles) {
  const std::string text = "HIERARCHY\nROOT a\n{\n OFFSET 0 0 0\n CHANNELS 3 " + channels +
                           "\n JOINT b\n {\n  OFFSET 1 0 0\n  CHANNELS 0\n }\n}\nMOTION\nFrames: 1\nFrame Time: 1\n" +
                           angles + "\n";
  const t2m::BvhMotion m = t2m::parse_bvh(text, "inline");
  return t2m::bvh_positions(m).at(0, 1);
}

TEST(BvhEdges, RotationChannelsComposeInTheOrderListed) {
  struct Case {
    const char* channels;
    const char* angles;
    glm::vec3 expected;
  };
  const std::vector<Case> cases = {
      {"Zrotation Xrotation Yrotation", "0 0 0", {1, 0, 0}},
      {"Zrotation Xrotation Yrotation", "90 0 0", {0, 1, 0}},
      {"Zrotation Xrotation Yrotation", "0 0 90", {0, 0, -1}},
      {"Xrotation Yrotation Zrotation", "90 90 0", {0, 1, 0}},   // Rx(90) Ry(90) x = Rx(90) (-z) = y
      {"Yrotation Xrotation Zrotation", "90 90 0", {0, 0, -1}},  // Ry(90) Rx(90) x = Ry(90) x = -z
      {"Zrotation Yrotation Xrotation", "90 0 0", {0, 1, 0}},
      {"Zrotation Yrotation Xrotation", "-90 0 180", {0, -1, 0}},
      {"xrotation YROTATION Zrotation", "0 0 180", {-1, 0, 0}},  // channel names are case-insensitive
      {"Zrotation Xrotation Yrotation", "450 0 0", {0, 1, 0}},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(std::string(c.channels) + " / " + c.angles);
    const glm::vec3 p = child_position(c.channels, c.angles);
    EXPECT_NEAR(p.x, c.expected.x, 1e-6f);
    EXPECT_NEAR(p.y, c.expected.y, 1e-6f);
    EXPECT_NEAR(p.z, c.expected.z, 1e-6f);
  }
}

TEST(BvhEdges, PositionChannelsReplaceOffsetComponentsOnAnyJoint) {
  // b has only Yposition (replaces offset y = 7 by the channel), c has its offset; a is rotated.
  const std::string text =
      "HIERARCHY\r\nROOT a\r\n{\r\n OFFSET 100 100 100\r\n CHANNELS 4 Xposition Yposition Zposition Yrotation\r\n"
      " JOINT b\r\n {\r\n  OFFSET 2 7 0\r\n  CHANNELS 2 Yposition Zrotation\r\n"
      "  End Site\r\n  {\r\n   OFFSET 0 1 0\r\n  }\r\n }\r\n}\r\n"
      "MOTION\r\nFrames: 2\r\nFrame Time: 0.5\r\n"
      "1 2 3 0 3 0\r\n\r\n  +1 2 3 90 -3 90 \r\n";
  const t2m::BvhMotion m = t2m::parse_bvh(text, "crlf");
  ASSERT_EQ(m.joints.size(), 3u);
  EXPECT_TRUE(m.joints[2].is_end_site);
  EXPECT_EQ(m.joints[2].name, "b_End");
  EXPECT_EQ(m.channels_per_frame, 6);
  EXPECT_EQ(m.joints[1].first_channel, 4);
  EXPECT_DOUBLE_EQ(m.fps(), 2.0);
  t2m::BvhMotion odd = m;
  odd.frame_time = 0.0333;  // 30.03 fps: 0.1 % off, not a rounded 1/30
  EXPECT_DOUBLE_EQ(odd.fps(), 1.0 / 0.0333);
  t2m::BvhPositionOptions all;
  all.include_end_sites = true;
  const t2m::JointMotion p = t2m::bvh_positions(m, all);
  ASSERT_EQ(p.num_joints, 3);
  // Frame 0: root at (1,2,3) (offset replaced), b at root + (2, 3, 0), end site 1 above b.
  EXPECT_NEAR(glm::length(p.at(0, 0) - glm::vec3(1, 2, 3)), 0.0f, 1e-6f);
  EXPECT_NEAR(glm::length(p.at(0, 1) - glm::vec3(3, 5, 3)), 0.0f, 1e-6f);
  EXPECT_NEAR(glm::length(p.at(0, 2) - glm::vec3(3, 6, 3)), 0.0f, 1e-6f);
  // Frame 1: root yawed 90 degrees: b's (2, -3, 0) becomes (0, -3, -2); b rolled 90 about z: end (-1, 0, 0)
  // then yawed: (0, 0, 1).
  EXPECT_NEAR(glm::length(p.at(1, 1) - glm::vec3(1, -1, 1)), 0.0f, 1e-5f);
  EXPECT_NEAR(glm::length(p.at(1, 2) - glm::vec3(1, -1, 2)), 0.0f, 1e-5f);
  // Without end sites only the two joints, scaled.
  t2m::BvhPositionOptions scaled;
  scaled.scale = 0.01;
  const t2m::JointMotion q = t2m::bvh_positions(m, scaled);
  ASSERT_EQ(q.num_joints, 2);
  EXPECT_NEAR(q.at(0, 1).y, 0.05f, 1e-7f);
  EXPECT_EQ(m.find("b"), 1);
  EXPECT_EQ(m.find("nope"), -1);
  EXPECT_EQ(m.real_joints(), (std::vector<int>{0, 1}));
}

TEST(BvhEdges, HeaderVariantsAndZeroFrames) {
  const std::string text =
      "\xEF\xBB\xBFHIERARCHY\nROOT a{OFFSET 0 0 0 CHANNELS 1 Xrotation}\nROOT second\n{\nOFFSET 1 0 0\n"
      "CHANNELS 1 Yposition\n}\nMOTION\nFrames : 0\nFrame Time : .0083333\n";
  const t2m::BvhMotion m = t2m::parse_bvh(text, "variants");
  ASSERT_EQ(m.joints.size(), 2u);
  EXPECT_EQ(m.joints[1].parent, -1);
  EXPECT_EQ(m.num_frames, 0);
  EXPECT_DOUBLE_EQ(m.fps(), 120.0);  // .0083333 snapped
  EXPECT_EQ(t2m::bvh_positions(m).num_frames, 0);
  EXPECT_EQ(t2m::bvh_positions(m, {20.0, false, 1.0}).num_frames, 0);
}

TEST(BvhEdges, ResampledFrameCounts) {
  struct Case {
    int frames;
    double src, dst;
    int expected;
  };
  const std::vector<Case> cases = {{0, 30, 20, 0},     {1, 30, 20, 1},     {2, 30, 20, 1},  {3, 30, 20, 2},
                                   {195, 30, 20, 130}, {2752, 120, 20, 459}, {4, 20, 20, 4}, {2, 10, 20, 3},
                                   {7, 120, 20, 2},    {6, 120, 20, 1}};
  for (const Case& c : cases)
    EXPECT_EQ(t2m::resampled_frame_count(c.frames, c.src, c.dst), c.expected)
        << c.frames << " frames " << c.src << " -> " << c.dst;
}

TEST(BvhEdges, ResamplingInterpolatesLocalRotationsAndKeepsBoneLengths) {
  // 30 fps: the root yaws 0, 90, 180 degrees and moves 0, 3, 6 in x; the child is 1 away in x.
  const std::string text =
      "HIERARCHY\nROOT a\n{\n OFFSET 0 0 0\n CHANNELS 4 Xposition Yposition Zposition Yrotation\n"
      " JOINT b\n {\n  OFFSET 1 0 0\n  CHANNELS 0\n }\n}\nMOTION\nFrames: 3\nFrame Time: 0.0333333333333\n"
      "0 0 0 0\n3 0 0 90\n6 0 0 180\n";
  const t2m::BvhMotion m = t2m::parse_bvh(text, "spin");
  const t2m::JointMotion p = t2m::bvh_positions(m, {20.0, false, 1.0});
  ASSERT_EQ(p.num_frames, 2);
  EXPECT_FLOAT_EQ(p.fps, 20.0f);
  // Output frame 1 is source time 1.5: root x 4.5, yaw 135 degrees (slerp), child still 1 away.
  EXPECT_NEAR(p.at(1, 0).x, 4.5f, 1e-4f);
  const glm::vec3 d = p.at(1, 1) - p.at(1, 0);
  EXPECT_NEAR(glm::length(d), 1.0f, 1e-5f);
  EXPECT_NEAR(d.x, std::cos(glm::radians(135.0f)), 1e-4f);
  EXPECT_NEAR(d.z, -std::sin(glm::radians(135.0f)), 1e-4f);
  // Same rate: unchanged.
  const t2m::JointMotion same = t2m::bvh_positions(m, {m.fps(), false, 1.0});
  const t2m::JointMotion native = t2m::bvh_positions(m);
  ASSERT_EQ(same.num_frames, 3);
  for (std::size_t i = 0; i < same.positions.size(); ++i)
    EXPECT_NEAR(glm::length(same.positions[i] - native.positions[i]), 0.0f, 1e-5f);
}

// ---------------------------------------------------------------------------------------------
// Real clips

TEST_F(BvhTest, BandaiNamcoClipPlainAndGzipParseAlike) {
  T2M_REQUIRE_SHARED(kBandaiWalk);
  const t2m::BvhMotion m = t2m::read_bvh(t2m::test::shared_path(kBandaiWalk));
  EXPECT_EQ(m.joints.size(), 27u);  // 22 joints + 5 end sites
  EXPECT_EQ(m.real_joints().size(), 22u);
  EXPECT_EQ(m.joints[0].name, "joint_Root");
  EXPECT_EQ(m.joints[m.find("Toes_R")].parent, m.find("Foot_R"));
  EXPECT_EQ(m.num_frames, 195);
  EXPECT_EQ(m.channels_per_frame, 132);
  EXPECT_NEAR(m.frame_time, 0.0333333, 1e-9);
  const t2m::BvhJoint& hips = m.joints[m.find("Hips")];
  EXPECT_EQ(hips.channels.size(), 6u);
  EXPECT_EQ(hips.channels[3], t2m::BvhChannel::Zrotation);
  EXPECT_DOUBLE_EQ(hips.offset.y, 93.9241);
  // Frame 0 of the file: "... -1.71443 90.2704 -407.123 86.4939 1.64287 -1.13337 15.7357 ..."
  EXPECT_DOUBLE_EQ(m.frame(0)[hips.first_channel + 1], 90.2704);
  EXPECT_DOUBLE_EQ(m.frame(0)[hips.first_channel + 3], 86.4939);
  EXPECT_DOUBLE_EQ(m.frame(0)[12], 15.7357);

  // Decompress to a plain file and read that: identical.
  std::string text;
  {
    gzFile g = gzopen(t2m::test::shared_path(kBandaiWalk).c_str(), "rb");
    char buf[65536];
    int n;
    while ((n = gzread(g, buf, sizeof buf)) > 0) text.append(buf, static_cast<std::size_t>(n));
    gzclose(g);
  }
  const t2m::BvhMotion plain = t2m::read_bvh(file("walk.bvh", text));
  EXPECT_EQ(plain.values, m.values);
  ASSERT_EQ(plain.joints.size(), m.joints.size());
  for (std::size_t j = 0; j < m.joints.size(); ++j) EXPECT_EQ(plain.joints[j].offset, m.joints[j].offset);

  // FK: Y up, cm, feet on the floor, the head well above the hips.
  const t2m::JointMotion p = t2m::bvh_positions(m);
  EXPECT_EQ(p.num_joints, 22);
  const int head = 5, hips_i = 1, toe_r = 21;
  ASSERT_EQ(m.joints[static_cast<std::size_t>(m.real_joints()[head])].name, "Head");
  ASSERT_EQ(m.joints[static_cast<std::size_t>(m.real_joints()[toe_r])].name, "Toes_R");
  EXPECT_NEAR(p.at(0, hips_i).y, 90.2704f, 1e-3f);
  EXPECT_GT(p.at(0, head).y, 130.0f);
  EXPECT_LT(p.at(0, toe_r).y, 15.0f);
  // Resampled to 20 fps: every other output frame is an exact source frame (30 -> 20: t = 1.5 i).
  const t2m::JointMotion r = t2m::bvh_positions(m, {20.0, false, 1.0});
  ASSERT_EQ(r.num_frames, 130);
  for (int i = 0; i < r.num_frames; i += 2)
    for (int j = 0; j < 22; ++j) ASSERT_NEAR(glm::length(r.at(i, j) - p.at(i * 3 / 2, j)), 0.0f, 1e-4f);
}

TEST(BvhReal, CmuCgspeedClips) {
  REQUIRE_CMU("01_01.bvh");
  for (const char* name : {"01_01.bvh", "01_03.bvh"}) {
    SCOPED_TRACE(name);
    const t2m::BvhMotion m = t2m::read_bvh(cmu_dir() / name);
    EXPECT_EQ(m.real_joints().size(), 31u);
    EXPECT_EQ(m.channels_per_frame, 6 + 30 * 3);
    EXPECT_NEAR(m.fps(), 120.0, 0.01);
    EXPECT_EQ(m.joints[0].channels[3], t2m::BvhChannel::Zrotation);
    EXPECT_EQ(m.joints[0].channels[4], t2m::BvhChannel::Yrotation);
    const t2m::JointMotion p = t2m::bvh_positions(m, {20.0, false, 1.0});
    EXPECT_EQ(p.num_frames, t2m::resampled_frame_count(m.num_frames, 120.0, 20.0));
    // 120 -> 20 is a plain stride of 6 source frames.
    const t2m::JointMotion full = t2m::bvh_positions(m);
    for (int i = 0; i < p.num_frames; i += 7)
      for (int j = 0; j < p.num_joints; ++j) ASSERT_NEAR(glm::length(p.at(i, j) - full.at(6 * i, j)), 0.0f, 1e-4f);
  }
  const t2m::BvhMotion m = t2m::read_bvh(cmu_dir() / "01_01.bvh");
  EXPECT_EQ(m.num_frames, 2752);
}

}  // namespace
