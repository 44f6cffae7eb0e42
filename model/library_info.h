// The libtorch t2m-torch runs on, for `t2m info` (through `t2m-torch libraries`; a torch-free header).
#pragma once

#include <string>

namespace t2m::nets {

std::string libtorch_version();  // "1.13.0", from torch/version.h

}  // namespace t2m::nets
