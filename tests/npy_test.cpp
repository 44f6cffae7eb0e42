// skeleton/npy: invalid files first (each error must name the file and the problem), then
// round trips at the edges, then the real HumanML3D files.
#include "skeleton/npy.h"

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "expect_error.h"
#include <unistd.h>

#include "shared_data.h"
#include "skeleton/atomic_file.h"
#include "skeleton/error.h"

namespace fs = std::filesystem;

namespace {

class NpyTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("t2m_npy_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path file(const std::string& name, const std::string& bytes) {
    fs::path p = dir_ / name;
    t2m::write_file_atomic(p, bytes);
    return p;
  }
  fs::path dir_;
};

// A .npy of the given version with a raw header dict (padding and newline added here) and data.
std::string npy_bytes(int major, const std::string& dict, const std::string& data, int minor = 0) {
  std::string out("\x93NUMPY", 6);
  out.push_back(static_cast<char>(major));
  out.push_back(static_cast<char>(minor));
  std::string h = dict;
  const std::size_t prefix = major == 1 ? 10 : 12;
  while ((prefix + h.size() + 1) % 64) h.push_back(' ');
  h.push_back('\n');
  const std::uint32_t n = static_cast<std::uint32_t>(h.size());
  out.push_back(static_cast<char>(n & 0xFF));
  out.push_back(static_cast<char>((n >> 8) & 0xFF));
  if (major != 1) {
    out.push_back(static_cast<char>((n >> 16) & 0xFF));
    out.push_back(static_cast<char>((n >> 24) & 0xFF));
  }
  return out + h + data;
}

template <typename T>
std::string raw(const std::vector<T>& v) {
  return std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
}

std::string dict(const std::string& descr, const std::string& shape, const char* order = "False") {
  return "{'descr': '" + descr + "', 'fortran_order': " + order + ", 'shape': " + shape + ", }";
}

void expect_error(const std::function<void()>& fn, const fs::path& path, const std::string& problem) {
  t2m::test::expect_error_with(fn, {path.string(), problem});
}

// ---------------------------------------------------------------------------------------------
// Invalid inputs

TEST_F(NpyTest, MissingFile) {
  const fs::path p = dir_ / "absent.npy";
  expect_error([&] { t2m::read_npy(p); }, p, "cannot open");
}

TEST_F(NpyTest, InvalidFilesAreErrorsNamingFileAndProblem) {
  const std::string six_floats = raw(std::vector<float>(6, 1.0f));
  struct Case {
    const char* name;
    std::string bytes;
    const char* problem;
  };
  std::string bad_magic = npy_bytes(1, dict("<f4", "(2, 3)"), six_floats);
  bad_magic[1] = 'X';
  std::string huge_len = npy_bytes(2, dict("<f4", "(2, 3)"), six_floats);
  huge_len[11] = 0x7F;  // header length ~2 GB
  std::string beyond = npy_bytes(1, dict("<f4", "(2, 3)"), "");
  beyond.resize(60);  // header claims more bytes than the file has
  std::string no_newline = npy_bytes(1, dict("<f4", "(2, 3)"), six_floats);
  no_newline[no_newline.size() - six_floats.size() - 1] = ' ';
  const std::vector<Case> cases = {
      {"empty.npy", "", "too short"},
      {"short.npy", std::string("\x93NUM", 4), "too short"},
      {"magic.npy", bad_magic, "bad magic"},
      {"version4.npy", npy_bytes(4, dict("<f4", "(2, 3)"), six_floats), "version 4.0"},
      {"version1_1.npy", npy_bytes(1, dict("<f4", "(2, 3)"), six_floats, 1), "version 1.1"},
      {"huge_header.npy", huge_len, "implausible header length"},
      {"header_beyond_file.npy", beyond, "truncated: header claims"},
      {"no_newline.npy", no_newline, "newline"},
      {"truncated.npy", npy_bytes(1, dict("<f4", "(2, 3)"), six_floats.substr(0, 20)), "truncated: shape (2, 3)"},
      {"trailing.npy", npy_bytes(1, dict("<f4", "(2, 3)"), six_floats + "xxxx"), "4 bytes beyond the shape"},
      {"claims_more.npy", npy_bytes(1, dict("<f4", "(1000000000, 1000000000)"), six_floats), "truncated"},
      {"overflow_shape.npy", npy_bytes(1, dict("<f4", "(99999999999999999999,)"), six_floats), "overflows"},
      {"product_overflow.npy", npy_bytes(1, dict("<f4", "(4294967296, 4294967296, 4294967296)"), six_floats),
       "too large"},
      {"big_endian.npy", npy_bytes(1, dict(">f4", "(2, 3)"), six_floats), "big-endian"},
      {"int64.npy", npy_bytes(1, dict("<i8", "(3,)"), six_floats), "unsupported dtype '<i8'"},
      {"object.npy", npy_bytes(1, dict("|O", "(3,)"), six_floats), "unsupported dtype '|O'"},
      {"structured.npy", npy_bytes(1, "{'descr': [('a', '<f4')], 'fortran_order': False, 'shape': (3,), }", six_floats),
       "structured"},
      {"fortran.npy", npy_bytes(1, dict("<f4", "(2, 3)", "True"), six_floats), "Fortran-order"},
      {"not_a_dict.npy", npy_bytes(1, "hello", six_floats), "expected '{'"},
      {"unknown_key.npy", npy_bytes(1, "{'descr': '<f4', 'fortran_order': False, 'shape': (6,), 'x': 1}", six_floats),
       "unexpected key 'x'"},
      {"missing_shape.npy", npy_bytes(1, "{'descr': '<f4', 'fortran_order': False}", six_floats), "missing 'shape'"},
      {"bad_bool.npy", npy_bytes(1, dict("<f4", "(6,)", "Maybe"), six_floats), "neither True nor False"},
      {"bad_dim.npy", npy_bytes(1, dict("<f4", "(2, -3)"), six_floats), "non-negative integer"},
      {"unterminated.npy", npy_bytes(1, "{'descr: <f4", six_floats), "unterminated"},
      {"junk_after.npy", npy_bytes(1, dict("<f4", "(6,)") + " junk", six_floats), "after the dict"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const fs::path p = file(c.name, c.bytes);
    expect_error([&] { t2m::read_npy(p); }, p, c.problem);
  }
}

TEST_F(NpyTest, MotionReadersRejectWrongShapesAndNonFinite) {
  std::vector<float> v(2 * 4 * 3, 0.5f);
  const fs::path flat = file("flat.npy", npy_bytes(1, dict("<f4", "(24,)"), raw(v)));
  const fs::path two_d = file("twod.npy", npy_bytes(1, dict("<f4", "(8, 3)"), raw(v)));
  const fs::path not3 = file("not3.npy", npy_bytes(1, dict("<f4", "(2, 3, 4)"), raw(v)));
  const fs::path empty = file("empty.npy", npy_bytes(1, dict("<f4", "(0, 22, 3)"), ""));
  const fs::path empty_f = file("empty_f.npy", npy_bytes(1, dict("<f4", "(0, 263)"), ""));
  expect_error([&] { t2m::read_joints_npy(flat); }, flat, "expected (frames, joints, 3)");
  expect_error([&] { t2m::read_joints_npy(two_d); }, two_d, "got (8, 3)");
  expect_error([&] { t2m::read_joints_npy(not3); }, not3, "got (2, 3, 4)");
  expect_error([&] { t2m::read_joints_npy(empty); }, empty, "empty motion");
  expect_error([&] { t2m::read_features_npy(flat); }, flat, "expected (frames, dim)");
  expect_error([&] { t2m::read_features_npy(not3); }, not3, "got (2, 3, 4)");
  expect_error([&] { t2m::read_features_npy(empty_f); }, empty_f, "empty motion");

  std::vector<float> nan = v;
  nan[1 * 12 + 2 * 3 + 1] = std::numeric_limits<float>::quiet_NaN();  // frame 1, joint 2
  const fs::path nanp = file("nan.npy", npy_bytes(1, dict("<f4", "(2, 4, 3)"), raw(nan)));
  expect_error([&] { t2m::read_joints_npy(nanp); }, nanp, "NaN at frame 1, joint 2");
  std::vector<double> inf(2 * 4 * 3, 0.25);
  inf[5] = -std::numeric_limits<double>::infinity();  // frame 0, dim 5 of (2, 12)
  const fs::path infp = file("inf.npy", npy_bytes(1, dict("<f8", "(2, 12)"), raw(inf)));
  expect_error([&] { t2m::read_features_npy(infp); }, infp, "inf at frame 0, dim 5");
  // float64 values beyond float range become inf when narrowed: still rejected.
  std::vector<double> big(2 * 12, 1.0);
  big[13] = 1e300;
  const fs::path bigp = file("big.npy", npy_bytes(1, dict("<f8", "(2, 12)"), raw(big)));
  expect_error([&] { t2m::read_features_npy(bigp); }, bigp, "inf at frame 1, dim 1");
}

TEST_F(NpyTest, WritersRejectInconsistentMotionsAndWriteNothing) {
  t2m::JointMotion j(3, 22);
  j.positions.pop_back();
  const fs::path p = dir_ / "out.npy";
  expect_error([&] { t2m::write_joints_npy(p, j); }, p, "expected 3 frames x 22");
  t2m::JointMotion n(2, 2);
  n.at(1, 0).y = std::numeric_limits<float>::infinity();
  expect_error([&] { t2m::write_joints_npy(p, n); }, p, "inf at frame 1, joint 0");
  t2m::FeatureMotion f(2, 5);
  f.values[7] = std::nanf("");
  expect_error([&] { t2m::write_features_npy(p, f); }, p, "NaN at frame 1, dim 2");
  f.values.resize(3);
  expect_error([&] { t2m::write_features_npy(p, f); }, p, "expected 2 frames x 5");
  EXPECT_FALSE(fs::exists(p));
  expect_error([&] { t2m::write_npy(dir_ / "no_such_dir" / "x.npy", f.values.data(), {3}); },
               dir_ / "no_such_dir" / "x.npy", "folder does not exist");
  EXPECT_EQ(fs::directory_iterator(dir_), fs::directory_iterator()) << "temporary files left behind";
}

// ---------------------------------------------------------------------------------------------
// Edges

TEST_F(NpyTest, RoundTripFloatAndDoubleAtShapeEdges) {
  const std::vector<std::vector<std::size_t>> shapes = {{}, {0}, {1}, {7}, {2, 3}, {0, 263}, {3, 22, 3}, {1, 1, 1, 1}};
  for (const auto& shape : shapes) {
    std::size_t n = 1;
    for (auto d : shape) n *= d;
    std::vector<float> f(n);
    std::vector<double> d(n);
    for (std::size_t i = 0; i < n; ++i) {
      f[i] = static_cast<float>(i) * 0.37f - 3.0f;
      d[i] = static_cast<double>(i) / 3.0 - 1e-300;
    }
    SCOPED_TRACE(testing::PrintToString(shape));
    const fs::path pf = dir_ / "f.npy", pd = dir_ / "d.npy";
    t2m::write_npy(pf, f.data(), shape);
    t2m::write_npy(pd, d.data(), shape);
    const t2m::NpyArray af = t2m::read_npy(pf), ad = t2m::read_npy(pd);
    EXPECT_EQ(af.shape, shape);
    EXPECT_EQ(ad.shape, shape);
    EXPECT_EQ(af.dtype, t2m::NpyDtype::F4);
    EXPECT_EQ(ad.dtype, t2m::NpyDtype::F8);
    EXPECT_EQ(af.f4, f);  // bit-exact
    EXPECT_EQ(ad.f8, d);
    EXPECT_EQ(af.size(), n);
    EXPECT_EQ(ad.as_double(), d);
    EXPECT_EQ(af.as_double().size(), n);
    ASSERT_EQ(ad.as_float().size(), n);
    for (std::size_t i = 0; i < n; ++i) EXPECT_EQ(ad.as_float()[i], static_cast<float>(d[i]));
    // Written files are version 1.0 with the data 64-byte aligned, as numpy writes them.
    const std::uintmax_t size = fs::file_size(pf);
    EXPECT_EQ((size - n * 4) % 64, 0u);
  }
}

TEST_F(NpyTest, ReadsVersions1To3AndHeaderVariants) {
  const std::vector<float> f = {1.5f, -2.25f, 3.0f, 4.0f, 5.0f, 6.5f};
  const std::vector<double> d = {0.1, 0.2, 0.3};
  struct Case {
    int major;
    std::string dict;
    std::string data;
    std::vector<std::size_t> shape;
    t2m::NpyDtype dtype;
  };
  const std::vector<Case> cases = {
      {1, dict("<f4", "(2, 3)"), raw(f), {2, 3}, t2m::NpyDtype::F4},
      {2, dict("<f4", "(3, 2)"), raw(f), {3, 2}, t2m::NpyDtype::F4},
      {3, dict("<f8", "(3,)"), raw(d), {3}, t2m::NpyDtype::F8},
      {2, dict("<f8", "(1, 3)"), raw(d), {1, 3}, t2m::NpyDtype::F8},
      // Double quotes, no trailing comma, keys in another order, Python 2 long suffix, extra spaces.
      {1, "{\"shape\": (6L,), \"fortran_order\": False, \"descr\": \"<f4\"}", raw(f), {6}, t2m::NpyDtype::F4},
      {1, "{ 'descr' : '<f4' , 'fortran_order' : False , 'shape' : ( 2 , 3 ) }", raw(f), {2, 3}, t2m::NpyDtype::F4},
      {1, dict("<f4", "(6,)", "False"), raw(f), {6}, t2m::NpyDtype::F4},
      {1, dict("<f8", "()"), raw(std::vector<double>{42.0}), {}, t2m::NpyDtype::F8},
  };
  int k = 0;
  for (const Case& c : cases) {
    SCOPED_TRACE(c.dict);
    const fs::path p = file("v" + std::to_string(k++) + ".npy", npy_bytes(c.major, c.dict, c.data));
    const t2m::NpyArray a = t2m::read_npy(p);
    EXPECT_EQ(a.shape, c.shape);
    EXPECT_EQ(a.dtype, c.dtype);
    if (c.dtype == t2m::NpyDtype::F4) {
      EXPECT_EQ(a.f4, f);
    } else if (a.shape.empty()) {
      EXPECT_EQ(a.at(0), 42.0);
    } else {
      EXPECT_EQ(a.f8, d);
    }
  }
}

TEST_F(NpyTest, MotionRoundTripsAndFloat64MotionFiles) {
  t2m::JointMotion j(4, 22);
  for (std::size_t i = 0; i < j.positions.size(); ++i)
    j.positions[i] = glm::vec3(0.01f * i, 1.0f - 0.002f * i, -0.5f + 0.003f * i);
  const fs::path pj = dir_ / "j.npy";
  t2m::write_joints_npy(pj, j);
  const t2m::JointMotion j2 = t2m::read_joints_npy(pj);
  EXPECT_EQ(j2.num_frames, 4);
  EXPECT_EQ(j2.num_joints, 22);
  EXPECT_EQ(j2.positions, j.positions);

  t2m::FeatureMotion f(3, 263);
  for (std::size_t i = 0; i < f.values.size(); ++i) f.values[i] = std::sin(0.1f * i);
  const fs::path pf = dir_ / "f.npy";
  t2m::write_features_npy(pf, f);
  const t2m::FeatureMotion f2 = t2m::read_features_npy(pf);
  EXPECT_EQ(f2.num_frames, 3);
  EXPECT_EQ(f2.dim, 263);
  EXPECT_EQ(f2.values, f.values);

  // A float64 joints file (like new_joint_vecs/000000.npy) is narrowed to float.
  std::vector<double> d(2 * 3 * 3);
  for (std::size_t i = 0; i < d.size(); ++i) d[i] = 0.1 * i;
  const fs::path pd = file("d.npy", npy_bytes(1, dict("<f8", "(2, 3, 3)"), raw(d)));
  const t2m::JointMotion jd = t2m::read_joints_npy(pd);
  ASSERT_EQ(jd.num_frames, 2);
  ASSERT_EQ(jd.num_joints, 3);
  EXPECT_EQ(jd.at(1, 2).z, static_cast<float>(d[17]));
}

// ---------------------------------------------------------------------------------------------
// Real files

TEST(NpyShared, HumanML3DJointsAndFeatures) {
  T2M_REQUIRE_SHARED("data/humanml3d/new_joints/012314.npy");
  const t2m::JointMotion j = t2m::read_joints_npy(t2m::test::shared_path("data/humanml3d/new_joints/012314.npy"));
  EXPECT_EQ(j.num_frames, 170);
  EXPECT_EQ(j.num_joints, 22);
  // docs/official_t2m.md §6.7: frame-0 root (0, 0.837, 0); last root (-0.02696, 0.90452, -0.05326).
  EXPECT_NEAR(j.at(0, 0).x, 0.0f, 1e-6f);
  EXPECT_NEAR(j.at(0, 0).y, 0.837f, 1e-5f);
  EXPECT_NEAR(j.at(0, 0).z, 0.0f, 1e-6f);
  EXPECT_NEAR(j.at(169, 0).x, -0.02696f, 1e-5f);
  EXPECT_NEAR(j.at(169, 0).y, 0.90452f, 1e-5f);
  EXPECT_NEAR(j.at(169, 0).z, -0.05326f, 1e-5f);
  float ymin = 1e9f, ymax = -1e9f;
  for (const auto& p : j.positions) {
    ymin = std::min(ymin, p.y);
    ymax = std::max(ymax, p.y);
  }
  EXPECT_NEAR(ymin, 0.0f, 1e-5f);
  EXPECT_NEAR(ymax, 1.94323f, 1e-5f);

  const t2m::FeatureMotion f =
      t2m::read_features_npy(t2m::test::shared_path("data/humanml3d/new_joint_vecs/012314.npy"));
  EXPECT_EQ(f.num_frames, 170);
  EXPECT_EQ(f.dim, 263);
  EXPECT_NEAR(f.row(0)[0], 0.10637f, 1e-5f);
  EXPECT_NEAR(f.row(0)[3], 0.837f, 1e-5f);
}

TEST(NpyShared, Float64FeaturesAndStatistics) {
  T2M_REQUIRE_SHARED("data/humanml3d/new_joint_vecs/000000.npy");
  const fs::path p = t2m::test::shared_path("data/humanml3d/new_joint_vecs/000000.npy");
  const t2m::NpyArray a = t2m::read_npy(p);
  EXPECT_EQ(a.dtype, t2m::NpyDtype::F8);
  EXPECT_EQ(a.shape, (std::vector<std::size_t>{116, 263}));
  const t2m::FeatureMotion f = t2m::read_features_npy(p);
  EXPECT_EQ(f.num_frames, 116);
  for (std::size_t i = 0; i < a.size(); ++i) ASSERT_EQ(f.values[i], static_cast<float>(a.f8[i]));

  T2M_REQUIRE_SHARED("data/humanml3d/Mean.npy");
  const t2m::NpyArray mean = t2m::read_npy(t2m::test::shared_path("data/humanml3d/Mean.npy"));
  const t2m::NpyArray stdv = t2m::read_npy(t2m::test::shared_path("data/humanml3d/Std.npy"));
  EXPECT_EQ(mean.shape, (std::vector<std::size_t>{263}));
  EXPECT_EQ(stdv.shape, (std::vector<std::size_t>{263}));
  for (std::size_t i = 0; i < stdv.size(); ++i) EXPECT_GT(stdv.at(i), 0.0) << i;
}

}  // namespace
