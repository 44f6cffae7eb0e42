#include "skeleton/npy.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include <sys/stat.h>

#include "skeleton/atomic_file.h"
#include "skeleton/error.h"

// The data bytes are copied as they are: the host must be little-endian like the files.
#if !defined(__BYTE_ORDER__) || __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#error "npy.cpp assumes a little-endian host"
#endif

namespace t2m {
namespace {

constexpr char kMagic[] = "\x93NUMPY";
constexpr std::size_t kMagicLen = 6;
// numpy itself refuses headers above 10 kB by default; 1 MiB leaves room for any sane shape and
// stops a garbled length from making us read a huge "header".
constexpr std::uint64_t kMaxHeaderLen = 1u << 20;
constexpr std::size_t kHeaderAlign = 64;  // numpy >= 1.23 aligns the data to 64 bytes

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};
using FilePtr = std::unique_ptr<std::FILE, FileCloser>;

std::string shape_text(const std::vector<std::size_t>& shape) {
  std::string s = "(";
  for (std::size_t i = 0; i < shape.size(); ++i) {
    if (i) s += ", ";
    s += std::to_string(shape[i]);
  }
  if (shape.size() == 1) s += ",";
  return s + ")";
}

// Parser for the header's Python dict literal, e.g.
// {'descr': '<f4', 'fortran_order': False, 'shape': (170, 22, 3), }
class HeaderParser {
 public:
  HeaderParser(const std::string& path, std::string_view text) : path_(path), s_(text) {}

  struct Result {
    std::string descr;
    bool fortran_order = false;
    std::vector<std::size_t> shape;
  };

  Result parse() {
    Result r;
    bool have_descr = false, have_order = false, have_shape = false;
    skip_ws();
    expect('{');
    while (true) {
      skip_ws();
      if (peek() == '}') {
        ++i_;
        break;
      }
      std::string key = parse_string();
      skip_ws();
      expect(':');
      skip_ws();
      if (key == "descr") {
        if (peek() != '\'' && peek() != '"')
          bad("descr", "is not a plain type string (structured dtypes are not supported)");
        r.descr = parse_string();
        have_descr = true;
      } else if (key == "fortran_order") {
        r.fortran_order = parse_bool();
        have_order = true;
      } else if (key == "shape") {
        r.shape = parse_shape();
        have_shape = true;
      } else {
        bad("header", "unexpected key '" + key + "'");
      }
      skip_ws();
      if (peek() == ',') {
        ++i_;
      } else if (peek() != '}') {
        bad("header", "expected ',' or '}' at offset " + std::to_string(i_));
      }
    }
    // Only padding may follow the dict.
    for (; i_ < s_.size(); ++i_)
      if (s_[i_] != ' ' && s_[i_] != '\n' && s_[i_] != '\t' && s_[i_] != '\r' && s_[i_] != '\0')
        bad("header", "unexpected text after the dict");
    if (!have_descr) bad("header", "missing 'descr'");
    if (!have_order) bad("header", "missing 'fortran_order'");
    if (!have_shape) bad("header", "missing 'shape'");
    return r;
  }

 private:
  [[noreturn]] void bad(const std::string& field, const std::string& problem) const {
    fail(path_, field, problem + " (garbled .npy header?)");
  }
  char peek() const { return i_ < s_.size() ? s_[i_] : '\0'; }
  void skip_ws() {
    while (i_ < s_.size() && (s_[i_] == ' ' || s_[i_] == '\t' || s_[i_] == '\n' || s_[i_] == '\r')) ++i_;
  }
  void expect(char c) {
    if (peek() != c) bad("header", std::string("expected '") + c + "' at offset " + std::to_string(i_));
    ++i_;
  }
  std::string parse_string() {
    char q = peek();
    if (q != '\'' && q != '"') bad("header", "expected a quoted key or string at offset " + std::to_string(i_));
    ++i_;
    std::size_t start = i_;
    while (i_ < s_.size() && s_[i_] != q) ++i_;
    if (i_ >= s_.size()) bad("header", "unterminated string");
    std::string out(s_.substr(start, i_ - start));
    ++i_;
    return out;
  }
  bool parse_bool() {
    if (s_.substr(i_, 4) == "True") {
      i_ += 4;
      return true;
    }
    if (s_.substr(i_, 5) == "False") {
      i_ += 5;
      return false;
    }
    bad("fortran_order", "is neither True nor False");
  }
  std::vector<std::size_t> parse_shape() {
    std::vector<std::size_t> shape;
    expect('(');
    while (true) {
      skip_ws();
      if (peek() == ')') {
        ++i_;
        return shape;
      }
      std::uint64_t v = 0;
      std::size_t start = i_;
      while (i_ < s_.size() && s_[i_] >= '0' && s_[i_] <= '9') {
        const std::uint64_t d = static_cast<std::uint64_t>(s_[i_] - '0');
        if (v > (std::numeric_limits<std::uint64_t>::max() - d) / 10) bad("shape", "dimension overflows");
        v = v * 10 + d;
        ++i_;
      }
      if (i_ == start) bad("shape", "expected a non-negative integer at offset " + std::to_string(i_));
      // 'L' suffix: Python 2 long literals in very old files.
      if (peek() == 'L') ++i_;
      shape.push_back(static_cast<std::size_t>(v));
      skip_ws();
      if (peek() == ',') {
        ++i_;
      } else if (peek() != ')') {
        bad("shape", "expected ',' or ')' at offset " + std::to_string(i_));
      }
    }
  }

  const std::string& path_;
  std::string_view s_;
  std::size_t i_ = 0;
};

// An opened .npy positioned at the first data byte, with its header validated against the file size.
struct NpyReader {
  std::string path;
  FilePtr file;
  std::vector<std::size_t> shape;
  NpyDtype dtype = NpyDtype::F4;
  std::size_t count = 0;  // number of elements

  explicit NpyReader(const std::filesystem::path& p) : path(p.string()) {
    file.reset(std::fopen(path.c_str(), "rb"));
    if (!file) fail(path, "", std::string("cannot open: ") + std::strerror(errno));
    struct stat st {};
    if (::fstat(::fileno(file.get()), &st) != 0) fail(path, "", std::string("cannot stat: ") + std::strerror(errno));
    if (!S_ISREG(st.st_mode)) fail(path, "", "not a regular file");
    const std::uint64_t file_size = static_cast<std::uint64_t>(st.st_size);

    unsigned char pre[12] = {};
    const std::size_t got = std::fread(pre, 1, sizeof pre, file.get());
    if (got < 10) fail(path, "header", "file too short for a .npy header (" + std::to_string(file_size) + " bytes)");
    if (std::memcmp(pre, kMagic, kMagicLen) != 0) fail(path, "header", "not a .npy file (bad magic string)");
    const int major = pre[6], minor = pre[7];
    if ((major != 1 && major != 2 && major != 3) || minor != 0)
      fail(path, "version", "unsupported .npy format version " + std::to_string(major) + "." + std::to_string(minor));
    std::uint64_t prefix = 0, header_len = 0;
    if (major == 1) {
      prefix = 10;
      header_len = static_cast<std::uint64_t>(pre[8]) | (static_cast<std::uint64_t>(pre[9]) << 8);
    } else {
      if (got < 12) fail(path, "header", "file too short for a version 2/3 .npy header");
      prefix = 12;
      header_len = static_cast<std::uint64_t>(pre[8]) | (static_cast<std::uint64_t>(pre[9]) << 8) |
                   (static_cast<std::uint64_t>(pre[10]) << 16) | (static_cast<std::uint64_t>(pre[11]) << 24);
    }
    if (header_len > kMaxHeaderLen)
      fail(path, "header", "implausible header length " + std::to_string(header_len) + " (garbled .npy header?)");
    if (prefix + header_len > file_size)
      fail(path, "header", "truncated: header claims " + std::to_string(header_len) + " bytes but the file has " +
                               std::to_string(file_size) + " bytes in total");

    std::string header(static_cast<std::size_t>(header_len), '\0');
    if (std::fseek(file.get(), static_cast<long>(prefix), SEEK_SET) != 0 ||
        std::fread(header.data(), 1, header.size(), file.get()) != header.size())
      fail(path, "header", "read error");
    if (header.empty() || header.back() != '\n')
      fail(path, "header", "does not end with a newline (garbled .npy header?)");

    HeaderParser::Result h = HeaderParser(path, header).parse();
    std::size_t item = 0;
    if (h.descr == "<f4") {
      dtype = NpyDtype::F4;
      item = 4;
    } else if (h.descr == "<f8") {
      dtype = NpyDtype::F8;
      item = 8;
    } else if (h.descr == ">f4" || h.descr == ">f8") {
      fail(path, "descr", "big-endian data ('" + h.descr + "') is not supported; use '<f4' or '<f8'");
    } else {
      fail(path, "descr", "unsupported dtype '" + h.descr + "' (only '<f4' and '<f8' are read)");
    }
    if (h.fortran_order) fail(path, "fortran_order", "Fortran-order arrays are not supported (C order only)");

    std::uint64_t n = 1;
    for (std::size_t d : h.shape) {
      if (d != 0 && n > std::numeric_limits<std::uint64_t>::max() / 8 / d)
        fail(path, "shape", shape_text(h.shape) + " is too large");
      n *= d;
    }
    const std::uint64_t data_bytes = n * item;
    const std::uint64_t available = file_size - prefix - header_len;
    if (data_bytes > available)
      fail(path, "data", "truncated: shape " + shape_text(h.shape) + " of '" + h.descr + "' needs " +
                             std::to_string(data_bytes) + " bytes but the file holds " + std::to_string(available));
    if (data_bytes < available)
      fail(path, "data", "file has " + std::to_string(available - data_bytes) + " bytes beyond the shape " +
                             shape_text(h.shape) + " of '" + h.descr + "'");
    if (n > std::numeric_limits<std::size_t>::max() / 8) fail(path, "shape", "too large for this machine");
    shape = std::move(h.shape);
    count = static_cast<std::size_t>(n);
  }

  void read_raw(void* dst, std::size_t bytes) {
    if (bytes && std::fread(dst, 1, bytes, file.get()) != bytes) fail(path, "data", "read error (file changed?)");
  }

  // Reads all elements as float into dst (count floats), narrowing float64 in chunks.
  void read_floats(float* dst) {
    if (dtype == NpyDtype::F4) {
      read_raw(dst, count * sizeof(float));
      return;
    }
    constexpr std::size_t kChunk = 4096;
    double buf[kChunk];
    for (std::size_t done = 0; done < count;) {
      const std::size_t k = std::min(kChunk, count - done);
      read_raw(buf, k * sizeof(double));
      for (std::size_t i = 0; i < k; ++i) dst[done + i] = static_cast<float>(buf[i]);
      done += k;
    }
  }
};

std::string header_dict(const char* descr, const std::vector<std::size_t>& shape) {
  return std::string("{'descr': '") + descr + "', 'fortran_order': False, 'shape': " + shape_text(shape) + ", }";
}

void write_npy_bytes(const std::filesystem::path& path, const char* descr, const void* data, std::size_t item,
                     const std::vector<std::size_t>& shape) {
  std::size_t n = 1;
  for (std::size_t d : shape) {
    if (d != 0 && n > std::numeric_limits<std::size_t>::max() / 8 / d)
      fail(path.string(), "shape", shape_text(shape) + " is too large");
    n *= d;
  }
  if (n && !data) fail(path.string(), "data", "null data pointer");
  std::string dict = header_dict(descr, shape);
  // Version 1.0 holds a 16-bit header length; only huge shapes need 2.0.
  const bool v2 = dict.size() + 1 + 10 + kHeaderAlign > 0xFFFF;
  const std::size_t prefix = v2 ? 12 : 10;
  std::size_t total = prefix + dict.size() + 1;
  const std::size_t padded = (total + kHeaderAlign - 1) / kHeaderAlign * kHeaderAlign;
  dict.append(padded - total, ' ');
  dict.push_back('\n');
  const std::size_t header_len = dict.size();

  std::string pre(kMagic, kMagicLen);
  pre.push_back(static_cast<char>(v2 ? 2 : 1));
  pre.push_back('\0');
  pre.push_back(static_cast<char>(header_len & 0xFF));
  pre.push_back(static_cast<char>((header_len >> 8) & 0xFF));
  if (v2) {
    pre.push_back(static_cast<char>((header_len >> 16) & 0xFF));
    pre.push_back(static_cast<char>((header_len >> 24) & 0xFF));
  }
  AtomicFile out(path);
  out.write(pre);
  out.write(dict);
  out.write(data, n * item);
  out.commit();
}

template <typename T>
std::optional<std::size_t> first_non_finite(const T* v, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i)
    if (!std::isfinite(v[i])) return i;
  return std::nullopt;
}

std::string non_finite_name(float v) { return std::isnan(v) ? "NaN" : "inf"; }

int checked_int(const std::string& path, const char* what, std::size_t v) {
  if (v > static_cast<std::size_t>(std::numeric_limits<int>::max()))
    fail(path, "shape", std::string(what) + " " + std::to_string(v) + " is too large");
  return static_cast<int>(v);
}

}  // namespace

std::vector<float> NpyArray::as_float() const {
  if (dtype == NpyDtype::F4) return f4;
  std::vector<float> out(f8.size());
  for (std::size_t i = 0; i < f8.size(); ++i) out[i] = static_cast<float>(f8[i]);
  return out;
}

std::vector<double> NpyArray::as_double() const {
  if (dtype == NpyDtype::F8) return f8;
  return std::vector<double>(f4.begin(), f4.end());
}

NpyArray read_npy(const std::filesystem::path& path) {
  NpyReader r(path);
  NpyArray a;
  a.shape = r.shape;
  a.dtype = r.dtype;
  if (r.dtype == NpyDtype::F4) {
    a.f4.resize(r.count);
    r.read_raw(a.f4.data(), r.count * sizeof(float));
  } else {
    a.f8.resize(r.count);
    r.read_raw(a.f8.data(), r.count * sizeof(double));
  }
  return a;
}

void write_npy(const std::filesystem::path& path, const float* data, const std::vector<std::size_t>& shape) {
  write_npy_bytes(path, "<f4", data, sizeof(float), shape);
}

void write_npy(const std::filesystem::path& path, const double* data, const std::vector<std::size_t>& shape) {
  write_npy_bytes(path, "<f8", data, sizeof(double), shape);
}

static_assert(sizeof(glm::vec3) == 3 * sizeof(float), "glm::vec3 must be tightly packed");

JointMotion read_joints_npy(const std::filesystem::path& path) {
  NpyReader r(path);
  if (r.shape.size() != 3 || r.shape[2] != 3)
    fail(r.path, "shape", "expected (frames, joints, 3) joint positions, got " + shape_text(r.shape));
  if (r.shape[0] == 0 || r.shape[1] == 0) fail(r.path, "shape", "empty motion " + shape_text(r.shape));
  JointMotion m(checked_int(r.path, "frames", r.shape[0]), checked_int(r.path, "joints", r.shape[1]));
  float* dst = &m.positions[0].x;
  r.read_floats(dst);
  if (auto bad = first_non_finite(dst, r.count)) {
    const std::size_t e = *bad / 3;
    fail(r.path, "data",
         non_finite_name(dst[*bad]) + " at frame " + std::to_string(e / m.num_joints) + ", joint " +
             std::to_string(e % m.num_joints));
  }
  return m;
}

FeatureMotion read_features_npy(const std::filesystem::path& path) {
  NpyReader r(path);
  if (r.shape.size() != 2) fail(r.path, "shape", "expected (frames, dim) features, got " + shape_text(r.shape));
  if (r.shape[0] == 0 || r.shape[1] == 0) fail(r.path, "shape", "empty motion " + shape_text(r.shape));
  FeatureMotion m(checked_int(r.path, "frames", r.shape[0]), checked_int(r.path, "dim", r.shape[1]));
  r.read_floats(m.values.data());
  if (auto bad = first_non_finite(m.values.data(), r.count)) {
    fail(r.path, "data",
         non_finite_name(m.values[*bad]) + " at frame " + std::to_string(*bad / m.dim) + ", dim " +
             std::to_string(*bad % m.dim));
  }
  return m;
}

void write_joints_npy(const std::filesystem::path& path, const JointMotion& m) {
  if (m.num_frames < 0 || m.num_joints < 0 ||
      m.positions.size() != static_cast<std::size_t>(m.num_frames) * static_cast<std::size_t>(m.num_joints))
    fail(path.string(), "motion", "positions hold " + std::to_string(m.positions.size()) + " joints, expected " +
                                      std::to_string(m.num_frames) + " frames x " + std::to_string(m.num_joints));
  const float* v = m.positions.empty() ? nullptr : &m.positions[0].x;
  if (auto bad = first_non_finite(v, m.positions.size() * 3)) {
    const std::size_t e = *bad / 3;
    fail(path.string(), "motion",
         non_finite_name(v[*bad]) + " at frame " + std::to_string(e / m.num_joints) + ", joint " +
             std::to_string(e % m.num_joints));
  }
  write_npy(path, v, {static_cast<std::size_t>(m.num_frames), static_cast<std::size_t>(m.num_joints), 3});
}

void write_features_npy(const std::filesystem::path& path, const FeatureMotion& m) {
  if (m.num_frames < 0 || m.dim < 0 ||
      m.values.size() != static_cast<std::size_t>(m.num_frames) * static_cast<std::size_t>(m.dim))
    fail(path.string(), "motion", "values hold " + std::to_string(m.values.size()) + " numbers, expected " +
                                      std::to_string(m.num_frames) + " frames x " + std::to_string(m.dim));
  if (auto bad = first_non_finite(m.values.data(), m.values.size())) {
    fail(path.string(), "motion",
         non_finite_name(m.values[*bad]) + " at frame " + std::to_string(*bad / m.dim) + ", dim " +
             std::to_string(*bad % m.dim));
  }
  write_npy(path, m.values.data(), {static_cast<std::size_t>(m.num_frames), static_cast<std::size_t>(m.dim)});
}

}  // namespace t2m
