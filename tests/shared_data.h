// Locating the golden data in ../shared (never copied into the repo).
// A test that needs it calls T2M_REQUIRE_SHARED(path) and is skipped with a clear message
// when the file is absent, so a fresh clone without shared/ still passes.
#pragma once

#include <cstdlib>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

namespace t2m::test {

// The shared/ folder: $T2M_SHARED if set, else the path configured at build time.
inline std::filesystem::path shared_dir() {
  if (const char* env = std::getenv("T2M_SHARED"); env && *env) return env;
  return T2M_SHARED_DIR;
}

inline std::filesystem::path shared_path(const std::string& relative) {
  return shared_dir() / relative;
}

inline std::filesystem::path source_path(const std::string& relative) {
  return std::filesystem::path(T2M_SOURCE_DIR) / relative;
}

}  // namespace t2m::test

// Skips the current test unless `relative` exists under shared/.
#define T2M_REQUIRE_SHARED(relative)                                                  \
  do {                                                                                \
    if (!std::filesystem::exists(::t2m::test::shared_path(relative)))                 \
      GTEST_SKIP() << "golden data absent: " << ::t2m::test::shared_path(relative)    \
                   << " (set T2M_SHARED to the shared/ folder to run this test)";     \
  } while (0)
