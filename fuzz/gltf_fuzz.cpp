// glTF (.glb or .gltf: the reader tells them apart by the content) through the program's reader
// and what the CLI does with it: read_gltf_joints at 20 fps and load_motion.
#include <cstdint>

#include "fuzz/fuzz_input.h"
#include "skeleton/error.h"
#include "skeleton/gltf_reader.h"
#include "skeleton/motion_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = t2m::fuzz::write_input("input.gltf", t2m::fuzz::as_text(data, size));
  try {
    const t2m::JointMotion m = t2m::read_gltf_joints(path);
    if (m.num_frames < 1 || m.positions.size() != static_cast<std::size_t>(m.num_frames) * 22) __builtin_trap();
  } catch (const t2m::Error&) {
  }
  try {
    t2m::load_motion(path);
  } catch (const t2m::Error&) {
  }
  return 0;
}
