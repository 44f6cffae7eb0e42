#include "skeleton/resample.h"

#include <algorithm>
#include <cmath>

#include "skeleton/error.h"

namespace t2m {

void check_export_fps(double fps, const std::string& source, const std::string& field) {
  if (!std::isfinite(fps) || fps <= 0.0 || fps > kMaxExportFps) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "%g fps is out of range (0 < fps <= %g)", fps, kMaxExportFps);
    fail(source, field, buf);
  }
}

void ResampleJob::validate() const {
  if (!rig) fail(source, "rig", "no motion given");
  check_export_fps(fps, source);
  if (rig->num_frames < 2) fail(source, "frames", "a motion of " + std::to_string(rig->num_frames) +
                                                      " frame(s) has no duration to resample (needs >= 2)");
  if (!std::isfinite(rig->fps) || rig->fps <= 0.0) fail(source, "fps", "the motion's frame rate is not positive");
  const std::size_t N = rig->num_nodes();
  if (N == 0 || rig->local.size() != static_cast<std::size_t>(rig->num_frames) * N ||
      rig->root.size() != static_cast<std::size_t>(rig->num_frames))
    fail(source, "rig", "rotation or root counts do not match frames x nodes");
}

RigAnimation ResampleJob::run() const {
  validate();
  if (fps == rig->fps) return *rig;
  const std::size_t N = rig->num_nodes();
  const double duration = rig->duration();
  // Enough frames to reach the source's last (never cut the end); 1e-6 absorbs rounding in
  // duration * fps (2.45 s * 60 = 147.00000000000003).
  const int frames = static_cast<int>(std::ceil(duration * fps - 1e-6)) + 1;
  RigAnimation out;
  out.nodes = rig->nodes;
  out.fps = fps;
  out.num_frames = frames;
  out.local.resize(static_cast<std::size_t>(frames) * N);
  out.root.resize(static_cast<std::size_t>(frames));
  const int last = rig->num_frames - 1;
  for (int k = 0; k < frames; ++k) {
    // Source position in frames; exact integers where the rates divide (60 -> 20: every third).
    const double t = std::min(static_cast<double>(last), static_cast<double>(k) * rig->fps / fps);
    const int i0 = std::min(last - 1, static_cast<int>(std::floor(t)));
    const double a = t - i0;
    const glm::dquat* q0 = rig->frame(i0);
    const glm::dquat* q1 = rig->frame(i0 + 1);
    glm::dquat* q = out.frame(k);
    for (std::size_t n = 0; n < N; ++n) {
      glm::dquat b = q1[n];
      if (glm::dot(q0[n], b) < 0.0) b = -b;  // the short way
      q[n] = a == 0.0 ? q0[n] : a == 1.0 ? b : glm::normalize(glm::slerp(q0[n], b, a));
    }
    out.root[static_cast<std::size_t>(k)] = glm::mix(rig->root[static_cast<std::size_t>(i0)],
                                                     rig->root[static_cast<std::size_t>(i0) + 1], a);
  }
  // Keep the output's own tracks sign-continuous too.
  for (int k = 1; k < frames; ++k)
    for (std::size_t n = 0; n < N; ++n)
      if (glm::dot(out.frame(k - 1)[n], out.frame(k)[n]) < 0.0) out.frame(k)[n] = -out.frame(k)[n];
  return out;
}

}  // namespace t2m
