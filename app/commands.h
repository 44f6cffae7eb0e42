// Each area of the CLI registers its subcommands on the root app from its own file (cmd_*.cpp).
#pragma once

#include <CLI/CLI.hpp>

namespace t2m::app {

void add_info_command(CLI::App& root);
void add_motion_commands(CLI::App& root);  // cmd_motion.cpp: t2m motion convert|info
void add_dataset_commands(CLI::App& root);  // cmd_dataset.cpp: t2m dataset build|info
void add_render_command(CLI::App& root);    // cmd_render.cpp: t2m render (headless figures, frames, GIF)
void add_view_command(CLI::App& root);      // cmd_view.cpp: t2m view (GLFW + Dear ImGui viewer)
void add_bundle_commands(CLI::App& root);   // cmd_bundle.cpp: t2m bundle check
void add_sample_commands(CLI::App& root);   // cmd_sample.cpp: t2m length, t2m sample
void add_train_commands(CLI::App& root, int argc, char** argv);  // cmd_train.cpp: t2m train <stage>|all
void add_eval_command(CLI::App& root);     // cmd_eval.cpp: t2m eval (the paper's metrics)
void add_libraries_command(CLI::App& root);  // cmd_libraries.cpp: t2m-torch libraries (for t2m info)

}  // namespace t2m::app
