// What a frame of the viewer shows, as plain draw lists built on the CPU (no GL here, so the scene is
// unit-testable): skeletons as capsules and spheres coloured by kinematic chain, a blob shadow under
// each body, the root trajectory and the foot contacts on the floor, onion-skin ghosts.
// render/renderer.h turns a SceneDraw into pixels.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include "render/contacts.h"
#include "skeleton/motion.h"
#include "skeleton/skeleton_def.h"

namespace t2m::render {

// A capsule from a to b; a sphere when a == b. Layout matches the renderer's instance attributes.
struct Capsule {
  glm::vec3 a{0.0f};
  float radius = 0.0f;
  glm::vec3 b{0.0f};
  // 1: both ends lie inside larger joint spheres, so the renderer may draw an open cylinder (a fraction
  // of a capsule's triangles); 0: draw the rounded caps.
  float open_ends = 0.0f;
  glm::vec4 color{1.0f};
};

// A disc lying on the floor: soft shadows (softness 1) and contact markers (hard edge, or a ring).
struct Disc {
  glm::vec3 center{0.0f};
  float radius = 0.0f;
  glm::vec4 color{0.0f, 0.0f, 0.0f, 1.0f};
  float softness = 0.0f;  // 0: hard edge; 1: fades from the centre to the rim
  float inner = 0.0f;     // > 0: a ring with this inner radius (fraction of the radius)
  float pad[2] = {0.0f, 0.0f};
};

struct RibbonVertex {
  glm::vec3 position{0.0f};
  glm::vec4 color{0.0f};
};

struct FloorStyle {
  bool visible = true;
  glm::vec3 center{0.0f};     // the floor's middle (y is the floor height)
  float extent = 12.0f;       // half side of the floor square, metres; fades out towards it
  float tile = 0.5f;          // checker tile, metres
  float line_every = 1.0f;    // grid line spacing, metres
  float vignette = 0.0f;      // > 0: fade into the background near the viewport border (fraction)
  glm::vec3 light{0.925f, 0.925f, 0.915f};
  glm::vec3 dark{0.865f, 0.865f, 0.855f};
  glm::vec3 line{0.74f, 0.74f, 0.73f};
};

struct SceneDraw {
  std::vector<Capsule> capsules;        // opaque bodies
  std::vector<Capsule> ghosts;          // translucent onion-skin bodies, drawn after the opaque ones
  std::vector<Disc> discs;              // on the floor: shadows first, then markers
  std::vector<RibbonVertex> ribbons;    // triangles on the floor (trajectories)
  FloorStyle floor;
  glm::vec4 background{0.972f, 0.972f, 0.968f, 1.0f};
  void clear();
};

// Chain colours in the official order (right leg, left leg, spine, right arm, left arm): the official
// plots use red, blue, black, red, blue; here the right side is warm, the left cool, the spine dark.
const std::array<glm::vec4, 5>& chain_palette();
glm::vec4 joint_color(const SkeletonDef& skeleton, int joint);

struct PoseStyle {
  float bone_radius = 0.026f;   // metres
  float joint_radius = 0.034f;
  float head_radius = 0.075f;
  float lighten = 0.0f;         // 0..1, mix towards white (early key frames, ghosts)
  float darken = 0.0f;          // 0..1, towards black (late key frames)
  float alpha = 1.0f;           // < 1 goes to the translucent list
  glm::vec3 offset{0.0f};       // added to every joint (layouts, strip spreading)
};

// Adds one pose (skeleton.num_joints positions).
void add_pose(SceneDraw& scene, const SkeletonDef& skeleton, const glm::vec3* joints, const PoseStyle& style);

// A soft shadow under the body, sized by its horizontal spread and fading with its height, plus a
// small darker one under each foot while it is near the floor.
void add_blob_shadow(SceneDraw& scene, const SkeletonDef& skeleton, const glm::vec3* joints, glm::vec3 offset,
                     float floor_y);

// A flat ribbon along `points` (projected to the floor), `width` metres wide, colour fading from
// `start` to `end` along its length.
void add_floor_path(SceneDraw& scene, const std::vector<glm::vec3>& points, float width, glm::vec4 start,
                    glm::vec4 end, float floor_y);

// One motion placed in the scene.
struct MotionTrack {
  const JointMotion* motion = nullptr;
  const SkeletonDef* skeleton = nullptr;
  std::vector<FootContacts> contacts;  // per frame; empty: computed from velocities on first use
  glm::vec3 offset{0.0f};              // placement (grid layouts put each track at its own spot)
  std::string label;
};

struct SceneOptions {
  bool shadow = true;
  bool trajectory = true;
  bool contacts = true;
  int onion_count = 0;   // ghosts on each side of the current frame (0: off)
  int onion_step = 5;    // frames between ghosts
  float floor_y = 0.0f;
  PoseStyle pose;
};

// The pose at a fractional frame (linear between frames, clamped to the motion).
std::vector<glm::vec3> pose_at(const JointMotion& motion, float frame);

// Fills in track.contacts from the joint velocities when they are missing.
void ensure_contacts(MotionTrack& track);

// Adds everything for `track` at `frame`: shadow, trajectory up to the frame (the rest faint),
// contact markers, onion ghosts and the pose.
void add_track_frame(SceneDraw& scene, const MotionTrack& track, float frame, const SceneOptions& options);

// Every joint of frames [first, last] with the track's offset: what a camera must frame.
std::vector<glm::vec3> track_points(const MotionTrack& track, int first, int last, int stride = 1);

// Checks that the track can be drawn (non-null, >= 1 frame, joint count matching the skeleton,
// finite positions); throws t2m::Error naming the label.
void validate_track(const MotionTrack& track);

}  // namespace t2m::render
