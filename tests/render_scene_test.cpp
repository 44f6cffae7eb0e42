// render/ without GL: camera math, the scene's draw lists, foot contacts, key-frame choice and the
// layouts of figures and grids. Invalid input first, then the edges, then sample 012314.
#include <algorithm>
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "render/animation.h"
#include "render/camera.h"
#include "render/contacts.h"
#include "render/figure.h"
#include "render/inputs.h"
#include "render/scene.h"
#include "render/text.h"
#include "shared_data.h"
#include "skeleton/error.h"
#include "skeleton/npy.h"

using namespace t2m;
using namespace t2m::render;

namespace {

JointMotion standing(int frames) {
  const SkeletonDef& s = t2m_skeleton();
  JointMotion m(frames, s.num_joints);
  for (int f = 0; f < frames; ++f)
    for (int j = 0; j < s.num_joints; ++j) {
      glm::vec3 p(0.0f, 0.95f, 0.0f);
      for (int k = j; k > 0; k = s.parents[k]) p += s.target_offsets[k];
      m.at(f, j) = p;
    }
  return m;
}

MotionTrack track_of(const JointMotion& m) {
  MotionTrack t;
  t.motion = &m;
  t.skeleton = &t2m_skeleton();
  t.label = "m";
  return t;
}

}  // namespace

TEST(RenderScene, InvalidTracksAreErrors) {
  MotionTrack none;
  none.label = "x.npy";
  EXPECT_THROW(validate_track(none), Error);
  JointMotion empty(0, 22);
  MotionTrack t = track_of(empty);
  try {
    validate_track(t);
    FAIL() << "no error for a motion without frames";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no frames"), std::string::npos) << e.what();
  }
  JointMotion wrong(5, 21);
  EXPECT_THROW(validate_track(track_of(wrong)), Error);
  JointMotion nan = standing(3);
  nan.at(1, 4).y = NAN;
  EXPECT_THROW(validate_track(track_of(nan)), Error);
  JointMotion ok = standing(3);
  MotionTrack bad_contacts = track_of(ok);
  bad_contacts.contacts.resize(2);
  EXPECT_THROW(validate_track(bad_contacts), Error);
  EXPECT_NO_THROW(validate_track(track_of(ok)));
}

TEST(RenderScene, InvalidNamesAreErrors) {
  EXPECT_THROW(view_preset_from_name("diagonal"), Error);
  EXPECT_THROW(figure_mode_from_name("mosaic"), Error);
  EXPECT_THROW(arrangement_from_name("stack"), Error);
  EXPECT_EQ(view_preset_from_name("side"), ViewPreset::Side);
  EXPECT_EQ(figure_mode_from_name("strip"), FigureMode::Strip);
  EXPECT_EQ(arrangement_from_name("overlay"), Arrangement::Overlay);
}

TEST(RenderCamera, FrameIsOrthonormalAndPresetsLookWhereTheySay) {
  Camera cam;
  for (ViewPreset p : {ViewPreset::Front, ViewPreset::Side, ViewPreset::Top, ViewPreset::ThreeQuarter}) {
    cam.set_preset(p);
    EXPECT_NEAR(glm::length(cam.forward()), 1.0f, 1e-5f);
    EXPECT_NEAR(glm::dot(cam.forward(), cam.right()), 0.0f, 1e-5f);
    EXPECT_NEAR(glm::dot(cam.up(), cam.right()), 0.0f, 1e-5f);
    EXPECT_GT(cam.up().y, 0.0f);
  }
  cam.set_preset(ViewPreset::Front);  // in front of a body facing +z, looking back along -z
  EXPECT_LT(cam.forward().z, -0.9f);
  EXPECT_GT(cam.eye().z, cam.target.z);
  cam.set_preset(ViewPreset::Side);
  EXPECT_LT(cam.forward().x, -0.9f);
  cam.set_preset(ViewPreset::Top);
  EXPECT_LT(cam.forward().y, -0.95f);
}

TEST(RenderCamera, OrbitPanZoomAndFollow) {
  Camera cam;
  cam.orbit(0.0f, 10.0f);  // pitch clamps short of the pole
  EXPECT_LT(cam.pitch, 1.56f);
  cam.orbit(0.0f, -20.0f);
  EXPECT_GT(cam.pitch, -1.56f);
  cam.orbit(7.0f, 0.0f);  // yaw wraps
  EXPECT_LE(std::abs(cam.yaw), static_cast<float>(M_PI) + 1e-5f);
  cam.distance = 4.0f;
  cam.zoom(0.5f);
  EXPECT_FLOAT_EQ(cam.distance, 2.0f);
  cam.zoom(1e-6f);
  EXPECT_GE(cam.distance, 0.1f);
  cam.zoom(1e9f);
  EXPECT_LE(cam.distance, 80.0f);
  cam.zoom(-1.0f);  // ignored
  EXPECT_LE(cam.distance, 80.0f);
  Camera p;
  const glm::vec3 before = p.target;
  p.pan(0.1f, 0.0f);
  EXPECT_NEAR(glm::dot(p.target - before, p.right()), 0.1f * p.distance, 1e-5f);
  p.follow({3.0f, 10.0f, -2.0f});
  EXPECT_FLOAT_EQ(p.target.x, 3.0f);
  EXPECT_FLOAT_EQ(p.target.z, -2.0f);
  EXPECT_FLOAT_EQ(p.target.y, before.y);  // height kept
  p.follow({5.0f, 0.0f, -2.0f}, 0.5f);
  EXPECT_FLOAT_EQ(p.target.x, 4.0f);
}

TEST(RenderCamera, FramedPointsProjectInsideTheViewport) {
  const JointMotion m = standing(1);
  const auto pts = track_points(track_of(m), 0, 0);
  for (ViewPreset preset : {ViewPreset::Front, ViewPreset::Side, ViewPreset::Top, ViewPreset::ThreeQuarter})
    for (glm::ivec2 size : {glm::ivec2(100, 100), glm::ivec2(300, 100), glm::ivec2(100, 300)}) {
      Camera cam;
      cam.set_preset(preset);
      cam.frame_points(pts, static_cast<float>(size.x) / size.y, 0.1f);
      float lo_x = 1e9f, hi_x = -1e9f, lo_y = 1e9f, hi_y = -1e9f;
      for (const auto& p : pts) {
        glm::vec2 px;
        ASSERT_TRUE(project_to_pixel(cam, p, size.x, size.y, px));
        lo_x = std::min(lo_x, px.x);
        hi_x = std::max(hi_x, px.x);
        lo_y = std::min(lo_y, px.y);
        hi_y = std::max(hi_y, px.y);
      }
      SCOPED_TRACE("preset " + std::to_string(static_cast<int>(preset)) + " size " + std::to_string(size.x) + "x" + std::to_string(size.y));
      EXPECT_GE(lo_x, -0.5f);
      EXPECT_LE(hi_x, size.x + 0.5f);
      EXPECT_GE(lo_y, -0.5f);
      EXPECT_LE(hi_y, size.y + 0.5f);
      // Tight: the points fill most of the limiting axis, and are centred.
      EXPECT_GT(std::max((hi_x - lo_x) / size.x, (hi_y - lo_y) / size.y), 0.75f);
      EXPECT_NEAR((lo_x + hi_x) / 2, size.x / 2.0f, size.x * 0.05f);
      EXPECT_NEAR((lo_y + hi_y) / 2, size.y / 2.0f, size.y * 0.05f);
    }
}

TEST(RenderScene, PoseHasABoneAndASpherePerJointColouredByChain) {
  const JointMotion m = standing(1);
  SceneDraw scene;
  add_pose(scene, t2m_skeleton(), m.frame(0), PoseStyle{});
  EXPECT_EQ(scene.capsules.size(), 21u + 22u);
  EXPECT_TRUE(scene.ghosts.empty());
  // Left (1, 4, 7, 10, 13, 16, 18, 20) cool, right (2, 5, ...) warm, spine dark.
  const auto& s = t2m_skeleton();
  for (int j : {1, 4, 7, 10, 16, 18, 20}) EXPECT_GT(joint_color(s, j).b, joint_color(s, j).r) << j;
  for (int j : {2, 5, 8, 11, 17, 19, 21}) EXPECT_GT(joint_color(s, j).r, joint_color(s, j).b) << j;
  for (int j : {0, 3, 6, 9, 12, 15}) EXPECT_LT(joint_color(s, j).r, 0.35f) << j;
  EXPECT_NE(joint_color(s, 1), joint_color(s, 16));  // legs and arms of one side are told apart too
  PoseStyle ghost;
  ghost.alpha = 0.3f;
  add_pose(scene, s, m.frame(0), ghost);
  EXPECT_EQ(scene.ghosts.size(), 43u);
}

// Bones thinner than the joint spheres hide their ends inside them, so the renderer may draw them as
// open cylinders; a bone as thick as the joints (or thicker) keeps its rounded caps.
TEST(RenderScene, BonesOpenTheirEndsOnlyWhenTheJointSpheresCoverThem) {
  const JointMotion m = standing(1);
  const auto& s = t2m_skeleton();
  struct Case {
    float bone, joint, head;
    float open;
  };
  for (const Case& c : {Case{0.026f, 0.034f, 0.075f, 1.0f},    // the default style
                        Case{0.027f, 0.034f, 0.075f, 1.0f},    // 0.794 of the joint: still covered
                        Case{0.028f, 0.034f, 0.075f, 0.0f},    // 0.82: the caps would show
                        Case{0.05f, 0.034f, 0.075f, 0.0f},     // thicker than the joints
                        Case{0.026f, 0.034f, 0.02f, 0.0f}}) {  // a small head would show the neck's end: all capped
    PoseStyle style;
    style.bone_radius = c.bone;
    style.joint_radius = c.joint;
    style.head_radius = c.head;
    SceneDraw scene;
    add_pose(scene, s, m.frame(0), style);
    for (const Capsule& cap : scene.capsules) {
      if (cap.a == cap.b) {
        EXPECT_EQ(cap.open_ends, 0.0f) << "a sphere has no ends";
      } else {
        EXPECT_EQ(cap.open_ends, c.open) << "bone radius " << c.bone << ", joints " << c.joint << ", head " << c.head;
      }
    }
  }
}

TEST(RenderScene, PoseAtInterpolatesAndClamps) {
  JointMotion m = standing(3);
  for (int j = 0; j < 22; ++j) m.at(2, j).x += 1.0f;
  EXPECT_FLOAT_EQ(pose_at(m, 1.5f)[0].x, 0.5f);
  EXPECT_FLOAT_EQ(pose_at(m, -4.0f)[0].x, 0.0f);
  EXPECT_FLOAT_EQ(pose_at(m, 99.0f)[0].x, 1.0f);
}

TEST(RenderScene, TrackFrameAddsShadowTrajectoryContactsAndGhosts) {
  JointMotion m = standing(40);
  for (int f = 0; f < 40; ++f)
    for (int j = 0; j < 22; ++j) m.at(f, j).z += 0.02f * f;  // gliding forward: no contacts
  MotionTrack t = track_of(m);
  ensure_contacts(t);
  ASSERT_EQ(t.contacts.size(), 40u);
  SceneOptions o;
  o.onion_count = 2;
  o.onion_step = 5;
  SceneDraw scene;
  add_track_frame(scene, t, 20.0f, o);
  EXPECT_EQ(scene.capsules.size(), 43u);
  EXPECT_EQ(scene.ghosts.size(), 4u * 43u);
  EXPECT_FALSE(scene.ribbons.empty());
  EXPECT_EQ(scene.ribbons.size() % 3, 0u);
  for (const auto& v : scene.ribbons) EXPECT_NEAR(v.position.y, 0.0f, 0.01f);
  // 0.02 m/frame: squared 4e-4 < 0.002, so all feet count as in contact: 4 markers besides shadows.
  const auto markers = std::count_if(scene.discs.begin(), scene.discs.end(), [](const Disc& d) { return d.inner > 0; });
  EXPECT_EQ(markers, 4);
  // Faster than the threshold: no markers.
  for (int f = 0; f < 40; ++f)
    for (int j = 0; j < 22; ++j) m.at(f, j).z += 0.05f * f;
  MotionTrack fast = track_of(m);
  ensure_contacts(fast);
  SceneDraw s2;
  add_track_frame(s2, fast, 20.0f, o);
  EXPECT_EQ(std::count_if(s2.discs.begin(), s2.discs.end(), [](const Disc& d) { return d.inner > 0; }), 0);
}

TEST(RenderContacts, EdgesOfComputedContacts) {
  EXPECT_TRUE(compute_foot_contacts(JointMotion(0, 22), t2m_skeleton()).empty());
  const auto one = compute_foot_contacts(standing(1), t2m_skeleton());
  ASSERT_EQ(one.size(), 1u);
  EXPECT_EQ(one[0], (FootContacts{false, false, false, false}));
  EXPECT_THROW(compute_foot_contacts(JointMotion(3, 21), t2m_skeleton()), Error);
  FeatureMotion wrong(3, 251);
  EXPECT_THROW(contacts_from_features(wrong, t2m_skeleton()), Error);
}

TEST(RenderContacts, ComputedContactsMatchTheFeaturesOf012314) {
  const std::string joints = "data/humanml3d/new_joints/012314.npy";
  const std::string feats = "data/humanml3d/new_joint_vecs/012314.npy";
  T2M_REQUIRE_SHARED(joints);
  T2M_REQUIRE_SHARED(feats);
  const JointMotion m = read_joints_npy(test::shared_path(joints));
  const FeatureMotion f = read_features_npy(test::shared_path(feats));
  const auto computed = compute_foot_contacts(m, t2m_skeleton());
  const auto stored = contacts_from_features(f, t2m_skeleton());
  ASSERT_EQ(computed.size(), stored.size());
  // new_joints has F-1 frames, so its last frame has no successor: compare the 169 with velocities.
  int same = 0;
  for (std::size_t t = 0; t + 1 < computed.size(); ++t)
    for (int i = 0; i < 4; ++i) same += computed[t][i] == stored[t][i];
  EXPECT_EQ(same, 4 * 169) << "contacts recomputed from joints (threshold 0.002) differ from the features";
}

TEST(RenderFigure, KeyframeIndices) {
  EXPECT_TRUE(keyframe_indices(0, 8).empty());
  EXPECT_TRUE(keyframe_indices(10, 0).empty());
  EXPECT_EQ(keyframe_indices(10, 1), std::vector<int>{0});
  EXPECT_EQ(keyframe_indices(3, 8), (std::vector<int>{0, 1, 2}));  // capped at F
  EXPECT_EQ(keyframe_indices(170, 2), (std::vector<int>{0, 169}));
  EXPECT_EQ(keyframe_indices(9, 5), (std::vector<int>{0, 2, 4, 6, 8}));
  const auto k = keyframe_indices(170, 8);
  ASSERT_EQ(k.size(), 8u);
  EXPECT_EQ(k.front(), 0);
  EXPECT_EQ(k.back(), 169);
  EXPECT_TRUE(std::is_sorted(k.begin(), k.end()));
}

// A timeline's segment starts become key frames of their row, in place of the nearest ones.
TEST(RenderFigure, MarkedFramesTakeTheNearestKeyFrames) {
  const JointMotion m = standing(170);
  FigureRow row{track_of(m), "timeline", {}};
  EXPECT_EQ(row_keyframes(row, 8), keyframe_indices(170, 8));
  const struct {
    std::vector<int> marks;
    int keyframes;
    std::vector<int> want;
  } cases[] = {
      {{60}, 8, {0, 24, 60, 72, 97, 121, 145, 169}},     // 48 -> 60
      {{0, 80}, 8, {0, 24, 48, 80, 97, 121, 145, 169}},  // 0 is a key frame already; 72 -> 80
      {{60, 70}, 8, {0, 24, 60, 70, 97, 121, 145, 169}}, // two marks near each other take two frames
      {{-5, 170, 300}, 4, {0, 56, 113, 169}},            // outside the motion: ignored
      {{10, 20, 30}, 2, {10, 20, 30}},                   // more marks than key frames: every mark
      {{10, 10}, 3, {10, 85, 169}},                      // repeats count once
  };
  for (const auto& c : cases) {
    row.marks.clear();
    for (int f : c.marks) row.marks.push_back({f, "segment"});
    EXPECT_EQ(row_keyframes(row, c.keyframes), c.want) << c.marks.front() << " " << c.keyframes;
  }
}

TEST(RenderFigure, InvalidFiguresAreErrors) {
  const JointMotion m = standing(5);
  FigureOptions o;
  EXPECT_THROW(validate_figure({}, o), Error);
  std::vector<FigureRow> rows = {{track_of(m), "c"}};
  o.keyframes = 0;
  EXPECT_THROW(validate_figure(rows, o), Error);
  o.keyframes = 4;
  o.panel = {0, 0};
  EXPECT_THROW(validate_figure(rows, o), Error);
  o.panel = {100, 100};
  EXPECT_NO_THROW(validate_figure(rows, o));
}

TEST(RenderFigure, GridLayoutHasRowsOfKPanelsUnderCaptions) {
  const Font font = Font::load_default();
  const JointMotion a = standing(50), b = standing(3);
  FigureOptions o;
  o.keyframes = 6;
  o.panel = {100, 120};
  const std::vector<FigureRow> rows = {{track_of(a), "a person walks forward and then turns around to sit down on a "
                                                    "chair, very slowly and carefully, as if it were fragile"},
                                       {track_of(b), ""}};
  const FigureLayout L = layout_figure(rows, o, font);
  ASSERT_EQ(L.panels.size(), 2u);
  EXPECT_EQ(L.panels[0].size(), 6u);
  EXPECT_EQ(L.panels[1].size(), 3u);  // a 3-frame motion has 3 key frames
  EXPECT_GE(L.caption_lines[0].size(), 2u);  // wrapped
  EXPECT_TRUE(L.caption_lines[1].empty());
  for (const auto& row : L.panels)
    for (std::size_t c = 0; c < row.size(); ++c) {
      EXPECT_EQ(row[c].w, 100);
      EXPECT_GE(row[c].x, 0);
      EXPECT_LE(row[c].x + row[c].w, L.size.x);
      EXPECT_LE(row[c].y + row[c].h, L.size.y);
      if (c > 0) {
        EXPECT_GE(row[c].x, row[c - 1].x + row[c - 1].w);  // no overlap
      }
    }
  EXPECT_GT(L.panels[0][0].y, L.captions[0].y);            // caption above its row
  EXPECT_GT(L.panels[1][0].y, L.panels[0][0].y + 120);     // rows stacked
  o.width = 800;  // a fixed width scales the panels to fit
  const FigureLayout W = layout_figure(rows, o, font);
  EXPECT_LE(W.size.x, 800);
  EXPECT_GT(W.size.x, 780);
}

TEST(RenderAnimation, GridCellsTileTheImage) {
  EXPECT_TRUE(grid_cells(0, {100, 100}).empty());
  for (int n = 1; n <= 8; ++n) {
    const auto cells = grid_cells(n, {640, 480});
    ASSERT_EQ(static_cast<int>(cells.size()), n);
    long area = 0;
    for (const auto& c : cells) {
      EXPECT_GT(c.w, 0);
      EXPECT_GT(c.h, 0);
      EXPECT_LE(c.x + c.w, 640);
      EXPECT_LE(c.y + c.h, 480);
      area += static_cast<long>(c.w) * c.h;
    }
    if (n == 1 || n == 4) {
      EXPECT_EQ(area, 640L * 480L);
    }
  }
  const auto four = grid_cells(4, {640, 480});
  EXPECT_EQ(four[1].x, 320);
  EXPECT_EQ(four[2].y, 240);
}
