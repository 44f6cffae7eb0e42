// A generated sample made ready to draw like a motion file (render/inputs.h): on the floor, with the
// foot contacts of its features.
#pragma once

#include <string>

#include "model/sampler.h"
#include "render/contacts.h"
#include "render/inputs.h"
#include "skeleton/skeleton_def.h"

namespace t2m::app {

inline render::LoadedMotion loaded_from_generated(const FeatureMotion& features, const JointMotion& joints,
                                                  const std::string& skeleton, const std::string& label) {
  render::LoadedMotion m;
  m.skeleton = &skeleton_by_name(skeleton);
  m.joints = joints;
  render::put_on_floor(m.joints);
  m.contacts = render::contacts_from_features(features, *m.skeleton);
  m.label = label;
  m.kind = "generated";
  return m;
}

inline render::LoadedMotion loaded_from_sample(const sampler::Sample& sample, const std::string& skeleton,
                                               const std::string& label) {
  return loaded_from_generated(sample.features, sample.joints, skeleton, label);
}

}  // namespace t2m::app
