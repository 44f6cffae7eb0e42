// The --bundle option shared by `t2m bundle check`, `t2m length` and `t2m sample`: a folder given by
// the user, else the bundled model (assets/default in the source tree, T2M_DEFAULT_BUNDLE).
#pragma once

#include <filesystem>
#include <string>

#include <CLI/CLI.hpp>

#include "skeleton/error.h"

namespace t2m::app {

inline std::filesystem::path default_bundle_dir() {
#ifdef T2M_DEFAULT_BUNDLE
  return T2M_DEFAULT_BUNDLE;
#else
  return "assets/default";
#endif
}

inline CLI::Option* add_bundle_option(CLI::App* cmd, std::string& value) {
  return cmd->add_option("--bundle", value,
                         "Model bundle folder (default: the bundled model, " + default_bundle_dir().string() + ")");
}

// The folder to load: the user's, or the default one, which may be missing (a partial checkout).
inline std::filesystem::path resolve_bundle_dir(const std::string& value) {
  if (!value.empty()) return value;
  const std::filesystem::path dir = default_bundle_dir();
  std::error_code ec;
  if (!std::filesystem::exists(dir / "bundle.json", ec))
    fail(dir.string(), "",
         "the bundled model is missing (bundle.json not found); pass one with --bundle DIR (make one from "
         "the official release with tools/convert_official.py, or train one with t2m train)");
  return dir;
}

}  // namespace t2m::app
