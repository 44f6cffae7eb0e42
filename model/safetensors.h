// The safetensors file format, torch-free: an 8-byte little-endian header length, a JSON header
// {name: {dtype, shape, data_offsets}, "__metadata__": {string: string}} and the raw little-endian
// tensor bytes. Reading memory-maps the file and checks every field of the (untrusted) header; any
// problem is a t2m::Error naming the file and the tensor. Writing goes through t2m::AtomicFile.
// Conversion to and from torch tensors is in model/safetensors_torch.h.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace t2m::safetensors {

enum class Dtype { F64, F32, F16, BF16, I64, I32, I16, I8, U8, BOOL };

// "F32", "I64", ... as written in the header.
std::string_view dtype_name(Dtype dtype);
std::size_t dtype_size(Dtype dtype);
std::optional<Dtype> parse_dtype(std::string_view name);

// The reader refuses headers larger than this (as the reference implementation does), so a hostile
// length cannot make it parse a gigabyte of JSON.
inline constexpr std::uint64_t kMaxHeaderBytes = 100u * 1024u * 1024u;
inline constexpr std::string_view kMetadataKey = "__metadata__";

// One tensor inside a File: valid while the File lives. `data` is not necessarily aligned for the
// element type (the header length is arbitrary); read it with memcpy or the decode helpers below.
struct TensorView {
  std::string name;
  Dtype dtype = Dtype::F32;
  std::vector<std::int64_t> shape;
  const std::byte* data = nullptr;
  std::size_t size = 0;  // bytes
  std::int64_t numel() const;
};

// Element-wise decodes of a view (F16/BF16/F32/F64 and the integer types, converted as C++ would).
// bool is decoded as 0/1.
std::vector<float> decode_f32(const TensorView& view);
std::vector<double> decode_f64(const TensorView& view);
std::vector<std::int64_t> decode_i64(const TensorView& view);
// The index of the first infinite or NaN element of a float view (F16, BF16, F32, F64), read off
// its bits without decoding; -1 when there is none (and for the integer dtypes).
std::int64_t first_non_finite(const TensorView& view);

// IEEE half <-> float. The encoder rounds to nearest even and saturates to infinity like a cast.
float half_to_float(std::uint16_t bits);
std::uint16_t float_to_half(float value);

class File {
 public:
  // Memory-maps `path` and validates the header. Throws t2m::Error naming the file (and tensor).
  explicit File(const std::filesystem::path& path);
  // Parses bytes held in memory (e.g. received or fuzzed); `label` stands in for the path in errors.
  static File from_bytes(std::string bytes, const std::string& label);

  const std::filesystem::path& path() const { return path_; }
  // Tensors in data-offset order.
  const std::vector<TensorView>& tensors() const { return tensors_; }
  const std::map<std::string, std::string>& metadata() const { return metadata_; }
  bool contains(std::string_view name) const { return find(name) != nullptr; }
  const TensorView* find(std::string_view name) const;
  // Throws t2m::Error "<path>: <name>: no such tensor" when absent.
  const TensorView& at(std::string_view name) const;
  std::vector<std::string> names() const;

 private:
  File() = default;
  void parse(const std::byte* bytes, std::size_t size);

  std::filesystem::path path_;
  std::shared_ptr<const void> storage_;  // the mapping or the owned bytes
  std::vector<TensorView> tensors_;
  std::map<std::string, std::size_t, std::less<>> index_;
  std::map<std::string, std::string> metadata_;
};

// Collects tensors and writes them in one go. Entries borrow their bytes: `keep_alive` (optional)
// holds whatever owns them until the Writer is destroyed.
class Writer {
 public:
  void add(const std::string& name, Dtype dtype, std::vector<std::int64_t> shape, const void* data,
           std::size_t size, std::shared_ptr<const void> keep_alive = nullptr);
  // Copies the bytes.
  void add_copy(const std::string& name, Dtype dtype, std::vector<std::int64_t> shape,
                const void* data, std::size_t size);
  void set_metadata(const std::string& key, const std::string& value);

  std::size_t size() const { return entries_.size(); }
  // Header + data as one buffer (for tests and small files).
  std::string serialize() const;
  // Writes atomically (temp file, fsync, rename). Throws t2m::Error naming the path.
  void write(const std::filesystem::path& path) const;

 private:
  struct Entry {
    std::string name;
    Dtype dtype;
    std::vector<std::int64_t> shape;
    const void* data;
    std::size_t size;
    std::shared_ptr<const void> keep_alive;
  };
  std::string header() const;

  std::vector<Entry> entries_;
  std::map<std::string, std::string> metadata_;
};

}  // namespace t2m::safetensors
