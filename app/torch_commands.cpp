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

namespace {
// t2m-torch beside this program (`fallback`'s folder where /proc is absent).
std::filesystem::path torch_program(const char* fallback) {
  std::error_code ec;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
  return (ec ? std::filesystem::path(fallback).parent_path() : self.parent_path()) / kTorchProgram;
}
}  // namespace

int run_torch_command(char** argv) {
  const std::filesystem::path program = torch_program(argv[0]);
  ::execv(program.c_str(), argv);  // argv[0] stays "t2m": the usage lines and errors read as t2m's
  std::fprintf(stderr, "t2m: error: %s: cannot run it (%s); `t2m %s` runs there, beside t2m\n", program.c_str(),
               std::strerror(errno), argv[1]);
  return 1;
}

std::vector<std::string> torch_program_libraries() {
  const std::filesystem::path program = torch_program("t2m");
  if (!std::filesystem::exists(program)) return {program.string() + ": missing (t2m train and t2m eval run there)"};
  std::vector<std::string> lines;
  const std::string command = "'" + program.string() + "' libraries 2>&1";
  if (FILE* p = ::popen(command.c_str(), "r")) {
    char line[512];
    while (std::fgets(line, sizeof line, p) != nullptr) {
      std::string l(line);
      while (!l.empty() && (l.back() == '\n' || l.back() == '\r')) l.pop_back();
      lines.push_back(l);
    }
    const int status = ::pclose(p);
    if (status != 0) lines.push_back(program.string() + ": exit status " + std::to_string(status));
  } else {
    lines.push_back(program.string() + ": cannot run it (" + std::strerror(errno) + ")");
  }
  return lines;
}

void add_torch_command_entries(CLI::App& root) {
  root.add_subcommand("train", kTrainSummary);
  root.add_subcommand("eval", kEvalSummary);
}

}  // namespace t2m::app
