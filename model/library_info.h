// The libtorch this program runs on, for `t2m info` (torch-free header: the app does not include torch).
#pragma once

#include <string>

namespace t2m::nets {

std::string libtorch_version();  // "1.13.1", from torch/version.h
int torch_threads();             // libtorch's intra-op threads (training, the metrics; 1 while a pipeline generates)
std::string torch_parallel_info();  // at::get_parallel_info(): ATen's OpenMP/MKL/oneDNN builds and threads

}  // namespace t2m::nets
