// t2m motion convert|info (filled in once the skeleton layer's converters land).
#include "app/commands.h"

namespace t2m::app {

void add_motion_commands(CLI::App& root) {
  auto* motion = root.add_subcommand("motion", "Convert and inspect motions (features, joints, BVH)");
  motion->require_subcommand(1);
}

}  // namespace t2m::app
