#include "skeleton/motion_file.h"

#include <cstdio>
#include <fstream>

#include "skeleton/bvh.h"
#include "skeleton/bvh_writer.h"
#include "skeleton/error.h"
#include "skeleton/features.h"
#include "skeleton/npy.h"
#include "skeleton/rig_map.h"

namespace fs = std::filesystem;

namespace t2m {
namespace {

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// Number of dimensions in a .npy header's shape, without reading the data.
int npy_ndim(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path.string(), "", "cannot open the file");
  char head[512] = {};
  in.read(head, sizeof head);
  std::string text(head, static_cast<std::size_t>(in.gcount()));
  if (text.size() < 10 || text.compare(0, 6, "\x93NUMPY") != 0) fail(path.string(), "", "not a .npy file");
  auto open = text.find('(', text.find("shape"));
  auto close = text.find(')', open);
  if (open == std::string::npos || close == std::string::npos)
    fail(path.string(), "header", "no shape in the .npy header");
  std::string dims = text.substr(open + 1, close - open - 1);
  int n = 0;
  bool in_number = false;
  for (char c : dims) {
    if (std::isdigit(static_cast<unsigned char>(c))) {
      if (!in_number) ++n;
      in_number = true;
    } else {
      in_number = false;
    }
  }
  return n;
}

}  // namespace

const char* motion_form_name(MotionForm form) {
  switch (form) {
    case MotionForm::Features: return "features";
    case MotionForm::Joints: return "joints";
    case MotionForm::Bvh: return "bvh";
  }
  return "?";
}

MotionForm parse_motion_form(const std::string& name, const std::string& field) {
  if (name == "features") return MotionForm::Features;
  if (name == "joints") return MotionForm::Joints;
  if (name == "bvh") return MotionForm::Bvh;
  fail("", field, "unknown motion form '" + name + "' (expected features, joints or bvh)");
}

bool is_bvh_path(const fs::path& path) {
  const std::string name = lower(path.filename().string());
  return ends_with(name, ".bvh") || ends_with(name, ".bvh.gz");
}

std::string motion_stem(const fs::path& path) {
  std::string name = path.filename().string();
  for (const char* ext : {".bvh.gz", ".bvh", ".npy"})
    if (ends_with(lower(name), ext)) return name.substr(0, name.size() - std::string(ext).size());
  return path.stem().string();
}

MotionForm guess_motion_form(const fs::path& path) {
  if (is_bvh_path(path)) return MotionForm::Bvh;
  if (lower(path.extension().string()) != ".npy")
    fail(path.string(), "", "unknown motion file type (expected .npy, .bvh or .bvh.gz)");
  const int ndim = npy_ndim(path);
  if (ndim == 2) return MotionForm::Features;
  if (ndim == 3) return MotionForm::Joints;
  fail(path.string(), "shape", "a " + std::to_string(ndim) +
                                   "-d array is neither features (frames, 263|251) nor joints (frames, 22|21, 3)");
}

LoadedMotion load_motion(const fs::path& path, std::optional<MotionForm> form, const SkeletonDef* skeleton) {
  std::error_code ec;
  if (!fs::exists(path, ec)) fail(path.string(), "", "no such file");
  if (fs::is_directory(path, ec)) fail(path.string(), "", "is a folder, not a motion file");
  LoadedMotion m;
  m.form = form ? *form : guess_motion_form(path);
  switch (m.form) {
    case MotionForm::Features: {
      m.features = read_features_npy(path);
      try {
        m.skeleton = skeleton ? skeleton : &skeleton_for_feature_dim(m.features.dim);
      } catch (const Error& e) {
        fail(path.string(), "shape", e.what());
      }
      m.features.fps = m.skeleton->fps;
      RecoverFromRicJob job;
      job.features = &m.features;
      job.skeleton = m.skeleton;
      job.source = path.string();
      m.joints = job.run();
      break;
    }
    case MotionForm::Joints: {
      m.joints = read_joints_npy(path);
      try {
        m.skeleton = skeleton ? skeleton : &skeleton_for_joint_count(m.joints.num_joints);
      } catch (const Error& e) {
        fail(path.string(), "shape", e.what());
      }
      if (m.skeleton->num_joints != m.joints.num_joints)
        fail(path.string(), "shape", std::to_string(m.joints.num_joints) + " joints, but the " + m.skeleton->name +
                                         " skeleton has " + std::to_string(m.skeleton->num_joints));
      m.joints.fps = m.skeleton->fps;
      break;
    }
    case MotionForm::Bvh: {
      if (skeleton && skeleton->kind != SkeletonKind::T2M)
        fail(path.string(), "--skeleton", "BVH files are retargeted to the t2m skeleton only");
      BvhMotion bvh = read_bvh(path);
      const RigMap& rig = detect_rig(bvh);
      m.joints = map_rig(bvh, rig);
      m.skeleton = &t2m_skeleton();
      char buf[160];
      std::snprintf(buf, sizeof buf, "%s rig, %zu joints, %d frames at %g fps", rig.name.c_str(),
                    bvh.real_joints().size(), bvh.num_frames, bvh.fps());
      m.bvh_description = buf;
      break;
    }
  }
  return m;
}

void save_motion(const fs::path& path, const LoadedMotion& motion, MotionForm form) {
  switch (form) {
    case MotionForm::Features: {
      if (motion.form == MotionForm::Features) {
        write_features_npy(path, motion.features);
        return;
      }
      ProcessFileJob job;
      job.joints = &motion.joints;
      job.skeleton = motion.skeleton;
      job.source = path.string();
      write_features_npy(path, job.run());
      return;
    }
    case MotionForm::Joints:
      write_joints_npy(path, motion.joints);
      return;
    case MotionForm::Bvh:
      if (motion.skeleton->kind != SkeletonKind::T2M)
        fail(path.string(), "--to", "BVH output needs the t2m (22-joint SMPL) skeleton");
      write_t2m_bvh(path, motion.joints);
      return;
  }
}

}  // namespace t2m
