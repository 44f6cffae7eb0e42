#include "skeleton/motion_file.h"

#include <cstdio>
#include <fstream>

#include "skeleton/bvh.h"
#include "skeleton/bvh_writer.h"
#include "skeleton/error.h"
#include "skeleton/features.h"
#include "skeleton/gltf_reader.h"
#include "skeleton/gltf_writer.h"
#include "skeleton/npy.h"
#include "skeleton/resample.h"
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
    case MotionForm::Gltf: return "gltf";
  }
  return "?";
}

MotionForm parse_motion_form(const std::string& name, const std::string& field) {
  if (name == "features") return MotionForm::Features;
  if (name == "joints") return MotionForm::Joints;
  if (name == "bvh") return MotionForm::Bvh;
  if (name == "gltf") return MotionForm::Gltf;
  fail("", field, "unknown motion form '" + name + "' (expected features, joints, bvh or gltf)");
}

bool is_bvh_path(const fs::path& path) {
  const std::string name = lower(path.filename().string());
  return ends_with(name, ".bvh") || ends_with(name, ".bvh.gz");
}

std::string motion_stem(const fs::path& path) {
  std::string name = path.filename().string();
  for (const char* ext : {".bvh.gz", ".bvh", ".npy", ".glb", ".gltf"})
    if (ends_with(lower(name), ext)) return name.substr(0, name.size() - std::string(ext).size());
  return path.stem().string();
}

MotionForm guess_motion_form(const fs::path& path) {
  if (is_bvh_path(path)) return MotionForm::Bvh;
  if (is_gltf_path(path)) return MotionForm::Gltf;
  if (lower(path.extension().string()) != ".npy")
    fail(path.string(), "", "unknown motion file type (expected .npy, .bvh, .bvh.gz, .glb or .gltf)");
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
    case MotionForm::Gltf: {
      if (skeleton && skeleton->kind != SkeletonKind::T2M)
        fail(path.string(), "--skeleton", "glTF files are read as the t2m skeleton only");
      m.skeleton = &t2m_skeleton();
      m.joints = read_gltf_joints(path, m.skeleton->fps);
      char buf[160];
      std::snprintf(buf, sizeof buf, "glTF, %d frames at 20 fps from keys at %g fps", m.joints.num_frames,
                    gltf_animation_fps(path));
      m.bvh_description = buf;
      break;
    }
  }
  return m;
}

MotionForm output_form_of(const fs::path& path, MotionForm npy_default) {
  const std::string name = lower(path.filename().string());
  if (ends_with(name, ".bvh")) return MotionForm::Bvh;
  if (is_gltf_path(path)) return MotionForm::Gltf;
  if (ends_with(name, ".npy")) return npy_default;
  if (ends_with(name, ".bvh.gz")) fail(path.string(), "", "BVH is written uncompressed: name the output .bvh");
  fail(path.string(), "", "cannot write this file type (outputs end in .npy, .bvh, .glb or .gltf)");
}

const char* output_extension(MotionForm form) {
  switch (form) {
    case MotionForm::Bvh: return ".bvh";
    case MotionForm::Gltf: return ".glb";
    default: return ".npy";
  }
}

void save_motion(const fs::path& path, const LoadedMotion& motion, MotionForm form, double fps) {
  if (fps != 0.0) check_export_fps(fps, path.string());
  const bool resample = fps != 0.0 && fps != static_cast<double>(motion.joints.fps);
  // The rig solve (and its resampling) for BVH, glTF and resampled joints; errors name the file.
  auto rig = [&] {
    if (motion.skeleton->kind != SkeletonKind::T2M)
      fail(path.string(), "--to", std::string(motion_form_name(form)) +
                                      (resample ? " at another rate" : " output") + " needs the t2m (22-joint SMPL) skeleton");
    RigAnimation r;
    try {
      r = t2m_rig_animation(motion.joints);
    } catch (const Error& e) {
      fail(path.string(), "", e.what());
    }
    if (!resample) return r;
    ResampleJob job;
    job.rig = &r;
    job.fps = fps;
    job.source = path.string();
    return job.run();
  };
  if (resample && form == MotionForm::Features)
    fail(path.string(), "--fps", "features are the model's own frames at " + std::to_string(int(motion.joints.fps)) +
                                     " fps; --fps applies to joints, BVH and glTF");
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
      write_joints_npy(path, resample ? rig_joints(rig()) : motion.joints);
      return;
    case MotionForm::Bvh:
      write_rig_bvh(path, rig());
      return;
    case MotionForm::Gltf: {
      const RigAnimation r = rig();
      write_gltf(path, r);
      return;
    }
  }
}

}  // namespace t2m
