// `t2m-torch libraries`: the libraries train and eval run on, as this process finds them (libtorch's
// version and intra-op threads, the BLAS libtorch links), for `t2m info` (app/torch_commands.h).
#include <cstdio>
#include <string>

#include "app/commands.h"
#include "model/library_info.h"
#include "model/runtime/system_info.h"

namespace t2m::app {

void add_libraries_command(CLI::App& root) {
  auto* cmd = root.add_subcommand("libraries", "The libraries t2m train and t2m eval run on (for t2m info)");
  cmd->group("");  // not listed: t2m info shows its lines
  cmd->callback([] {
    // Its thread count is what train's and eval's --threads give it (nets::set_num_threads).
    std::printf("libtorch %s\n", nets::libtorch_version().c_str());
    const std::string blas = runtime::blas_config();
    if (blas.empty())
      std::printf("BLAS: no OpenBLAS found (the BLAS libtorch links)\n");
    else
      std::printf("BLAS: %s, %d threads\n", blas.c_str(), runtime::blas_threads());
  });
}

}  // namespace t2m::app
