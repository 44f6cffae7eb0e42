// t2m info: what a user pastes into a bug report: the build, the CPU (features, the kernel path the
// runtime takes and why), the thread counts, and the versions of the libraries in use (libtorch,
// the BLAS it calls, OpenGL through OSMesa, GLM, zlib, nlohmann-json, CLI11).
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

#include <glm/detail/setup.hpp>
#include <nlohmann/json.hpp>
#include <zlib.h>

#include "app/commands.h"
#include "app/torch_commands.h"
#include "skeleton/error.h"

#ifdef T2M_HAVE_BUNDLE
#include "model/batched_gemv.h"
#include "model/runtime/system_info.h"
#include "model/runtime/thread_pool.h"
#endif
#ifdef T2M_HAVE_RENDER
#include "render/osmesa_context.h"
#endif

namespace t2m::app {

namespace {

std::string joined(const std::vector<std::string>& parts) {
  std::string out;
  for (const std::string& p : parts) out += (out.empty() ? "" : " ") + p;
  return out.empty() ? "none of those the kernels use" : out;
}

}  // namespace

void add_info_command(CLI::App& root) {
  auto* cmd = root.add_subcommand("info", "Show the CPU, the kernel path, thread counts, library versions and the build type");
  cmd->callback([] {
    std::printf("t2m %s (%s build)\n", T2M_VERSION, T2M_BUILD_TYPE);
    std::printf("hardware threads: %u\n", std::thread::hardware_concurrency());
#ifdef T2M_HAVE_BUNDLE
    std::printf("CPU: %s\n", runtime::cpu_model().c_str());
    std::printf("CPU features: %s\n", joined(runtime::cpu_features()).c_str());
    std::string isa;
    try {
      isa = gemv::isa_name(gemv::chosen_isa());
      const char* env = std::getenv("T2M_ISA");
      isa += env != nullptr && *env != '\0' ? std::string(" (T2M_ISA=") + env + ")" : " (auto; T2M_ISA=portable|avx2|avxvnni|avx512 forces one)";
    } catch (const Error& e) {
      isa = std::string("error: ") + e.what();
    }
    std::printf("kernel path: %s\n", isa.c_str());
    std::printf("runtime threads: %d (step loop, attention, decoding)\n", runtime::threads());
    const std::string blas = runtime::blas_config();
    if (blas.empty()) {
      std::printf("BLAS: none in this process (the runtime has its own kernels)\n");
    } else {
      std::printf("BLAS: %s, %d threads\n", blas.c_str(), runtime::blas_threads());
    }
#endif
#ifdef T2M_TORCH_COMMANDS_ELSEWHERE
    // train and eval run in t2m-torch, on libtorch: what its own process finds.
    for (const std::string& line : torch_program_libraries()) std::printf("%s (train, eval): %s\n", kTorchProgram, line.c_str());
#endif
#ifdef T2M_HAVE_RENDER
    try {
      const render::OsmesaContext context({16, 16});
      std::printf("GL: %s via OSMesa (offscreen: t2m render)\n", context.gl_description().c_str());
    } catch (const Error& e) {
      std::printf("GL: unavailable through OSMesa (%s)\n", e.what());
    }
#endif
    std::printf("GLM %d.%d.%d\n", GLM_VERSION_MAJOR, GLM_VERSION_MINOR, GLM_VERSION_PATCH);
    std::printf("zlib %s\n", zlibVersion());
    std::printf("nlohmann-json %d.%d.%d\n", NLOHMANN_JSON_VERSION_MAJOR, NLOHMANN_JSON_VERSION_MINOR,
                NLOHMANN_JSON_VERSION_PATCH);
    std::printf("CLI11 %s\n", CLI11_VERSION);
  });
}

}  // namespace t2m::app
