// The gzip side of read_bvh. Mutating compressed bytes rarely yields a valid stream, so the
// input's first byte picks a mode: 0 = the rest is BVH text, compressed here; 1 = the same,
// then truncated at a point given by the second byte; anything else = the rest is used as the
// file's bytes as they are (corrupt streams, trailing garbage, concatenated members).
#include <cstdint>
#include <string>

#include <zlib.h>

#include "fuzz/fuzz_input.h"
#include "skeleton/bvh.h"
#include "skeleton/error.h"

namespace {

std::string gzip(const std::uint8_t* data, std::size_t size) {
  z_stream z{};
  // 15 + 16: zlib writes a gzip header and trailer.
  if (deflateInit2(&z, 6, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY) != Z_OK) __builtin_trap();
  std::string out(deflateBound(&z, static_cast<uLong>(size)) + 32, '\0');
  z.next_in = const_cast<Bytef*>(data);
  z.avail_in = static_cast<uInt>(size);
  z.next_out = reinterpret_cast<Bytef*>(out.data());
  z.avail_out = static_cast<uInt>(out.size());
  if (deflate(&z, Z_FINISH) != Z_STREAM_END) __builtin_trap();
  out.resize(z.total_out);
  deflateEnd(&z);
  return out;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  std::string bytes;
  if (data[0] == 0) {
    bytes = gzip(data + 1, size - 1);
  } else if (data[0] == 1 && size >= 2) {
    bytes = gzip(data + 2, size - 2);
    bytes.resize(bytes.size() * data[1] / 256);
  } else {
    bytes.assign(reinterpret_cast<const char*>(data + 1), size - 1);
  }
  const auto path = t2m::fuzz::write_input("input.bvh.gz", bytes);
  try {
    t2m::read_bvh(path);
  } catch (const t2m::Error&) {
  }
  return 0;
}
