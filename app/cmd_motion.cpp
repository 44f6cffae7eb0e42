// t2m motion convert|info|describe: moving motions between HumanML3D features, joint positions, BVH and glTF,
// and measuring what they do (skeleton/motion_descriptors.h).
#include <algorithm>
#include <cmath>
#include <atomic>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "app/commands.h"
#include "skeleton/atomic_file.h"
#include "skeleton/error.h"
#include "skeleton/features.h"
#include "skeleton/motion_descriptors.h"
#include "skeleton/motion_file.h"
#include "skeleton/progress.h"
#include "skeleton/resample.h"
#include "skeleton/gltf_writer.h"

namespace fs = std::filesystem;

namespace t2m::app {
namespace {

struct ConvertOptions {
  std::string in;
  std::string out;
  std::string from;      // "", features, joints, bvh
  std::string to;        // "", features, joints, bvh, gltf
  std::string skeleton;  // "", t2m, kit
  int threads = 0;       // 0: all cores
  double fps = 0.0;      // 0: the motion's own rate
};

bool is_npy_form(MotionForm f) { return f == MotionForm::Features || f == MotionForm::Joints; }

// The output form: the extension (.bvh, .glb/.gltf; .npy: --to, else the other .npy form). A name the
// command does not write, or a --to that contradicts it, is an error before anything is read.
MotionForm output_form(const ConvertOptions& o, MotionForm input, const fs::path& out) {
  const MotionForm other = input == MotionForm::Joints ? MotionForm::Features : MotionForm::Joints;
  const MotionForm by_name = output_form_of(out, other);
  if (o.to.empty()) return by_name;
  const MotionForm to = parse_motion_form(o.to, "--to");
  if (is_npy_form(to) ? !is_npy_form(by_name) : to != by_name)
    fail(out.string(), "--to", std::string("--to ") + motion_form_name(to) + " is written as " +
                                   (to == MotionForm::Gltf ? ".glb or .gltf" : output_extension(to)) +
                                   ", not under this name");
  return to;
}

void convert_one(const ConvertOptions& o, const fs::path& in, const fs::path& out) {
  const SkeletonDef* skel = o.skeleton.empty() ? nullptr : &skeleton_by_name(o.skeleton);
  const std::optional<MotionForm> from =
      o.from.empty() ? std::nullopt : std::optional<MotionForm>(parse_motion_form(o.from, "--from"));
  std::error_code ec;
  if (!fs::exists(in, ec)) fail(in.string(), "", "no such file");
  output_form(o, MotionForm::Joints, out);  // a bad output name fails before the input is read
  LoadedMotion m = load_motion(in, from, skel);
  MotionForm to = output_form(o, m.form, out);
  save_motion(out, m, to, o.fps);
}

// Every motion file directly in `dir`, sorted so that runs are reproducible.
std::vector<fs::path> motion_files_in(const fs::path& dir) {
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file() && (is_bvh_path(e.path()) || is_gltf_path(e.path()) || e.path().extension() == ".npy"))
      files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return files;
}

int convert_folder(const ConvertOptions& o) {
  const fs::path in = o.in, out = o.out;
  std::vector<fs::path> files = motion_files_in(in);
  if (files.empty()) fail(in.string(), "", "no .npy, .bvh, .bvh.gz, .glb or .gltf files in this folder");
  std::error_code ec;
  fs::create_directories(out, ec);
  if (!fs::is_directory(out)) fail(out.string(), "", "cannot create the output folder: " + ec.message());
  remove_stale_temp_files(out);  // temporary files of an earlier run that was killed

  const int threads = std::max(1, o.threads > 0 ? o.threads : static_cast<int>(std::thread::hardware_concurrency()));
  std::atomic<std::size_t> next{0};
  std::atomic<int> done{0};
  std::mutex mutex;  // guards errors and the progress bar
  std::vector<std::string> errors;
  ProgressBar bar(static_cast<int>(files.size()), "files");
  auto worker = [&] {
    for (std::size_t i = next++; i < files.size(); i = next++) {
      const fs::path& f = files[i];
      try {
        // The output form decides the extension; the stem drops .bvh from .bvh.gz too.
        MotionForm in_form = o.from.empty() ? guess_motion_form(f) : parse_motion_form(o.from, "--from");
        MotionForm to = !o.to.empty() ? parse_motion_form(o.to, "--to")
                                      : (in_form == MotionForm::Joints ? MotionForm::Features : MotionForm::Joints);
        convert_one(o, f, out / (motion_stem(f) + output_extension(to)));
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> lock(mutex);
        errors.push_back(e.what());
      }
      std::lock_guard<std::mutex> lock(mutex);
      bar.update(++done);
    }
  };
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  bar.finish();
  for (const auto& e : errors) std::fprintf(stderr, "t2m: error: %s\n", e.c_str());
  std::printf("converted %zu of %zu files into %s\n", files.size() - errors.size(), files.size(), out.c_str());
  return errors.empty() ? 0 : 1;
}

void print_info(const std::string& path) {
  LoadedMotion m = load_motion(path, std::nullopt, nullptr);
  const SkeletonDef& skel = *m.skeleton;
  const JointMotion& j = m.joints;
  std::printf("file:      %s\n", path.c_str());
  std::printf("form:      %s\n", motion_form_name(m.form));
  if (m.form == MotionForm::Features)
    std::printf("shape:     (%d, %d) features\n", m.features.num_frames, m.features.dim);
  else
    std::printf("shape:     (%d, %d, 3) joints\n", j.num_frames, j.num_joints);
  if (m.form == MotionForm::Bvh || m.form == MotionForm::Gltf) std::printf("source:    %s\n", m.bvh_description.c_str());
  std::printf("skeleton:  %s (%d joints)\n", skel.name.c_str(), skel.num_joints);
  std::printf("frames:    %d at %g fps = %.2f s\n", j.num_frames, static_cast<double>(j.fps),
              j.num_frames / static_cast<double>(j.fps));
  // Height range and travel, in the skeleton's units (metres for t2m).
  float ymin = 1e30f, ymax = -1e30f;
  for (const auto& p : j.positions) {
    ymin = std::min(ymin, p.y);
    ymax = std::max(ymax, p.y);
  }
  const glm::vec3 d = j.at(j.num_frames - 1, 0) - j.at(0, 0);
  std::printf("height:    %.3f .. %.3f\n", ymin, ymax);
  std::printf("root path: %.3f (straight line, XZ)\n", std::sqrt(d.x * d.x + d.z * d.z));
  if (j.num_frames >= 2) {
    FootContactsJob job;
    job.joints = &j;
    job.skeleton = &skel;
    job.source = path;
    std::vector<float> c = job.run();
    double sum = 0;
    for (float v : c) sum += v;
    std::printf("contacts:  %.1f %% of foot-frames on the ground (left ankle, left toe, right ankle, right toe)\n",
                c.empty() ? 0.0 : 100.0 * sum / c.size());
  }
}

// A JSON string literal (file names may hold quotes, backslashes or control characters).
std::string json_string(const std::string& s) {
  std::string out = "\"";
  for (const unsigned char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += static_cast<char>(c);
    } else if (c < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
    } else {
      out += static_cast<char>(c);
    }
  }
  return out + "\"";
}

std::string wrist_json(const WristDescriptors& w) {
  char buf[320];
  std::snprintf(buf, sizeof buf,
                "{\"above_head_fraction\": %.4f, \"above_shoulder_fraction\": %.4f, \"height_range_m\": %.4f, "
                "\"raised_fraction\": %.4f, \"lateral_swings\": %d, \"raised\": %s, \"waving\": %s}",
                w.above_head_fraction, w.above_shoulder_fraction, w.height_range_m, w.raised_fraction, w.lateral_swings,
                w.raised ? "true" : "false", w.waving ? "true" : "false");
  return buf;
}

// One motion: descriptors and label, as a block of text or as one line of JSON (JSON Lines, so
// that a script can read many files' results line by line).
void describe_one(const std::string& path, bool as_json) {
  const LoadedMotion m = load_motion(path, std::nullopt, nullptr);
  MotionDescriptorsJob job;
  job.joints = &m.joints;
  job.source = path;
  const MotionDescriptors d = job.run();
  const char* label = action_label_name(classify_action(d));
  if (as_json) {
    std::printf("{\"file\": %s, \"label\": \"%s\", \"frames\": %d, \"fps\": %g, \"duration_s\": %.4f, "
                "\"mean_speed_mps\": %.4f, \"max_speed_mps\": %.4f, \"path_length_m\": %.4f, \"forward_m\": %.4f, "
                "\"left_m\": %.4f, \"turn_deg\": %.2f, \"left_wrist\": %s, \"right_wrist\": %s, "
                "\"airborne_fraction\": %.4f, \"cadence_spm\": %.2f}\n",
                json_string(path).c_str(), label, d.frames, static_cast<double>(d.fps), d.duration_s, d.mean_speed_mps,
                d.max_speed_mps, d.path_length_m, d.forward_m, d.left_m, d.turn_deg, wrist_json(d.left_wrist).c_str(),
                wrist_json(d.right_wrist).c_str(), d.airborne_fraction, d.cadence_spm);
    return;
  }
  std::printf("file:      %s\n", path.c_str());
  std::printf("label:     %s\n", label);
  std::printf("frames:    %d at %g fps = %.2f s\n", d.frames, static_cast<double>(d.fps), d.duration_s);
  std::printf("speed:     mean %.2f m/s, max %.2f m/s; path %.2f m\n", d.mean_speed_mps, d.max_speed_mps,
              d.path_length_m);
  std::printf("travel:    %.2f m forward, %.2f m left (initial facing); turned %+.1f deg (+ = left)\n", d.forward_m,
              d.left_m, d.turn_deg);
  for (const auto& [name, w] : {std::pair<const char*, const WristDescriptors&>{"left", d.left_wrist},
                                std::pair<const char*, const WristDescriptors&>{"right", d.right_wrist}})
    std::printf("%-5s hand: above head %.0f %%, above shoulder %.0f %%, lifted %.0f %%, height range %.2f m, %d swings%s%s\n",
                name, 100.0 * w.above_head_fraction, 100.0 * w.above_shoulder_fraction, 100.0 * w.raised_fraction,
                w.height_range_m,
                w.lateral_swings, w.raised ? ", raised" : "", w.waving ? ", waving" : "");
  std::printf("feet:      both off the ground %.0f %% of frames, %.0f steps/min\n", 100.0 * d.airborne_fraction,
              d.cadence_spm);
}

}  // namespace

void add_motion_commands(CLI::App& root) {
  auto* motion = root.add_subcommand("motion", "Convert and inspect motions (features, joints, BVH)");
  motion->require_subcommand(1);

  static ConvertOptions opt;
  auto* convert = motion->add_subcommand(
      "convert",
      "Convert a motion file, or every motion file of a folder, between HumanML3D features (.npy, F x 263),\n"
      "joint positions (.npy, F x 22 x 3), BVH and glTF 2.0 (.glb / .gltf: the SMPL skin, its animation and a\n"
      "capsule body). Joints -> features runs the official process_file (F frames in, F-1 out); BVH and glTF\n"
      "input is retargeted to the 22 SMPL joints at 20 fps. --fps resamples joints, BVH and glTF output.");
  convert->add_option("IN", opt.in, "input file or folder")->required();
  convert->add_option("OUT", opt.out, "output file or folder")->required();
  convert->add_option("--from", opt.from, "input form (default: from the file)")
      ->check(CLI::IsMember({"features", "joints", "bvh", "gltf"}));
  convert->add_option("--to", opt.to,
                      "output form (default: by extension, .bvh, .glb/.gltf; .npy: the other .npy form)")
      ->check(CLI::IsMember({"features", "joints", "bvh", "gltf"}));
  static CLI::Option* fps_opt = nullptr;
  fps_opt = convert->add_option("--fps", opt.fps,
                      "frame rate of joints, BVH and glTF output, 0 < fps <= 240 (slerp of the rotations, lerp of the\n"
                      "root; the duration is kept); default: the motion's own (20)");
  convert->add_option("--skeleton", opt.skeleton, "t2m (22 joints) or kit (21); default: from the data")
      ->check(CLI::IsMember({"t2m", "kit"}));
  convert->add_option("--threads", opt.threads, "threads for folders (default: all cores)")->check(CLI::NonNegativeNumber);
  convert->callback([] {
    if (fps_opt->count() > 0) check_export_fps(opt.fps, "", "--fps");  // 0 means "not given" only by default
    if (fs::is_directory(opt.in)) {
      int rc = convert_folder(opt);
      if (rc != 0) throw CLI::RuntimeError(rc);
      return;
    }
    convert_one(opt, opt.in, opt.out);
    std::printf("wrote %s\n", opt.out.c_str());
  });

  static std::string info_path;
  auto* info = motion->add_subcommand("info", "Shape, frames, seconds and foot-contact ratio of a motion file");
  info->add_option("FILE", info_path, "features or joints .npy, .bvh / .bvh.gz or .glb / .gltf")->required();
  info->callback([] { print_info(info_path); });

  static std::vector<std::string> describe_paths;
  static bool describe_json = false;
  auto* describe = motion->add_subcommand(
      "describe",
      "Measure what motions do: pelvis speed, path, net travel in the initial facing, turn (+ = left),\n"
      "hands above head/shoulder and their side-to-side swings, feet off the ground, cadence; and the\n"
      "coarse action label (stand, walk, run, turn-left|right, walk-back|left|right, wave-|raise-\n"
      "left|right|both). Needs the 22-joint t2m skeleton. A file that cannot be read is reported and\n"
      "skipped (exit status 1).");
  describe->add_option("FILE", describe_paths, "features or joints .npy, or .bvh / .bvh.gz")->required();
  describe->add_flag("--json", describe_json, "One JSON object per file and line");
  describe->callback([] {
    int failed = 0;
    for (const std::string& path : describe_paths) {
      try {
        describe_one(path, describe_json);
      } catch (const Error& e) {
        std::fprintf(stderr, "t2m: error: %s\n", e.what());
        ++failed;
      }
      std::fflush(stdout);
    }
    if (failed > 0) throw CLI::RuntimeError(1);
  });
}

}  // namespace t2m::app
