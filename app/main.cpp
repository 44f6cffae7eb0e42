// t2m: the T2M Studio command line and viewer.
#include <csignal>
#include <cstdlib>
#include <cstdio>
#include <exception>
#include <string>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include <CLI/CLI.hpp>

#include "app/commands.h"
#include "app/torch_commands.h"
#include "model/runtime/huge_pages.h"
#include "skeleton/error.h"

int main(int argc, char** argv) {
  // A file-size limit (ulimit -f, quotas) then fails the write with EFBIG, which AtomicFile turns
  // into an error naming the file and a removed temporary, instead of killing the process.
  std::signal(SIGXFSZ, SIG_IGN);
#ifndef T2M_TORCH_PROGRAM
  // The heap on huge pages (23 k page faults of 4 KB were 5.6 k), and every thread allocating from
  // it (one malloc arena): the runtime pool's worker builds networks beside the caller (in its own
  // arena the start of `t2m sample -n 4` took 0.164 s, here 0.116 s), and the viewer's worker loads
  // the model (first frame 0.34 -> 0.29 s, model ready 0.49 -> 0.45 s). Freed memory stays with the
  // process (up to 1 GB), which suits a viewer whose peak recurs at each generation. Not t2m-torch's
  // train and eval, whose tensors come and go for hours.
#if defined(__GLIBC__)
  mallopt(M_ARENA_MAX, 1);
#endif
  t2m::runtime::heap_on_huge_pages(std::size_t{256} << 20);
#endif
#ifdef T2M_TORCH_COMMANDS_ELSEWHERE
  // train and eval are t2m-torch's (app/torch_commands.h): handed over before anything is parsed.
  if (argc > 1 && t2m::app::is_torch_command(argv[1])) return t2m::app::run_torch_command(argv);
#endif
  CLI::App root{"T2M Studio: text-to-motion (Guo et al., CVPR 2022) in C++", "t2m"};
  root.require_subcommand(1);
  root.set_version_flag("--version", T2M_VERSION);
#ifndef T2M_TORCH_PROGRAM
  t2m::app::add_info_command(root);
  t2m::app::add_motion_commands(root);
#else
  t2m::app::add_libraries_command(root);
#endif
#ifdef T2M_HAVE_DATASET
  t2m::app::add_dataset_commands(root);
#endif
#ifdef T2M_HAVE_RENDER
  t2m::app::add_render_command(root);
#endif
#ifdef T2M_HAVE_VIEW
  t2m::app::add_view_command(root);
#endif
#ifdef T2M_HAVE_BUNDLE
  t2m::app::add_bundle_commands(root);
  t2m::app::add_sample_commands(root);
#endif
#ifdef T2M_HAVE_TRAIN
  t2m::app::add_train_commands(root, argc, argv);
#endif
#ifdef T2M_HAVE_EVAL
  t2m::app::add_eval_command(root);
#endif
#ifdef T2M_TORCH_COMMANDS_ELSEWHERE
  t2m::app::add_torch_command_entries(root);
#endif
  // With no arguments the viewer is the default where there is a display to show it on.
  char view_arg[] = "view";
  char* view_argv[] = {argv[0], view_arg, nullptr};
#ifdef T2M_HAVE_VIEW
  const char* display = std::getenv("DISPLAY");
  const char* wayland = std::getenv("WAYLAND_DISPLAY");
  if (argc == 1 && ((display && *display) || (wayland && *wayland))) {
    argc = 2;
    argv = view_argv;
  }
#endif
  (void)view_argv;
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
