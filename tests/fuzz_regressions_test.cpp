// Replays every input that ever crashed a fuzz target (tests/fuzz_regressions/<target>/) and the
// hand-made seed corpora (fuzz/corpus/<target>/: empty, truncated, overflowing, NaN/inf,
// terabyte headers) through the fuzz harnesses compiled into this ordinary build. A harness
// calls the program's own entry point and accepts only success or a t2m::Error; anything else
// (a crash, an uncaught std::exception, a broken invariant) fails here, and under
// scripts/test_sanitize.sh every out-of-bounds read as well.
#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "shared_data.h"
#include "skeleton/bvh.h"
#ifdef T2M_FUZZ_HAVE_bundle_json
#include "model/bundle.h"
#endif
#ifdef T2M_FUZZ_HAVE_label_table
#include "model/dataset/sources.h"
#endif
#include <unistd.h>
#include "skeleton/error.h"

namespace fs = std::filesystem;

using Harness = int (*)(const std::uint8_t*, std::size_t);

#define T2M_DECLARE_HARNESS(name) extern "C" int t2m_fuzz_##name(const std::uint8_t*, std::size_t);
#ifdef T2M_FUZZ_HAVE_npy
T2M_DECLARE_HARNESS(npy)
#endif
#ifdef T2M_FUZZ_HAVE_bvh
T2M_DECLARE_HARNESS(bvh)
#endif
#ifdef T2M_FUZZ_HAVE_bvh_gzip
T2M_DECLARE_HARNESS(bvh_gzip)
#endif
#ifdef T2M_FUZZ_HAVE_gltf
T2M_DECLARE_HARNESS(gltf)
#endif
#ifdef T2M_FUZZ_HAVE_safetensors
T2M_DECLARE_HARNESS(safetensors)
#endif
#ifdef T2M_FUZZ_HAVE_bundle_json
T2M_DECLARE_HARNESS(bundle_json)
#endif
#ifdef T2M_FUZZ_HAVE_text_line
T2M_DECLARE_HARNESS(text_line)
#endif
#ifdef T2M_FUZZ_HAVE_tokenizer
T2M_DECLARE_HARNESS(tokenizer)
#endif
#ifdef T2M_FUZZ_HAVE_glove
T2M_DECLARE_HARNESS(glove)
#endif
#ifdef T2M_FUZZ_HAVE_prompt_file
T2M_DECLARE_HARNESS(prompt_file)
#endif
#ifdef T2M_FUZZ_HAVE_label_json
T2M_DECLARE_HARNESS(label_json)
#endif
#ifdef T2M_FUZZ_HAVE_label_cfg
T2M_DECLARE_HARNESS(label_cfg)
#endif
#ifdef T2M_FUZZ_HAVE_label_table
T2M_DECLARE_HARNESS(label_table)
#endif

namespace {

struct Target {
  const char* name;
  Harness run;
};

std::vector<Target> targets() {
  std::vector<Target> t;
#define T2M_ADD(name) t.push_back({#name, &t2m_fuzz_##name});
#ifdef T2M_FUZZ_HAVE_npy
  T2M_ADD(npy)
#endif
#ifdef T2M_FUZZ_HAVE_bvh
  T2M_ADD(bvh)
#endif
#ifdef T2M_FUZZ_HAVE_bvh_gzip
  T2M_ADD(bvh_gzip)
#endif
#ifdef T2M_FUZZ_HAVE_gltf
  T2M_ADD(gltf)
#endif
#ifdef T2M_FUZZ_HAVE_safetensors
  T2M_ADD(safetensors)
#endif
#ifdef T2M_FUZZ_HAVE_bundle_json
  T2M_ADD(bundle_json)
#endif
#ifdef T2M_FUZZ_HAVE_text_line
  T2M_ADD(text_line)
#endif
#ifdef T2M_FUZZ_HAVE_tokenizer
  T2M_ADD(tokenizer)
#endif
#ifdef T2M_FUZZ_HAVE_glove
  T2M_ADD(glove)
#endif
#ifdef T2M_FUZZ_HAVE_prompt_file
  T2M_ADD(prompt_file)
#endif
#ifdef T2M_FUZZ_HAVE_label_json
  T2M_ADD(label_json)
#endif
#ifdef T2M_FUZZ_HAVE_label_cfg
  T2M_ADD(label_cfg)
#endif
#ifdef T2M_FUZZ_HAVE_label_table
  T2M_ADD(label_table)
#endif
#undef T2M_ADD
  return t;
}

std::string read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Regular files of `dir`, sorted (empty when the folder does not exist).
std::vector<fs::path> inputs_in(const fs::path& dir) {
  std::vector<fs::path> out;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file()) out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

std::size_t replay(const Target& t, const fs::path& dir) {
  std::size_t n = 0;
  for (const fs::path& p : inputs_in(dir)) {
    SCOPED_TRACE(p.string());
    const std::string bytes = read_bytes(p);
    // A crash ends the test binary; reaching the check means the input was handled.
    EXPECT_EQ(t.run(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()), 0);
    ++n;
  }
  return n;
}

}  // namespace

// Every folder of crash inputs belongs to a target this build knows (a typo would silently
// replay nothing), unless that parser's library is not built here.
TEST(FuzzRegressions, EveryRegressionFolderNamesAFuzzTarget) {
  const fs::path root = t2m::test::source_path("tests/fuzz_regressions");
  for (const fs::path& dir : {root}) {
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) continue;
    for (const auto& e : fs::directory_iterator(dir)) {
      if (!e.is_directory()) continue;
      const std::string name = e.path().filename().string();
      EXPECT_TRUE(fs::exists(t2m::test::source_path("fuzz/" + name + "_fuzz.cpp")))
          << "tests/fuzz_regressions/" << name << " has no fuzz/" << name << "_fuzz.cpp";
    }
  }
}

TEST(FuzzRegressions, CrashInputsAreHandled) {
  std::size_t total = 0;
  for (const Target& t : targets()) {
    SCOPED_TRACE(t.name);
    total += replay(t, t2m::test::source_path(std::string("tests/fuzz_regressions/") + t.name));
  }
  RecordProperty("inputs", static_cast<int>(total));
}

TEST(FuzzRegressions, SeedCorporaAreHandled) {
  std::size_t total = 0;
  for (const Target& t : targets()) {
    SCOPED_TRACE(t.name);
    const std::size_t n = replay(t, t2m::test::source_path(std::string("fuzz/corpus/") + t.name));
    EXPECT_GT(n, 0u) << "no seeds in fuzz/corpus/" << t.name;
    total += n;
  }
  RecordProperty("inputs", static_cast<int>(total));
}

// The regressions found so far, each pinned to the error it must give now.
TEST(FuzzRegressions, HugeBvhFrameTimeIsRefusedNamingTheLine) {
  // Frame Time: 1e300 made bvh_positions' resampled frame count overflow int (UBSan).
  const fs::path p = t2m::test::source_path("tests/fuzz_regressions/bvh/frame_time_1e300_resample_overflow.bvh");
  ASSERT_TRUE(fs::exists(p));
  try {
    t2m::read_bvh(p);
    FAIL() << "accepted a frame time of 1e300 s";
  } catch (const t2m::Error& e) {
    EXPECT_NE(std::string(e.what()).find("line 18: frame time must be positive (between 1e-06 and 10 seconds)"),
              std::string::npos)
        << e.what();
  }
  EXPECT_EQ(t2m::resampled_frame_count(2, 1e-300, 20.0), std::numeric_limits<int>::max());
}

#ifdef T2M_FUZZ_HAVE_bundle_json
// A number beyond double ('1e+707') made nlohmann throw out_of_range, which info_from_json did not
// catch: the CLI printed a bare JSON exception without the file, and check_bundle broke its
// promise to collect every problem.
TEST(FuzzRegressions, BundleJsonNumberOverflowIsAProblemNamingTheFile) {
  std::vector<std::string> errors;
  t2m::bundle::info_from_json(R"({"format": "t2m-bundle", "fps": 1e999})", "dir/bundle.json", errors);
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_NE(errors[0].find("dir/bundle.json"), std::string::npos) << errors[0];
  EXPECT_NE(errors[0].find("not valid JSON"), std::string::npos) << errors[0];
}
#endif

#ifdef T2M_FUZZ_HAVE_label_table
// A label-table row naming a file whose name is longer than the OS allows made
// std::filesystem::is_regular_file throw (ENAMETOOLONG) out of scan_label_table; the row is now
// skipped with its reason like any other missing file.
TEST(FuzzRegressions, LabelTableFileNameTooLongIsSkippedNotThrown) {
  const fs::path dir = fs::temp_directory_path() / ("t2m_regress_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path csv = dir / "labels.csv";
  std::ofstream(csv) << "file,caption\n" << std::string(300, 'x') << ".bvh,a person walks\n";
  const t2m::dataset::TakeList list = t2m::dataset::scan_label_table(csv);
  EXPECT_TRUE(list.takes.empty());
  ASSERT_EQ(list.skipped.size(), 1u);
  EXPECT_NE(list.skipped[0].reason.find("labels.csv: line 2: file: not found"), std::string::npos)
      << list.skipped[0].reason;
  fs::remove_all(dir);
}
#endif
