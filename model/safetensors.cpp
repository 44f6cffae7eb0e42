#include "model/safetensors.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <limits>
#include <set>

#include <nlohmann/json.hpp>

#include "skeleton/atomic_file.h"
#include "skeleton/error.h"

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__,
              "safetensors stores little-endian bytes; this reader copies them as they are");

namespace t2m::safetensors {
namespace {

using nlohmann::json;

struct DtypeInfo {
  Dtype dtype;
  std::string_view name;
  std::size_t size;
};
constexpr DtypeInfo kDtypes[] = {
    {Dtype::F64, "F64", 8}, {Dtype::F32, "F32", 4}, {Dtype::F16, "F16", 2},
    {Dtype::BF16, "BF16", 2}, {Dtype::I64, "I64", 8}, {Dtype::I32, "I32", 4},
    {Dtype::I16, "I16", 2}, {Dtype::I8, "I8", 1},   {Dtype::U8, "U8", 1},
    {Dtype::BOOL, "BOOL", 1},
};

const DtypeInfo& info(Dtype dtype) {
  for (const auto& d : kDtypes)
    if (d.dtype == dtype) return d;
  throw Error("safetensors: invalid dtype enum value");
}

std::string path_label(const std::filesystem::path& p) { return p.string(); }

// An mmap that unmaps itself.
struct Mapping {
  void* address = nullptr;
  std::size_t size = 0;
  ~Mapping() {
    if (address) ::munmap(address, size);
  }
};

std::string shape_text(const std::vector<std::int64_t>& shape) {
  std::string out = "[";
  for (std::size_t i = 0; i < shape.size(); ++i) out += (i ? ", " : "") + std::to_string(shape[i]);
  return out + "]";
}

// numel * element size with overflow detection; nullopt on overflow.
std::optional<std::uint64_t> byte_count(const std::vector<std::int64_t>& shape, std::size_t elem) {
  std::uint64_t n = elem;
  for (std::int64_t d : shape) {
    const auto u = static_cast<std::uint64_t>(d);
    if (u != 0 && n > std::numeric_limits<std::uint64_t>::max() / u) return std::nullopt;
    n *= u;
  }
  return n;
}

template <typename Out, typename In>
void decode_as(const TensorView& v, std::vector<Out>& out) {
  const std::size_t n = v.size / sizeof(In);
  out.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    In x;
    std::memcpy(&x, v.data + i * sizeof(In), sizeof(In));
    out[i] = static_cast<Out>(x);
  }
}

float bf16_to_float(std::uint16_t bits) {
  const std::uint32_t u = static_cast<std::uint32_t>(bits) << 16;
  float f;
  std::memcpy(&f, &u, 4);
  return f;
}

template <typename Out>
std::vector<Out> decode(const TensorView& v) {
  std::vector<Out> out;
  switch (v.dtype) {
    case Dtype::F64: decode_as<Out, double>(v, out); break;
    case Dtype::F32: decode_as<Out, float>(v, out); break;
    case Dtype::I64: decode_as<Out, std::int64_t>(v, out); break;
    case Dtype::I32: decode_as<Out, std::int32_t>(v, out); break;
    case Dtype::I16: decode_as<Out, std::int16_t>(v, out); break;
    case Dtype::I8: decode_as<Out, std::int8_t>(v, out); break;
    case Dtype::U8: decode_as<Out, std::uint8_t>(v, out); break;
    case Dtype::BOOL: {
      out.resize(v.size);
      for (std::size_t i = 0; i < v.size; ++i) out[i] = v.data[i] != std::byte{0} ? 1 : 0;
      break;
    }
    case Dtype::F16:
    case Dtype::BF16: {
      // One pass from the mapped bytes (a bundle's weights are float16: every load decodes them).
      const std::size_t n = v.size / sizeof(std::uint16_t);
      out.resize(n);
      const bool half = v.dtype == Dtype::F16;
      for (std::size_t i = 0; i < n; ++i) {
        std::uint16_t raw;
        std::memcpy(&raw, v.data + i * sizeof raw, sizeof raw);
        out[i] = static_cast<Out>(half ? half_to_float(raw) : bf16_to_float(raw));
      }
      break;
    }
  }
  return out;
}

}  // namespace

std::string_view dtype_name(Dtype dtype) { return info(dtype).name; }
std::size_t dtype_size(Dtype dtype) { return info(dtype).size; }
std::optional<Dtype> parse_dtype(std::string_view name) {
  for (const auto& d : kDtypes)
    if (d.name == name) return d.dtype;
  return std::nullopt;
}

std::int64_t TensorView::numel() const {
  std::int64_t n = 1;
  for (std::int64_t d : shape) n *= d;
  return n;
}

std::vector<float> decode_f32(const TensorView& view) { return decode<float>(view); }

std::int64_t first_non_finite(const TensorView& v) {
  // On the stored bits: an all-ones exponent is an infinity or a NaN, in every float format.
  auto scan = [&](auto word, auto exponent) -> std::int64_t {
    using W = decltype(word);
    const std::size_t n = v.size / sizeof(W);
    for (std::size_t i = 0; i < n; ++i) {
      W x;
      std::memcpy(&x, v.data + i * sizeof x, sizeof x);
      if ((x & exponent) == exponent) return static_cast<std::int64_t>(i);
    }
    return -1;
  };
  switch (v.dtype) {
    case Dtype::F16: return scan(std::uint16_t{}, std::uint16_t{0x7C00});
    case Dtype::BF16: return scan(std::uint16_t{}, std::uint16_t{0x7F80});
    case Dtype::F32: return scan(std::uint32_t{}, std::uint32_t{0x7F800000u});
    case Dtype::F64: return scan(std::uint64_t{}, std::uint64_t{0x7FF0000000000000ull});
    default: return -1;  // integers and bools are finite
  }
}
std::vector<double> decode_f64(const TensorView& view) { return decode<double>(view); }
std::vector<std::int64_t> decode_i64(const TensorView& view) {
  if (view.dtype == Dtype::F16 || view.dtype == Dtype::BF16 || view.dtype == Dtype::F32 ||
      view.dtype == Dtype::F64)
    throw Error(error_message("", view.name,
                              "is " + std::string(dtype_name(view.dtype)) + ", not an integer tensor"));
  return decode<std::int64_t>(view);
}

float half_to_float(std::uint16_t h) {
  const std::uint32_t sign = static_cast<std::uint32_t>(h & 0x8000u) << 16;
  std::uint32_t exp = (h >> 10) & 0x1fu;
  std::uint32_t mant = h & 0x3ffu;
  std::uint32_t bits;
  if (exp == 0x1f) {
    bits = sign | 0x7f800000u | (mant << 13);  // inf / nan
  } else if (exp != 0) {
    bits = sign | ((exp + 112) << 23) | (mant << 13);
  } else if (mant == 0) {
    bits = sign;  // +-0
  } else {
    // Subnormal half: normalise the mantissa.
    int e = -1;
    do {
      ++e;
      mant <<= 1;
    } while ((mant & 0x400u) == 0);
    bits = sign | (static_cast<std::uint32_t>(112 - e) << 23) | ((mant & 0x3ffu) << 13);
  }
  float f;
  std::memcpy(&f, &bits, 4);
  return f;
}

std::uint16_t float_to_half(float value) {
  std::uint32_t f;
  std::memcpy(&f, &value, 4);
  const std::uint16_t sign = static_cast<std::uint16_t>((f >> 16) & 0x8000u);
  const std::uint32_t abs = f & 0x7fffffffu;
  if (abs >= 0x7f800000u)  // inf or nan (keep nan quiet)
    return sign | (abs > 0x7f800000u ? 0x7e00u : 0x7c00u);
  if (abs >= 0x477ff000u) return sign | 0x7c00u;  // rounds above 65504: infinity
  if (abs < 0x38800000u) {                         // below the smallest normal half
    if (abs < 0x33000000u) return sign;            // below half the smallest subnormal
    const std::uint32_t exp = abs >> 23;
    const std::uint32_t mant = (abs & 0x7fffffu) | 0x800000u;
    const std::uint32_t shift = 126 - exp;  // 14..24 (value = mant * 2^(exp-150))
    std::uint32_t half = mant >> shift;
    const std::uint32_t rem = mant & ((1u << shift) - 1);
    const std::uint32_t halfway = 1u << (shift - 1);
    if (rem > halfway || (rem == halfway && (half & 1u))) ++half;
    return sign | static_cast<std::uint16_t>(half);
  }
  std::uint32_t half = ((abs >> 13) - (112u << 10));
  const std::uint32_t rem = abs & 0x1fffu;
  if (rem > 0x1000u || (rem == 0x1000u && (half & 1u))) ++half;
  return sign | static_cast<std::uint16_t>(half);
}

File::File(const std::filesystem::path& path) : path_(path) {
  const std::string label = path_label(path);
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) fail(label, "", std::string("cannot open: ") + std::strerror(errno));
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    const int err = errno;
    ::close(fd);
    fail(label, "", std::string("cannot stat: ") + std::strerror(err));
  }
  if (!S_ISREG(st.st_mode)) {
    ::close(fd);
    fail(label, "", "not a regular file");
  }
  const auto size = static_cast<std::size_t>(st.st_size);
  if (size < 8) {
    ::close(fd);
    fail(label, "", "file of " + std::to_string(size) +
                        " bytes is too short for a safetensors header length (8 bytes)");
  }
  auto mapping = std::make_shared<Mapping>();
  void* address = ::mmap(nullptr, size, PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, 0);
  const int err = errno;
  ::close(fd);  // the mapping keeps the file contents reachable
  if (address == MAP_FAILED) fail(label, "", std::string("cannot mmap: ") + std::strerror(err));
  mapping->address = address;
  mapping->size = size;
  storage_ = mapping;
  parse(static_cast<const std::byte*>(address), size);
}

File File::from_bytes(std::string bytes, const std::string& label) {
  File file;
  file.path_ = label;
  auto owned = std::make_shared<std::string>(std::move(bytes));
  file.storage_ = owned;
  file.parse(reinterpret_cast<const std::byte*>(owned->data()), owned->size());
  return file;
}

void File::parse(const std::byte* bytes, std::size_t size) {
  const std::string label = path_label(path_);
  if (size < 8)
    fail(label, "", "file of " + std::to_string(size) +
                        " bytes is too short for a safetensors header length (8 bytes)");
  std::uint64_t header_len = 0;
  std::memcpy(&header_len, bytes, 8);
  if (header_len > kMaxHeaderBytes)
    fail(label, "header", "length " + std::to_string(header_len) + " exceeds the limit of " +
                              std::to_string(kMaxHeaderBytes) + " bytes");
  if (header_len > size - 8)
    fail(label, "header", "length " + std::to_string(header_len) + " is larger than the " +
                              std::to_string(size - 8) + " bytes after the length field");
  if (header_len < 2) fail(label, "header", "length " + std::to_string(header_len) + " is too short");
  const std::string_view text(reinterpret_cast<const char*>(bytes + 8), header_len);
  if (text.front() != '{') fail(label, "header", "does not start with '{'");

  // Duplicate names would silently shadow each other in a JSON object: catch them while parsing.
  std::set<std::string> seen;
  std::string duplicate;
  const json::parser_callback_t on_event = [&](int depth, json::parse_event_t event, json& parsed) {
    if (depth == 1 && event == json::parse_event_t::key && duplicate.empty()) {
      const auto key = parsed.get<std::string>();
      if (!seen.insert(key).second) duplicate = key;
    }
    return true;
  };
  json header;
  try {
    header = json::parse(text.begin(), text.end(), on_event);
  } catch (const json::exception& e) {
    fail(label, "header", std::string("invalid JSON: ") + e.what());
  }
  if (!duplicate.empty()) fail(label, duplicate, "appears twice in the header");
  if (!header.is_object()) fail(label, "header", "is not a JSON object");

  const std::byte* data = bytes + 8 + header_len;
  const std::uint64_t data_size = size - 8 - header_len;

  struct Span {
    std::uint64_t begin, end;
    std::size_t index;
  };
  std::vector<Span> spans;
  for (const auto& [name, entry] : header.items()) {
    if (name == kMetadataKey) {
      if (!entry.is_object()) fail(label, name, "must be an object of strings");
      for (const auto& [key, value] : entry.items()) {
        if (!value.is_string()) fail(label, std::string(kMetadataKey) + "." + key, "is not a string");
        metadata_[key] = value.get<std::string>();
      }
      continue;
    }
    if (!entry.is_object()) fail(label, name, "entry is not an object");
    for (const auto& [key, value] : entry.items()) {
      (void)value;
      if (key != "dtype" && key != "shape" && key != "data_offsets")
        fail(label, name, "unknown field '" + key + "'");
    }
    TensorView view;
    view.name = name;

    const auto dt = entry.find("dtype");
    if (dt == entry.end() || !dt->is_string()) fail(label, name, "missing string field 'dtype'");
    const auto dtype = parse_dtype(dt->get<std::string>());
    if (!dtype) fail(label, name, "unknown dtype '" + dt->get<std::string>() + "'");
    view.dtype = *dtype;

    const auto sh = entry.find("shape");
    if (sh == entry.end() || !sh->is_array()) fail(label, name, "missing array field 'shape'");
    for (const auto& d : *sh) {
      if (!d.is_number_unsigned() ||
          d.get<std::uint64_t>() > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()))
        fail(label, name, "shape " + sh->dump() + " has an entry that is not a non-negative integer");
      view.shape.push_back(static_cast<std::int64_t>(d.get<std::uint64_t>()));
    }

    const auto off = entry.find("data_offsets");
    if (off == entry.end() || !off->is_array() || off->size() != 2 || !(*off)[0].is_number_unsigned() ||
        !(*off)[1].is_number_unsigned())
      fail(label, name, "'data_offsets' must be two non-negative integers");
    const auto begin = (*off)[0].get<std::uint64_t>();
    const auto end = (*off)[1].get<std::uint64_t>();
    if (begin > end)
      fail(label, name, "data_offsets [" + std::to_string(begin) + ", " + std::to_string(end) +
                            "] end before they begin");
    if (end > data_size)
      fail(label, name, "data_offsets [" + std::to_string(begin) + ", " + std::to_string(end) +
                            "] lie outside the " + std::to_string(data_size) + " data bytes");
    const auto expected = byte_count(view.shape, dtype_size(view.dtype));
    if (!expected)
      fail(label, name, "shape " + shape_text(view.shape) + " overflows the byte count");
    if (*expected != end - begin)
      fail(label, name, "shape " + shape_text(view.shape) + " of " + std::string(dtype_name(view.dtype)) +
                            " needs " + std::to_string(*expected) + " bytes but data_offsets span " +
                            std::to_string(end - begin));
    view.data = data + begin;
    view.size = static_cast<std::size_t>(end - begin);
    spans.push_back({begin, end, tensors_.size()});
    tensors_.push_back(std::move(view));
  }

  // The tensors must tile the data exactly: no overlap, no gap, nothing after the last one (as the
  // reference reader demands), so that each byte belongs to exactly one tensor.
  std::stable_sort(spans.begin(), spans.end(), [](const Span& a, const Span& b) {
    return a.begin != b.begin ? a.begin < b.begin : a.end < b.end;
  });
  std::uint64_t cursor = 0;
  const std::string* previous = nullptr;
  for (const Span& s : spans) {
    const std::string& name = tensors_[s.index].name;
    if (s.begin < cursor)
      fail(label, name, "data_offsets [" + std::to_string(s.begin) + ", " + std::to_string(s.end) +
                            "] overlap tensor '" + *previous + "' (ends at " +
                            std::to_string(cursor) + ")");
    if (s.begin > cursor)
      fail(label, name, "data_offsets begin at " + std::to_string(s.begin) +
                            " leaving a gap after byte " + std::to_string(cursor));
    cursor = s.end;
    previous = &name;
  }
  if (cursor != data_size)
    fail(label, "data", std::to_string(data_size - cursor) +
                            " trailing bytes are not covered by any tensor");

  std::vector<TensorView> ordered;
  ordered.reserve(tensors_.size());
  for (const Span& s : spans) ordered.push_back(std::move(tensors_[s.index]));
  tensors_ = std::move(ordered);
  for (std::size_t i = 0; i < tensors_.size(); ++i) index_.emplace(tensors_[i].name, i);
}

const TensorView* File::find(std::string_view name) const {
  const auto it = index_.find(name);
  return it == index_.end() ? nullptr : &tensors_[it->second];
}

const TensorView& File::at(std::string_view name) const {
  if (const TensorView* v = find(name)) return *v;
  fail(path_label(path_), std::string(name), "no such tensor");
}

std::vector<std::string> File::names() const {
  std::vector<std::string> out;
  out.reserve(index_.size());
  for (const auto& [name, i] : index_) out.push_back(name);
  return out;
}

void Writer::add(const std::string& name, Dtype dtype, std::vector<std::int64_t> shape,
                 const void* data, std::size_t size, std::shared_ptr<const void> keep_alive) {
  if (name.empty()) throw Error("safetensors writer: empty tensor name");
  if (name == kMetadataKey) fail("safetensors writer", name, "is reserved for the metadata");
  for (const Entry& e : entries_)
    if (e.name == name) fail("safetensors writer", name, "added twice");
  for (std::int64_t d : shape)
    if (d < 0) fail("safetensors writer", name, "negative dimension in shape " + shape_text(shape));
  const auto expected = byte_count(shape, dtype_size(dtype));
  if (!expected || *expected != size)
    fail("safetensors writer", name,
         "shape " + shape_text(shape) + " of " + std::string(dtype_name(dtype)) + " does not match " +
             std::to_string(size) + " bytes");
  if (size != 0 && data == nullptr) fail("safetensors writer", name, "null data");
  entries_.push_back({name, dtype, std::move(shape), data, size, std::move(keep_alive)});
}

void Writer::add_copy(const std::string& name, Dtype dtype, std::vector<std::int64_t> shape,
                      const void* data, std::size_t size) {
  auto owned = std::make_shared<std::vector<std::byte>>(size);
  if (size) std::memcpy(owned->data(), data, size);
  add(name, dtype, std::move(shape), owned->data(), size, owned);
}

void Writer::set_metadata(const std::string& key, const std::string& value) {
  metadata_[key] = value;
}

namespace {
// Largest elements first, then by name, so every tensor starts aligned to its element size
// (the header is padded to a multiple of 8).
template <typename E>
std::vector<const E*> write_order(const std::vector<E>& entries) {
  std::vector<const E*> order;
  for (const E& e : entries) order.push_back(&e);
  std::sort(order.begin(), order.end(), [](const E* a, const E* b) {
    const auto sa = dtype_size(a->dtype), sb = dtype_size(b->dtype);
    return sa != sb ? sa > sb : a->name < b->name;
  });
  return order;
}
}  // namespace

std::string Writer::header() const {
  json header = json::object();
  if (!metadata_.empty()) header[std::string(kMetadataKey)] = metadata_;
  std::uint64_t offset = 0;
  for (const Entry* e : write_order(entries_)) {
    header[e->name] = {{"dtype", std::string(dtype_name(e->dtype))},
                       {"shape", e->shape},
                       {"data_offsets", {offset, offset + e->size}}};
    offset += e->size;
  }
  std::string text = header.dump();
  text.append((8 - text.size() % 8) % 8, ' ');
  return text;
}

std::string Writer::serialize() const {
  const std::string head = header();
  std::string out;
  const std::uint64_t len = head.size();
  out.append(reinterpret_cast<const char*>(&len), 8);
  out += head;
  for (const Entry* e : write_order(entries_))
    out.append(static_cast<const char*>(e->data), e->size);
  return out;
}

void Writer::write(const std::filesystem::path& path) const {
  const std::string head = header();
  const std::uint64_t len = head.size();
  AtomicFile file(path);
  file.write(&len, 8);
  file.write(head);
  for (const Entry* e : write_order(entries_))
    if (e->size) file.write(e->data, e->size);
  file.commit();
}

}  // namespace t2m::safetensors
