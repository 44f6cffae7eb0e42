// t2m info: library versions, threads and build type, for bug reports and benchmarks.
#include <cstdio>
#include <thread>

#include <glm/detail/setup.hpp>
#include <nlohmann/json.hpp>
#include <zlib.h>

#include "app/commands.h"

namespace t2m::app {

void add_info_command(CLI::App& root) {
  auto* cmd = root.add_subcommand("info", "Show versions of the libraries, the thread count and the build type");
  cmd->callback([] {
    std::printf("t2m %s (%s build)\n", T2M_VERSION, T2M_BUILD_TYPE);
    std::printf("hardware threads: %u\n", std::thread::hardware_concurrency());
    std::printf("GLM %d.%d.%d\n", GLM_VERSION_MAJOR, GLM_VERSION_MINOR, GLM_VERSION_PATCH);
    std::printf("zlib %s\n", zlibVersion());
    std::printf("nlohmann-json %d.%d.%d\n", NLOHMANN_JSON_VERSION_MAJOR, NLOHMANN_JSON_VERSION_MINOR,
                NLOHMANN_JSON_VERSION_PATCH);
    std::printf("CLI11 %s\n", CLI11_VERSION);
  });
}

}  // namespace t2m::app
