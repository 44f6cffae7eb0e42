// BVH text through the program's reader (read_bvh: gzip sniffed from the content) and what the
// CLI does next: forward kinematics resampled to 20 fps, and load_motion's rig detection and
// retargeting to the 22 SMPL joints.
#include <cstdint>

#include "fuzz/fuzz_input.h"
#include "skeleton/bvh.h"
#include "skeleton/error.h"
#include "skeleton/motion_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = t2m::fuzz::write_input("input.bvh", t2m::fuzz::as_text(data, size));
  try {
    const t2m::BvhMotion m = t2m::read_bvh(path);
    if (m.values.size() != static_cast<std::size_t>(m.num_frames) * static_cast<std::size_t>(m.channels_per_frame))
      __builtin_trap();
    t2m::BvhPositionOptions o;
    o.target_fps = 20.0;
    t2m::bvh_positions(m, o);
  } catch (const t2m::Error&) {
  }
  try {
    t2m::load_motion(path);
  } catch (const t2m::Error&) {
  }
  return 0;
}
