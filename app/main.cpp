// t2m: the T2M Studio command line and viewer.
#include <cstdio>
#include <exception>

#include <CLI/CLI.hpp>

#include "app/commands.h"
#include "skeleton/error.h"

int main(int argc, char** argv) {
  CLI::App root{"T2M Studio: text-to-motion (Guo et al., CVPR 2022) in C++", "t2m"};
  root.require_subcommand(1);
  root.set_version_flag("--version", T2M_VERSION);
  t2m::app::add_info_command(root);
  t2m::app::add_motion_commands(root);
  try {
    root.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return root.exit(e);
  } catch (const t2m::Error& e) {
    std::fprintf(stderr, "t2m: error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "t2m: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
