// A safetensors file (header length, JSON header, tensor table, data) through File::from_bytes,
// the parser File(path) runs on its memory mapping, then every tensor decoded as the loaders do.
#include <cstdint>
#include <string>

#include "fuzz/fuzz_input.h"
#include "model/safetensors.h"
#include "skeleton/error.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace st = t2m::safetensors;
  try {
    const st::File f = st::File::from_bytes(std::string(t2m::fuzz::as_text(data, size)), "fuzz.safetensors");
    // Accepted tensors lie inside the file, in offset order, without overlapping.
    std::size_t total = 0;
    for (std::size_t i = 0; i < f.tensors().size(); ++i) {
      total += f.tensors()[i].size;
      if (i && f.tensors()[i - 1].data + f.tensors()[i - 1].size > f.tensors()[i].data) __builtin_trap();
    }
    if (total > size) __builtin_trap();
    for (const st::TensorView& t : f.tensors()) {
      if (t.size != static_cast<std::size_t>(t.numel()) * st::dtype_size(t.dtype)) __builtin_trap();
      if (t.size && (t.data < reinterpret_cast<const std::byte*>(0x1000))) __builtin_trap();
      if (f.find(t.name) != &t) __builtin_trap();
      try {
        st::decode_f32(t);
        st::decode_f64(t);
        st::decode_i64(t);
      } catch (const t2m::Error&) {
      }
    }
  } catch (const t2m::Error&) {
  }
  return 0;
}
