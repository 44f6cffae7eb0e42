// The gzip side of read_bvh. Mutating compressed bytes rarely yields a valid stream, so the
// input's first byte picks a mode: 0 = the rest is BVH text, compressed here; 1 = the same,
// then truncated at a point given by the second byte; 3 = the rest is BVH text followed by
// kBombPadding of spaces, run-length compressed here (a gzip bomb: ~1000:1, past read_bvh's cap);
// anything else = the rest is used as the file's bytes as they are (corrupt streams, trailing
// garbage, concatenated members).
#include <algorithm>
#include <cstdint>
#include <string>

#include <zlib.h>

#include "fuzz/fuzz_input.h"
#include "skeleton/bvh.h"
#include "skeleton/error.h"

namespace {

constexpr std::size_t kBombPadding = std::size_t{24} << 20;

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

// `data` then `padding` spaces as one gzip stream, fed in chunks (the padding is never in memory).
std::string gzip_bomb(const std::uint8_t* data, std::size_t size, std::size_t padding) {
  z_stream z{};
  if (deflateInit2(&z, 9, Z_DEFLATED, 15 + 16, 9, Z_RLE) != Z_OK) __builtin_trap();  // RLE: fast, same ratio
  const std::string spaces(1 << 20, ' ');
  std::string out;
  char buf[1 << 16];
  auto feed = [&](const void* p, std::size_t n, int flush) {
    z.next_in = static_cast<Bytef*>(const_cast<void*>(p));
    z.avail_in = static_cast<uInt>(n);
    do {
      z.next_out = reinterpret_cast<Bytef*>(buf);
      z.avail_out = sizeof buf;
      if (deflate(&z, flush) == Z_STREAM_ERROR) __builtin_trap();
      out.append(buf, sizeof buf - z.avail_out);
    } while (z.avail_out == 0);
  };
  feed(data, size, Z_NO_FLUSH);
  for (std::size_t left = padding; left > 0;) {
    const std::size_t n = std::min(left, spaces.size());
    left -= n;
    feed(spaces.data(), n, left ? Z_NO_FLUSH : Z_FINISH);
  }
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
  } else if (data[0] == 3) {
    bytes = gzip_bomb(data + 1, size - 1, kBombPadding);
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
