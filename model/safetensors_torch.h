// safetensors <-> torch tensors. The header only forward-declares at::Tensor (= torch::Tensor),
// so it costs nothing to include; callers that use the results include <torch/torch.h> themselves.
#pragma once

#include <filesystem>
#include <map>
#include <string>

#include "model/safetensors.h"

namespace at {
class Tensor;
}

namespace t2m::safetensors {

// Copies a view into a new contiguous CPU tensor. F16 and BF16 are decoded to float32 (the networks
// run in float32); the other dtypes keep their type.
at::Tensor to_tensor(const TensorView& view);

// Every tensor of the file by name (converted as above).
std::map<std::string, at::Tensor> load_tensors(const std::filesystem::path& path);
std::map<std::string, at::Tensor> load_tensors(const File& file);

// Adds a CPU tensor of a supported dtype (float64/32/16, bfloat16, int64/32/16/8, uint8, bool).
// The Writer keeps a contiguous copy (or the tensor itself) alive. With `as_f16`, float tensors are
// stored as F16 (halves the size of weight files). Throws t2m::Error naming the tensor.
void add_tensor(Writer& writer, const std::string& name, const at::Tensor& tensor, bool as_f16 = false);

// Writes `tensors` (+ metadata) atomically.
void save_tensors(const std::filesystem::path& path, const std::map<std::string, at::Tensor>& tensors,
                  const std::map<std::string, std::string>& metadata = {}, bool as_f16 = false);

}  // namespace t2m::safetensors
