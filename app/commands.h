// Each area of the CLI registers its subcommands on the root app from its own file (cmd_*.cpp).
#pragma once

#include <CLI/CLI.hpp>

namespace t2m::app {

void add_info_command(CLI::App& root);
void add_motion_commands(CLI::App& root);  // cmd_motion.cpp: t2m motion convert|info

}  // namespace t2m::app
