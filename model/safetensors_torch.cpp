#include "model/safetensors_torch.h"

#include <cstring>
#include <memory>

#include <torch/torch.h>

#include "skeleton/error.h"

namespace t2m::safetensors {
namespace {

torch::ScalarType scalar_type(Dtype dtype) {
  switch (dtype) {
    case Dtype::F64: return torch::kFloat64;
    case Dtype::F32: return torch::kFloat32;
    case Dtype::F16: return torch::kFloat16;
    case Dtype::BF16: return torch::kBFloat16;
    case Dtype::I64: return torch::kInt64;
    case Dtype::I32: return torch::kInt32;
    case Dtype::I16: return torch::kInt16;
    case Dtype::I8: return torch::kInt8;
    case Dtype::U8: return torch::kUInt8;
    case Dtype::BOOL: return torch::kBool;
  }
  throw Error("safetensors: invalid dtype enum value");
}

std::optional<Dtype> from_scalar_type(torch::ScalarType type) {
  switch (type) {
    case torch::kFloat64: return Dtype::F64;
    case torch::kFloat32: return Dtype::F32;
    case torch::kFloat16: return Dtype::F16;
    case torch::kBFloat16: return Dtype::BF16;
    case torch::kInt64: return Dtype::I64;
    case torch::kInt32: return Dtype::I32;
    case torch::kInt16: return Dtype::I16;
    case torch::kInt8: return Dtype::I8;
    case torch::kUInt8: return Dtype::U8;
    case torch::kBool: return Dtype::BOOL;
    default: return std::nullopt;
  }
}

}  // namespace

at::Tensor to_tensor(const TensorView& view) {
  torch::Tensor out = torch::empty(view.shape, torch::TensorOptions().dtype(scalar_type(view.dtype)));
  if (view.size) std::memcpy(out.data_ptr(), view.data, view.size);
  if (view.dtype == Dtype::F16 || view.dtype == Dtype::BF16) out = out.to(torch::kFloat32);
  return out;
}

std::map<std::string, at::Tensor> load_tensors(const File& file) {
  std::map<std::string, at::Tensor> out;
  for (const TensorView& v : file.tensors()) out.emplace(v.name, to_tensor(v));
  return out;
}

std::map<std::string, at::Tensor> load_tensors(const std::filesystem::path& path) {
  return load_tensors(File(path));
}

void add_tensor(Writer& writer, const std::string& name, const at::Tensor& tensor, bool as_f16) {
  if (!tensor.defined()) fail("safetensors writer", name, "undefined tensor");
  if (!tensor.device().is_cpu()) fail("safetensors writer", name, "tensor is not on the CPU");
  torch::Tensor t = tensor.detach();
  if (as_f16 && t.is_floating_point()) t = t.to(torch::kFloat16);
  const auto dtype = from_scalar_type(t.scalar_type());
  if (!dtype)
    fail("safetensors writer", name, std::string("unsupported dtype ") + c10::toString(t.scalar_type()));
  t = t.contiguous();
  auto holder = std::make_shared<torch::Tensor>(t);
  writer.add(name, *dtype, t.sizes().vec(), t.data_ptr(), t.numel() * t.element_size(), holder);
}

void save_tensors(const std::filesystem::path& path, const std::map<std::string, at::Tensor>& tensors,
                  const std::map<std::string, std::string>& metadata, bool as_f16) {
  Writer writer;
  for (const auto& [name, t] : tensors) add_tensor(writer, name, t, as_f16);
  for (const auto& [k, v] : metadata) writer.set_metadata(k, v);
  writer.write(path);
}

}  // namespace t2m::safetensors
