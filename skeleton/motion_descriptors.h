// What a motion does, measured on its 22 SMPL joints (Y up, metres): how fast and where the pelvis
// travels, how much the body turns, what each hand does, how often both feet leave the ground; and
// a small rule-based classifier of the coarse actions the bundled model is trained on (walk, run,
// turns, waving and raising hands, walking backwards / sideways). It is the automatic check that a
// generated motion matches its sentence ("a person waves with the right hand" -> wave-right), so
// it is deliberately simple and every threshold is a named field with the reason beside it.
//
// Directions follow process_file: the body's facing is cross(+Y, across) with across =
// (r_hip - l_hip) + (r_shoulder - l_shoulder); "left" is the body's own left, and turning left is
// counter-clockwise seen from above (a positive rotation about +Y).
#pragma once

#include <string>

#include "skeleton/motion.h"

namespace t2m {

struct WristDescriptors {
  float above_head_fraction = 0;      // frames with the wrist higher than the head joint
  float above_shoulder_fraction = 0;  // frames with the wrist higher than its own shoulder
  float height_range_m = 0;           // range of the wrist's height above the pelvis over the clip
  int lateral_swings = 0;  // side-to-side reversals (body's left axis, relative to the shoulder) while lifted
  float raised_fraction = 0;  // frames with the wrist at least at shoulder height - raised_margin_m
  bool raised = false;     // raised_fraction long enough (DescriptorSettings::min_raised_*)
  bool waving = false;     // raised and swinging side to side (DescriptorSettings::min_wave_swings)
};

struct MotionDescriptors {
  int frames = 0;
  float fps = 0;
  float duration_s = 0;
  float mean_speed_mps = 0;  // pelvis ground (XZ) path length / duration
  float max_speed_mps = 0;   // highest ground speed over a 0.25 s window
  float path_length_m = 0;   // ground path of the (lightly smoothed) pelvis
  float forward_m = 0;       // net ground displacement along the initial facing
  float left_m = 0;          // net ground displacement towards the initial left (negative: right)
  float turn_deg = 0;        // signed change of facing, + = turned left (counter-clockwise from above)
  WristDescriptors left_wrist, right_wrist;
  float airborne_fraction = 0;  // frames with both feet off the ground (a flight phase: running)
  float cadence_spm = 0;  // steps per minute (the leading foot along the travel changing), 0 standing or gliding
};

// How the descriptors are measured. Defaults suit mocap and generated motions at 10-60 fps.
struct DescriptorSettings {
  // Averaging window (seconds) at the start and end of the clip for the facing, so that the
  // shoulder and hip sway of one step (about +-10 degrees) does not read as a turn.
  float facing_window_s = 0.25f;
  // Window (seconds) of the pelvis smoothing for speed and path length: generated motions jitter
  // by a few millimetres per frame, which would otherwise add up to metres of "path".
  float speed_window_s = 0.25f;
  // A wrist swing counts when the wrist comes back by this much along the body's left axis
  // (a wave sweeps 10-30 cm; hand tremor and the slow drift of a held pose stay below 5 cm).
  float swing_amplitude_m = 0.05f;
  // A foot is off the ground when its ankle and its toe are both this much above their lowest
  // heights in the clip (flat-foot stance keeps one of them within 2-3 cm of it).
  float foot_clearance_m = 0.05f;
  // The leading foot changes when the ankles' order along the travel flips by this much
  // (a walking step is 0.5-0.8 m; shuffling in place stays below 0.15 m).
  float step_hysteresis_m = 0.15f;
  // A hand is "raised" when the wrist is at most this far below its shoulder joint (Bandai-Namco's
  // feminine raises stop 0-2 cm under it; a hanging arm is 40-50 cm under, a swinging one 30+)...
  float raised_margin_m = 0.10f;
  // ...for this fraction of the clip or this many seconds, whichever is less (a raise held for 1 s
  // in a 6 s clip still counts).
  float min_raised_fraction = 0.25f;
  float min_raised_s = 1.0f;
  // A raised hand is "waving" with at least this many side-to-side reversals (one back-and-forth
  // is two; raising and lowering a hand gives at most one or two from the arm's arc).
  int min_wave_swings = 3;
};

// Job in the ozz-animation style: fill the fields, then run(). validate() throws t2m::Error naming
// `source` and the field: null joints, not 22 joints, fewer than 2 frames, fps not finite and
// positive, a positions array of the wrong size, or a non-finite position.
struct MotionDescriptorsJob {
  const JointMotion* joints = nullptr;
  DescriptorSettings settings;
  std::string source;  // file name for error messages (optional)

  void validate() const;
  MotionDescriptors run() const;
};

// The coarse actions of the training set, as the check compares them with a sentence.
enum class ActionLabel {
  Stand,      // stand / other: no travel, no raised hand (also kicks, bows, punches)
  Walk,
  Run,
  TurnLeft,   // walking with a turn to the left (or turning on the spot)
  TurnRight,
  WalkBack,
  WalkLeft,   // walking sideways to the left
  WalkRight,
  WaveRight,
  WaveLeft,
  WaveBoth,
  RaiseRight,
  RaiseLeft,
  RaiseBoth,
};

// "stand", "walk", "run", "turn-left", "turn-right", "walk-back", "walk-left", "walk-right",
// "wave-right", "wave-left", "wave-both", "raise-right", "raise-left", "raise-both".
const char* action_label_name(ActionLabel label);
// The label with left and right exchanged (what the mirrored motion should get).
ActionLabel mirrored_label(ActionLabel label);

// Thresholds of the classifier (see classify_action for the order of the rules).
struct ActionRules {
  // Below this net ground displacement (m) the body stays in place: a raised hand is a gesture,
  // else it is standing (pacing to and fro included). Bandai-Namco's hand clips travel at most
  // 0.22 m, its walks and runs at least 1.1 m; walking or running with the arms high (the
  // "active" and "musical" styles) stays a walk or run.
  float min_travel_m = 0.5f;
  // Travel needs steps: below this cadence (steps per minute; Bandai-Namco's slowest walks take
  // 60) and without flight the body glides, which generated motions do and people do not.
  float min_cadence_spm = 30.0f;
  // A turn of this much (degrees) makes a walk a turn. Straight walks drift by 10-20 degrees
  // over a few steps; Bandai-Namco's walk-turn clips turn 90 or more.
  float min_turn_deg = 45.0f;
  // Running: both feet off the ground this fraction of the time (none of Bandai-Namco's 185 walks
  // has a flight phase; half of its runs have 9 % or more), or a mean ground speed walks hardly
  // reach (1 of 185 walks, 1.86 m/s; 93 % of the runs, whose slow "elderly" style jogs at 1.4 m/s).
  float min_run_airborne = 0.08f;
  float min_run_speed_mps = 1.6f;
  // Direction of the net travel from the initial facing (degrees, + = left): beyond this it is a
  // walk to that side (Bandai-Namco's diagonal walk-left/right go 13-57 degrees off; 99 % of
  // straight walks and runs stay within 16)...
  float min_sideways_deg = 20.0f;
  // ...and beyond this it is walking backwards (their walk-back clips are within 25 of 180).
  float min_backwards_deg = 120.0f;
};

// Rules, first match wins:
//  1. In place (net travel < min_travel_m) with a raised hand: both raised -> *-both, one -> that
//     side; waving if a raised hand waves, else raising. (No "walk and wave": not in the data.)
//  2. Travelled without steps or flight (a glide) -> stand / other.
//  3. Turned by min_turn_deg -> turn-left / turn-right (a turn on the spot included).
//  4. In place -> stand.
//  5. Travel direction beyond min_backwards_deg -> walk-back; beyond min_sideways_deg -> walk-left /
//     walk-right (diagonally or sideways).
//  6. Flight phase or high speed -> run, else walk.
ActionLabel classify_action(const MotionDescriptors& d, const ActionRules& rules = {});

}  // namespace t2m
