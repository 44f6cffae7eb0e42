// model/safetensors: every malformed header is refused with a message naming the file and the
// tensor; then round trips (incl. F16) and the real fixture files.
#include "model/safetensors.h"

#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "shared_data.h"
#include "skeleton/error.h"

namespace st = t2m::safetensors;
namespace fs = std::filesystem;

namespace {

// 8-byte length + header text + data bytes, exactly as given (no validation).
std::string raw_file(const std::string& header, const std::string& data, std::uint64_t len_override = 0) {
  std::string out;
  const std::uint64_t len = len_override ? len_override : header.size();
  out.append(reinterpret_cast<const char*>(&len), 8);
  return out + header + data;
}

std::string error_of(const std::string& bytes) {
  try {
    st::File::from_bytes(bytes, "bad.safetensors");
  } catch (const t2m::Error& e) {
    return e.what();
  }
  return "";
}

class TempDir : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("t2m_safetensors_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

}  // namespace

struct BadCase {
  const char* what;
  std::string bytes;
  const char* expect;  // substring of the message (after "bad.safetensors: ")
};

TEST(SafetensorsBadInput, EveryMalformedHeaderIsAClearError) {
  const std::string f8(8, '\0');  // 8 data bytes
  const BadCase cases[] = {
      {"empty file", "", "too short"},
      {"short length", std::string(5, '\0'), "too short"},
      {"length larger than file", raw_file("{}", "", 1000), "header: length 1000 is larger than"},
      {"length above limit", raw_file("{}", "", st::kMaxHeaderBytes + 1), "exceeds the limit"},
      {"not json", raw_file("{nope", ""), "header: invalid JSON"},
      {"not an object", raw_file("[1,2]", ""), "does not start with '{'"},
      {"entry not object", raw_file(R"({"a":3})", ""), "a: entry is not an object"},
      {"missing dtype", raw_file(R"({"a":{"shape":[2],"data_offsets":[0,8]}})", f8),
       "a: missing string field 'dtype'"},
      {"unknown dtype", raw_file(R"({"w":{"dtype":"F128","shape":[2],"data_offsets":[0,8]}})", f8),
       "w: unknown dtype 'F128'"},
      {"unknown field", raw_file(R"({"w":{"dtype":"F32","shape":[2],"data_offsets":[0,8],"x":1}})", f8),
       "w: unknown field 'x'"},
      {"negative dim", raw_file(R"({"w":{"dtype":"F32","shape":[-2],"data_offsets":[0,8]}})", f8),
       "w: shape [-2] has an entry"},
      {"fractional dim", raw_file(R"({"w":{"dtype":"F32","shape":[2.5],"data_offsets":[0,8]}})", f8),
       "w: shape"},
      {"offsets not pair", raw_file(R"({"w":{"dtype":"F32","shape":[2],"data_offsets":[0]}})", f8),
       "w: 'data_offsets' must be two"},
      {"offsets reversed", raw_file(R"({"w":{"dtype":"F32","shape":[0],"data_offsets":[8,0]}})", f8),
       "w: data_offsets [8, 0] end before"},
      {"offsets outside data", raw_file(R"({"w":{"dtype":"F32","shape":[4],"data_offsets":[0,16]}})", f8),
       "w: data_offsets [0, 16] lie outside the 8 data bytes"},
      {"byte count mismatch", raw_file(R"({"w":{"dtype":"F64","shape":[2],"data_offsets":[0,8]}})", f8),
       "w: shape [2] of F64 needs 16 bytes but data_offsets span 8"},
      {"size overflow",
       raw_file(R"({"w":{"dtype":"F32","shape":[4294967296,4294967296],"data_offsets":[0,8]}})", f8),
       "w: shape [4294967296, 4294967296] overflows"},
      {"overlap",
       raw_file(R"({"a":{"dtype":"F32","shape":[2],"data_offsets":[0,8]},)"
                R"("b":{"dtype":"F32","shape":[1],"data_offsets":[4,8]}})",
                f8),
       "b: data_offsets [4, 8] overlap tensor 'a'"},
      {"unsorted overlap",
       raw_file(R"({"a":{"dtype":"F32","shape":[1],"data_offsets":[4,8]},)"
                R"("b":{"dtype":"I32","shape":[2],"data_offsets":[0,8]}})",
                f8),
       "a: data_offsets [4, 8] overlap tensor 'b'"},
      {"gap", raw_file(R"({"a":{"dtype":"F32","shape":[1],"data_offsets":[4,8]}})", f8),
       "a: data_offsets begin at 4 leaving a gap"},
      {"trailing bytes", raw_file(R"({"a":{"dtype":"F32","shape":[1],"data_offsets":[0,4]}})", f8),
       "data: 4 trailing bytes"},
      {"duplicate name",
       raw_file(R"({"a":{"dtype":"F32","shape":[1],"data_offsets":[0,4]},)"
                R"("a":{"dtype":"F32","shape":[1],"data_offsets":[4,8]}})",
                f8),
       "a: appears twice"},
      {"metadata not strings", raw_file(R"({"__metadata__":{"k":1}})", ""), "__metadata__.k: is not a string"},
      {"metadata not object", raw_file(R"({"__metadata__":[]})", ""), "__metadata__: must be an object"},
  };
  for (const BadCase& c : cases) {
    SCOPED_TRACE(c.what);
    const std::string message = error_of(c.bytes);
    EXPECT_EQ(message.rfind("bad.safetensors: ", 0), 0u) << message;
    EXPECT_NE(message.find(c.expect), std::string::npos) << message;
  }
}

TEST(SafetensorsBadInput, RandomCorruptionsAreRefusedOrReadConsistently) {
  // Byte flips, truncations and length edits of a valid file: each either fails with t2m::Error
  // or yields views that stay inside the buffer (checked under the sanitizer builds).
  st::Writer w;
  const float a[6] = {1, 2, 3, 4, 5, 6};
  const std::int64_t b[2] = {7, 8};
  w.add("alpha", st::Dtype::F32, {2, 3}, a, sizeof a);
  w.add("beta", st::Dtype::I64, {2}, b, sizeof b);
  w.set_metadata("k", "v");
  const std::string valid = w.serialize();
  std::mt19937 rng(12345);
  int refused = 0, accepted = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    std::string bytes = valid;
    const int kind = trial % 3;
    if (kind == 0) {
      for (int k = 0; k < 1 + static_cast<int>(rng() % 4); ++k)
        bytes[rng() % bytes.size()] = static_cast<char>(rng());
    } else if (kind == 1) {
      bytes.resize(rng() % bytes.size());
    } else {
      bytes[rng() % 8] = static_cast<char>(rng());
    }
    try {
      const st::File f = st::File::from_bytes(bytes, "fuzz");
      std::size_t total = 0;
      for (const auto& t : f.tensors()) {
        total += t.size;
        EXPECT_EQ(st::decode_f64(t).size(), static_cast<std::size_t>(t.numel())) << t.name;
      }
      EXPECT_LE(total, bytes.size());
      ++accepted;
    } catch (const t2m::Error&) {
      ++refused;
    }
  }
  EXPECT_GT(refused, 2000);
  EXPECT_GT(accepted, 0);  // e.g. flips inside tensor data or harmless header bytes
}

TEST_F(TempDir, MissingAndNonRegularFilesAreErrors) {
  EXPECT_THROW(st::File(dir_ / "absent.safetensors"), t2m::Error);
  try {
    st::File file(dir_);
    FAIL() << "a directory was accepted";
  } catch (const t2m::Error& e) {
    EXPECT_NE(std::string(e.what()).find("not a regular file"), std::string::npos) << e.what();
  }
}

TEST(SafetensorsBadInput, LookupOfAbsentTensorNamesFileAndTensor) {
  st::Writer w;
  const float x = 1.f;
  w.add("x", st::Dtype::F32, {}, &x, 4);
  const st::File file = st::File::from_bytes(w.serialize(), "mem.safetensors");
  EXPECT_EQ(file.find("y"), nullptr);
  try {
    file.at("y");
    FAIL();
  } catch (const t2m::Error& e) {
    EXPECT_STREQ(e.what(), "mem.safetensors: y: no such tensor");
  }
}

TEST(SafetensorsWriter, RefusesInconsistentEntries) {
  st::Writer w;
  const float x[2] = {1.f, 2.f};
  EXPECT_THROW(w.add("a", st::Dtype::F32, {3}, x, 8), t2m::Error);     // shape says 12 bytes
  EXPECT_THROW(w.add("a", st::Dtype::F32, {-1}, x, 8), t2m::Error);    // negative
  EXPECT_THROW(w.add("", st::Dtype::F32, {2}, x, 8), t2m::Error);      // no name
  EXPECT_THROW(w.add("__metadata__", st::Dtype::F32, {2}, x, 8), t2m::Error);
  w.add("a", st::Dtype::F32, {2}, x, 8);
  EXPECT_THROW(w.add("a", st::Dtype::F32, {2}, x, 8), t2m::Error);     // twice
}

TEST(SafetensorsHalf, ConversionsAtTheEdges) {
  struct Row {
    float value;
    std::uint16_t bits;
  };
  const Row rows[] = {
      {0.f, 0x0000},          {-0.f, 0x8000},        {1.f, 0x3c00},        {-2.f, 0xc000},
      {65504.f, 0x7bff},      {65520.f, 0x7c00},     {1e6f, 0x7c00},       {5.9604645e-8f, 0x0001},
      {6.097555e-5f, 0x03ff}, {6.1035156e-5f, 0x0400}, {2.9802322e-8f, 0x0000},  // tie to even: 0
      {1.0009766f, 0x3c01},   {1.00048828125f, 0x3c00},  // halfway between 1 and next: even
      {std::numeric_limits<float>::infinity(), 0x7c00},
  };
  for (const Row& r : rows) {
    SCOPED_TRACE(r.value);
    EXPECT_EQ(st::float_to_half(r.value), r.bits);
  }
  for (std::uint32_t h = 0; h < 0x10000; ++h) {
    const auto bits = static_cast<std::uint16_t>(h);
    const float f = st::half_to_float(bits);
    if (std::isnan(f)) {
      EXPECT_EQ(bits & 0x7c00, 0x7c00);
      continue;
    }
    ASSERT_EQ(st::float_to_half(f), bits) << "half 0x" << std::hex << h;
  }
  EXPECT_TRUE(std::isnan(st::half_to_float(st::float_to_half(std::nanf("")))));
}

TEST_F(TempDir, RoundTripOfEveryDtypeWithMetadata) {
  const double f64[3] = {1.5, -2.25, 1e300};
  const float f32[2][3] = {{1, 2, 3}, {-4.5f, 0.125f, 7}};
  std::uint16_t f16[4];
  const float f16_values[4] = {0.5f, -1.f, 65504.f, 3.0517578e-5f};
  for (int i = 0; i < 4; ++i) f16[i] = st::float_to_half(f16_values[i]);
  const std::int64_t i64[2] = {-(std::int64_t{1} << 40), 7};
  const std::int32_t i32[3] = {-1, 0, 123456};
  const std::uint8_t u8[1] = {200};

  st::Writer w;
  w.add("z.f32", st::Dtype::F32, {2, 3}, f32, sizeof f32);
  w.add("a.f16", st::Dtype::F16, {2, 2}, f16, sizeof f16);
  w.add("m.f64", st::Dtype::F64, {3}, f64, sizeof f64);
  w.add("i64", st::Dtype::I64, {2}, i64, sizeof i64);
  w.add_copy("i32", st::Dtype::I32, {3, 1}, i32, sizeof i32);
  w.add("u8", st::Dtype::U8, {1}, u8, 1);
  w.add("empty", st::Dtype::F32, {0, 5}, nullptr, 0);
  w.set_metadata("format", "pt");
  w.set_metadata("note", "round trip");
  const fs::path path = dir_ / "all.safetensors";
  w.write(path);

  const st::File file(path);
  EXPECT_EQ(file.metadata().at("format"), "pt");
  EXPECT_EQ(file.metadata().at("note"), "round trip");
  EXPECT_EQ(file.tensors().size(), 7u);
  EXPECT_EQ(file.names(), (std::vector<std::string>{"a.f16", "empty", "i32", "i64", "m.f64", "u8", "z.f32"}));

  const auto& vf32 = file.at("z.f32");
  EXPECT_EQ(vf32.dtype, st::Dtype::F32);
  EXPECT_EQ(vf32.shape, (std::vector<std::int64_t>{2, 3}));
  EXPECT_EQ(vf32.numel(), 6);
  EXPECT_EQ(std::memcmp(vf32.data, f32, sizeof f32), 0);
  EXPECT_EQ(st::decode_f32(vf32), (std::vector<float>{1, 2, 3, -4.5f, 0.125f, 7}));

  EXPECT_EQ(st::decode_f32(file.at("a.f16")),
            std::vector<float>(std::begin(f16_values), std::end(f16_values)));
  EXPECT_EQ(st::decode_f64(file.at("m.f64")), std::vector<double>(std::begin(f64), std::end(f64)));
  EXPECT_EQ(st::decode_i64(file.at("i64")), std::vector<std::int64_t>(std::begin(i64), std::end(i64)));
  EXPECT_EQ(st::decode_i64(file.at("i32")), (std::vector<std::int64_t>{-1, 0, 123456}));
  EXPECT_EQ(file.at("i32").shape, (std::vector<std::int64_t>{3, 1}));
  EXPECT_EQ(st::decode_i64(file.at("u8")), (std::vector<std::int64_t>{200}));
  EXPECT_THROW(st::decode_i64(file.at("m.f64")), t2m::Error);
  EXPECT_EQ(file.at("empty").size, 0u);
  EXPECT_EQ(file.at("empty").shape, (std::vector<std::int64_t>{0, 5}));

  // Larger elements first: every tensor is aligned to its element size in the file.
  for (const auto& t : file.tensors()) {
    const auto base = reinterpret_cast<std::uintptr_t>(file.tensors().front().data) & ~std::uintptr_t{4095};
    EXPECT_EQ((reinterpret_cast<std::uintptr_t>(t.data) - base) % st::dtype_size(t.dtype), 0u) << t.name;
  }

  // The in-memory serialisation is the same bytes as the file.
  std::ifstream in(path, std::ios::binary);
  const std::string on_disk((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(on_disk, w.serialize());
  std::uint64_t header_len = 0;
  std::memcpy(&header_len, on_disk.data(), 8);
  EXPECT_EQ(header_len % 8, 0u);
}

TEST_F(TempDir, EmptyWriterGivesAValidFile) {
  const fs::path path = dir_ / "empty.safetensors";
  st::Writer().write(path);
  const st::File file(path);
  EXPECT_TRUE(file.tensors().empty());
  EXPECT_TRUE(file.metadata().empty());
}

TEST_F(TempDir, UnwritableTargetIsAnError) {
  st::Writer w;
  EXPECT_THROW(w.write(dir_ / "no" / "such" / "dir" / "x.safetensors"), t2m::Error);
}

TEST(SafetensorsFixtures, OfficialFilesParse) {
  T2M_REQUIRE_SHARED("reference/fixtures/official_modules/weights.safetensors");
  const st::File weights(t2m::test::shared_path("reference/fixtures/official_modules/weights.safetensors"));
  const auto& pe = weights.at("seq_pri.positional_encoder.pe");
  EXPECT_EQ(pe.dtype, st::Dtype::F32);
  EXPECT_EQ(pe.shape, (std::vector<std::int64_t>{300, 26}));
  // pe[1, 0] = sin(1), pe[1, 1] = cos(1).
  const auto v = st::decode_f32(pe);
  EXPECT_NEAR(v[26 + 0], std::sin(1.0), 1e-6);
  EXPECT_NEAR(v[26 + 1], std::cos(1.0), 1e-6);

  const st::File cases(t2m::test::shared_path("reference/fixtures/official_modules/cases.safetensors"));
  EXPECT_EQ(st::decode_i64(cases.at("text.cap_lens")), (std::vector<std::int64_t>{7, 5, 2}));
  EXPECT_EQ(cases.at("metrics.fid").dtype, st::Dtype::F64);
}

// first_non_finite reads the stored bits: for each float dtype, the first infinity or NaN wherever it
// is (first, middle, last element, or none), the largest finite value and -0 not taken for one, and
// the integer dtypes never.
TEST(SafetensorsFinite, TheFirstNonFiniteElementOfEachFloatDtype) {
  const float inf = std::numeric_limits<float>::infinity(), nan = std::numeric_limits<float>::quiet_NaN();
  struct Case {
    std::vector<float> values;
    std::int64_t first;
  };
  const std::vector<Case> cases = {{{1.0f, -0.0f, 65504.0f, -65504.0f}, -1}, {{inf, 1.0f, nan}, 0},
                                   {{1.0f, 2.0f, -inf, 3.0f}, 2},          {{0.0f, 0.5f, nan}, 2},
                                   {{-inf}, 0},                            {{}, -1}};
  for (const Case& c : cases) {
    const auto n = static_cast<std::int64_t>(c.values.size());
    std::vector<std::uint16_t> f16, bf16;
    std::vector<double> f64;
    for (float v : c.values) {
      f16.push_back(st::float_to_half(v));
      std::uint32_t bits;
      std::memcpy(&bits, &v, 4);
      bf16.push_back(static_cast<std::uint16_t>(bits >> 16));
      f64.push_back(v);
    }
    st::Writer w;
    w.add_copy("f16", st::Dtype::F16, {n}, f16.data(), f16.size() * 2);
    w.add_copy("bf16", st::Dtype::BF16, {n}, bf16.data(), bf16.size() * 2);
    w.add_copy("f32", st::Dtype::F32, {n}, c.values.data(), c.values.size() * 4);
    w.add_copy("f64", st::Dtype::F64, {n}, f64.data(), f64.size() * 8);
    const std::int32_t ints[2] = {-1, 0x7F800000};  // an infinity's bits as an integer stay an integer
    w.add_copy("i32", st::Dtype::I32, {2}, ints, sizeof ints);
    const st::File file = st::File::from_bytes(w.serialize(), "finite");
    for (const char* name : {"f16", "bf16", "f32", "f64"}) EXPECT_EQ(st::first_non_finite(file.at(name)), c.first) << name;
    EXPECT_EQ(st::first_non_finite(file.at("i32")), -1);
  }
}
