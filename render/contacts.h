// Foot contacts for the markers on the floor: read from the 4 contact features when the motion came
// as features, else computed from joint velocities exactly as process_file does (docs/official_t2m.md §6.3 step 5).
#pragma once

#include <array>
#include <vector>

#include "skeleton/motion.h"
#include "skeleton/skeleton_def.h"

namespace t2m::render {

// Per frame, in the feature order: left ankle, left toe, right ankle, right toe.
using FootContacts = std::array<bool, 4>;

// The feet joints in that order (fid_l then fid_r).
std::array<int, 4> contact_joints(const SkeletonDef& skeleton);

// contact[t][i] = |p[t+1] - p[t]|^2 < skeleton.feet_threshold for t < F-1; the last frame repeats
// the one before (process_file has no velocity for it). A 1-frame motion has no contacts.
std::vector<FootContacts> compute_foot_contacts(const JointMotion& motion, const SkeletonDef& skeleton);

// The contact columns of HumanML3D features (> 0.5 is a contact); throws t2m::Error for a width
// that is not the skeleton's feature width.
std::vector<FootContacts> contacts_from_features(const FeatureMotion& features, const SkeletonDef& skeleton);

}  // namespace t2m::render
