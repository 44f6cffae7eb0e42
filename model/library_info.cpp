#include "model/library_info.h"

#include <torch/version.h>

namespace t2m::nets {

std::string libtorch_version() { return TORCH_VERSION; }

}  // namespace t2m::nets
