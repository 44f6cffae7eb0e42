// Which way a motion goes and which hand it uses, measured on the joints themselves, so that the
// direction words of a caption match the motion (Bandai-Namco's labels are checked, not trusted,
// and the mirror gets the opposite words because its motion measures the opposite way).
#pragma once

#include <string>

#include "skeleton/motion.h"

namespace t2m::dataset {

// Measured on 22 SMPL joints (Y up, metres). Axes are the body's facing at frame 0 (from hips and
// shoulders, as process_file's across vector): forward and the body's left.
struct MotionDirections {
  float forward_m = 0;          // root displacement along the frame-0 facing
  float left_m = 0;             // root displacement towards the frame-0 left (negative: right)
  float turn_deg = 0;           // accumulated change of facing, positive = turned to the left
  float left_hand_rise_m = 0;   // range of the left wrist's height above the pelvis
  float right_hand_rise_m = 0;  // same for the right wrist
};

// Throws t2m::Error unless the motion has 22 joints and at least one frame.
MotionDirections probe_directions(const JointMotion& joints);

struct DirectionThresholds {
  float min_drift_m = 0.15f;      // walk-left/right: sideways travel that counts as "to the left"
  float min_turn_deg = 30.0f;     // walk-turn-*: a turn smaller than this is a straight walk
  float min_hand_rise_m = 0.15f;  // a hand that rises less than this is not "raised"/"waving"
  float dominance = 1.5f;         // one hand rises this many times more than the other: one-handed
};

// The content label that describes what the motion does: the label itself when it has no
// direction or the motion agrees, else the corrected one ("walk-turn-left" with no turn ->
// "walk", "wave-left-hand" raising the right wrist -> "wave-right-hand").
std::string content_from_motion(const std::string& label, const MotionDirections& d,
                                const DirectionThresholds& t = {});

}  // namespace t2m::dataset
