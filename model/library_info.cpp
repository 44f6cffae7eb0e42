#include "model/library_info.h"

#include <ATen/Parallel.h>
#include <torch/version.h>

namespace t2m::nets {

std::string libtorch_version() { return TORCH_VERSION; }
int torch_threads() { return at::get_num_threads(); }
std::string torch_parallel_info() { return at::get_parallel_info(); }

}  // namespace t2m::nets
