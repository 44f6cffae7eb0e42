// Helpers shared by the fuzz targets: the readers under test take paths (they stat the file and
// check sizes against it), so each input is written to one reusable file in a private temporary
// folder and the program's own entry point reads it from there.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <unistd.h>

namespace t2m::fuzz {

// A folder of its own per fuzzing process (tmpfs when /dev/shm exists), removed at exit.
inline const std::filesystem::path& scratch_dir() {
  static const std::filesystem::path dir = [] {
    std::filesystem::path base = std::filesystem::is_directory("/dev/shm") ? "/dev/shm" : "/tmp";
    if (const char* t = std::getenv("T2M_FUZZ_TMP")) base = t;
    std::filesystem::path d = base / ("t2m-fuzz-" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    static struct Cleanup {
      std::filesystem::path p;
      ~Cleanup() {
        std::error_code ec;
        std::filesystem::remove_all(p, ec);
      }
    } cleanup{d};
    return d;
  }();
  return dir;
}

// Writes `bytes` to <scratch>/<name> (overwriting) and returns the path. Aborts if it cannot:
// a fuzzer that silently tests nothing is worse than one that stops.
inline std::filesystem::path write_input(const std::string& name, std::string_view bytes) {
  const std::filesystem::path p = scratch_dir() / name;
  std::FILE* f = std::fopen(p.c_str(), "wb");
  if (!f || (bytes.size() && std::fwrite(bytes.data(), 1, bytes.size(), f) != bytes.size()) || std::fclose(f) != 0) {
    std::perror(p.c_str());
    std::abort();
  }
  return p;
}

inline std::string_view as_text(const std::uint8_t* data, std::size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

// Splits the input at a separator line "\n--8<--\n" into parts, so one input can hold several
// files (label lists, a label and its lists). Missing parts are empty.
inline std::vector<std::string_view> split_parts(std::string_view text, std::size_t parts) {
  constexpr std::string_view kSep = "\n--8<--\n";
  std::vector<std::string_view> out;
  while (out.size() + 1 < parts) {
    const std::size_t at = text.find(kSep);
    if (at == std::string_view::npos) break;
    out.push_back(text.substr(0, at));
    text.remove_prefix(at + kSep.size());
  }
  out.push_back(text);
  out.resize(parts);
  return out;
}

}  // namespace t2m::fuzz
