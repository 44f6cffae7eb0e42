// Running a command line in a shell for the CLI tests: its exit status and everything it printed
// (stdout and stderr, through a log file in the test's folder).
#pragma once

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace t2m::test {

struct CliRun {
  int code = -1;  // the exit status; -1 when killed by a signal
  std::string out;
};

// `s` as one single-quoted shell word.
inline std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

inline CliRun run_shell(const std::string& command, const std::filesystem::path& log) {
  const int status = std::system((command + " >" + shell_quote(log.string()) + " 2>&1").c_str());
  CliRun r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::ifstream in(log);
  std::stringstream ss;
  ss << in.rdbuf();
  r.out = ss.str();
  return r;
}

}  // namespace t2m::test
