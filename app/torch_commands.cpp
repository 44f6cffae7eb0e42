#include "app/torch_commands.h"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <system_error>

namespace t2m::app {

bool is_torch_command(const char* command) {
  return command != nullptr && (std::strcmp(command, "train") == 0 || std::strcmp(command, "eval") == 0);
}

int run_torch_command(int argc, char** argv) {
  (void)argc;
  std::error_code ec;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
  const std::filesystem::path program = (ec ? std::filesystem::path(argv[0]).parent_path() : self.parent_path()) / kTorchProgram;
  ::execv(program.c_str(), argv);  // argv[0] stays "t2m": the usage lines and errors read as t2m's
  std::fprintf(stderr, "t2m: error: %s: cannot run it (%s); `t2m %s` runs there, beside t2m\n", program.c_str(),
               std::strerror(errno), argv[1]);
  return 1;
}

void add_torch_command_entries(CLI::App& root) {
  root.add_subcommand("train", kTrainSummary);
  root.add_subcommand("eval", kEvalSummary);
}

}  // namespace t2m::app
