// `t2m dataset build` end to end: bad input first (missing cfg, label out of range, corrupt
// .bvh.gz, empty folder, unwritable or existing output), then a real build on a handful of
// Bandai-Namco clips copied into a temp folder: layout, shapes, 20 fps and the F-1 rule,
// features == process_file(joints), recover_from_ric(new_joint_vecs) == new_joints, Mean/Std,
// splits disjoint and mirror-consistent, captions, and direction words checked on the motion.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <zlib.h>

#include "model/dataset/builder.h"
#include "model/dataset/captions.h"
#include "model/dataset/directions.h"
#include "model/dataset/info.h"
#include "model/dataset/labels.h"
#include "model/dataset/statistics.h"
#include "model/dataset/text_lines.h"
#include "shared_data.h"
#include "skeleton/bvh.h"
#include "skeleton/error.h"
#include "skeleton/features.h"
#include "skeleton/npy.h"
#include "skeleton/rig_map.h"
#include "skeleton/skeleton_def.h"

namespace fs = std::filesystem;
using namespace t2m::dataset;

namespace {

const char* const kBandai = "data/bandai-namco";

struct TempDir {
  fs::path path;
  explicit TempDir(const std::string& tag) {
    path = fs::temp_directory_path() / ("t2m_dataset_build_" + tag + "_" + std::to_string(::getpid()));
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    fs::permissions(path, fs::perms::owner_all, fs::perm_options::add, ec);
    fs::remove_all(path, ec);
  }
};

void write(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << text;
}

template <typename F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const t2m::Error& e) {
    return e.what();
  }
  return "<no error>";
}

// A tokenizer for the bad-input tests that does not need WordNet: every word tagged X.
std::string plain_tokens(const std::string& caption) {
  std::string out, word;
  for (char c : caption + " ") {
    if (std::isalpha(static_cast<unsigned char>(c))) {
      word += c;
    } else if (!word.empty()) {
      out += (out.empty() ? "" : " ") + word + "/X";
      word.clear();
    }
  }
  return out;
}

BuildConfig quiet_config(const fs::path& out) {
  BuildConfig c;
  c.out = out;
  c.progress = false;
  c.log = nullptr;
  c.tokenize = plain_tokens;
  c.threads = 2;
  return c;
}

// A minimal Bandai-style dataset folder: cfg lists and, per clip, a copy of a real BVH + JSON.
void make_cfg(const fs::path& dir) {
  write(dir / "cfg" / "content_label.txt", "dataset-1_walk\ndataset-1_bow\n");
  write(dir / "cfg" / "style_label.txt", "dataset-1_normal\ndataset-1_happy\n");
  fs::create_directories(dir / "data");
}

std::vector<std::string> read_lines(const fs::path& p) {
  std::ifstream in(p);
  std::vector<std::string> out;
  std::string l;
  while (std::getline(in, l))
    if (!l.empty()) out.push_back(l);
  return out;
}

void gunzip(const fs::path& from, const fs::path& to) {
  gzFile in = gzopen(from.c_str(), "rb");
  ASSERT_NE(in, nullptr) << from;
  std::ofstream out(to, std::ios::binary);
  char buf[1 << 16];
  int n;
  while ((n = gzread(in, buf, sizeof buf)) > 0) out.write(buf, n);
  gzclose(in);
}

}  // namespace

// ---- invalid input first -------------------------------------------------------------------

TEST(DatasetBuildBadInput, NoSourceOrNoOut) {
  TempDir tmp("noargs");
  BuildConfig c = quiet_config(tmp.path / "out");
  EXPECT_NE(error_of([&] { build_dataset(c); }).find("--source"), std::string::npos);
  c.sources = {tmp.path};
  c.out.clear();
  EXPECT_NE(error_of([&] { build_dataset(c); }).find("--out"), std::string::npos);
}

TEST(DatasetBuildBadInput, EmptyFolder) {
  TempDir tmp("empty");
  fs::create_directories(tmp.path / "src");
  BuildConfig c = quiet_config(tmp.path / "out");
  c.sources = {tmp.path / "src"};
  const std::string e = error_of([&] { build_dataset(c); });
  EXPECT_NE(e.find((tmp.path / "src").string()), std::string::npos) << e;
  EXPECT_NE(e.find("no Bandai-Namco dataset"), std::string::npos) << e;
  // A dataset folder with its cfg but no clips.
  make_cfg(tmp.path / "src" / "dataset-1");
  const std::string e2 = error_of([&] { build_dataset(c); });
  EXPECT_NE(e2.find("no .bvh or .bvh.gz files"), std::string::npos) << e2;
  c.sources = {tmp.path / "missing"};
  EXPECT_NE(error_of([&] { build_dataset(c); }).find("does not exist"), std::string::npos);
  EXPECT_FALSE(fs::exists(tmp.path / "out"));
}

TEST(DatasetBuildBadInput, MissingCfg) {
  TempDir tmp("nocfg");
  write(tmp.path / "src" / "data" / "dataset-1_walk_normal_001.bvh", "HIERARCHY\n");
  BuildConfig c = quiet_config(tmp.path / "out");
  c.sources = {tmp.path / "src"};
  const std::string e = error_of([&] { build_dataset(c); });
  EXPECT_NE(e.find("content_label.txt"), std::string::npos) << e;
  EXPECT_NE(e.find("--labels"), std::string::npos) << e;
  // cfg/ present but one list missing: the error names that file.
  write(tmp.path / "src" / "cfg" / "content_label.txt", "dataset-1_walk\n");
  const std::string e2 = error_of([&] { build_dataset(c); });
  EXPECT_NE(e2.find("style_label.txt"), std::string::npos) << e2;
  EXPECT_FALSE(fs::exists(tmp.path / "out"));
}

TEST(DatasetBuildBadInput, UnusableTakesAreSkippedAndCounted) {
  T2M_REQUIRE_SHARED(std::string(kBandai) + "/dataset-1/data/dataset-1_walk_normal_001.bvh.gz");
  TempDir tmp("skips");
  const fs::path ds = tmp.path / "src";
  make_cfg(ds);
  const fs::path real = t2m::test::shared_path(std::string(kBandai) + "/dataset-1/data/dataset-1_walk_normal_001.bvh.gz");
  fs::copy_file(real, ds / "data" / "dataset-1_walk_normal_001.bvh.gz");
  write(ds / "data" / "dataset-1_walk_normal_001.json", "{\"content\": 0, \"style\": 0}");
  // Label index out of range.
  fs::copy_file(real, ds / "data" / "dataset-1_walk_happy_001.bvh.gz");
  write(ds / "data" / "dataset-1_walk_happy_001.json", "{\"content\": 7, \"style\": 1}");
  // Corrupt .bvh.gz (gzip magic, garbage after it).
  write(ds / "data" / "dataset-1_bow_normal_001.bvh.gz", std::string("\x1f\x8b\x08\x00garbage-not-deflate", 22));
  write(ds / "data" / "dataset-1_bow_normal_001.json", "{\"content\": 1, \"style\": 0}");
  // Missing label file, and a JSON that disagrees with the file name.
  fs::copy_file(real, ds / "data" / "dataset-1_bow_happy_001.bvh.gz");
  fs::copy_file(real, ds / "data" / "dataset-1_bow_happy_002.bvh.gz");
  write(ds / "data" / "dataset-1_bow_happy_002.json", "{\"content\": 0, \"style\": 1}");

  BuildConfig c = quiet_config(tmp.path / "out");
  c.sources = {ds};
  const BuildSummary s = build_dataset(c);
  EXPECT_EQ(s.takes_found, 5);
  EXPECT_EQ(s.takes_kept, 1);
  EXPECT_EQ(s.dropped.at("missing or bad label"), 3);
  EXPECT_EQ(s.dropped.at("unreadable BVH or unknown rig"), 1);
  std::string all;
  for (const auto& w : s.warnings) all += w + "\n";
  EXPECT_NE(all.find("dataset-1_walk_happy_001.json: content: index 7 out of range"), std::string::npos) << all;
  EXPECT_NE(all.find("dataset-1_bow_normal_001.bvh.gz"), std::string::npos) << all;
  EXPECT_NE(all.find("dataset-1_bow_happy_001.json: label file missing"), std::string::npos) << all;
  EXPECT_NE(all.find("dataset-1_bow_happy_002.json: content"), std::string::npos) << all;
  EXPECT_TRUE(fs::exists(tmp.path / "out" / "new_joint_vecs" / "000000.npy"));
  EXPECT_NE(format_summary(s).find("dropped, missing or bad label: 3"), std::string::npos);
  // A build where no take survives is an error, and leaves no output.
  fs::remove(ds / "data" / "dataset-1_walk_normal_001.bvh.gz");
  c.out = tmp.path / "out2";
  EXPECT_NE(error_of([&] { build_dataset(c); }).find("no take gave a usable motion"), std::string::npos);
  EXPECT_FALSE(fs::exists(tmp.path / "out2"));
  for (const auto& e : fs::directory_iterator(tmp.path))
    EXPECT_EQ(e.path().filename().string().find(".partial-"), std::string::npos) << e.path();
}

TEST(DatasetBuildBadInput, UnwritableOrExistingOutput) {
  T2M_REQUIRE_SHARED(std::string(kBandai) + "/dataset-1/data/dataset-1_walk_normal_001.bvh.gz");
  TempDir tmp("unwritable");
  const fs::path ds = tmp.path / "src";
  make_cfg(ds);
  fs::copy_file(t2m::test::shared_path(std::string(kBandai) + "/dataset-1/data/dataset-1_walk_normal_001.bvh.gz"),
                ds / "data" / "dataset-1_walk_normal_001.bvh.gz");
  write(ds / "data" / "dataset-1_walk_normal_001.json", "{\"content\": 0, \"style\": 0}");
  BuildConfig c = quiet_config(tmp.path / "no" / "such" / "out");
  c.sources = {ds};
  EXPECT_NE(error_of([&] { build_dataset(c); }).find("does not exist"), std::string::npos);
  write(tmp.path / "afile", "x");
  c.out = tmp.path / "afile" / "out";
  EXPECT_NE(error_of([&] { build_dataset(c); }).find("does not exist"), std::string::npos);
  if (::geteuid() != 0) {  // root writes anywhere
    fs::create_directories(tmp.path / "ro");
    fs::permissions(tmp.path / "ro", fs::perms::owner_read | fs::perms::owner_exec);
    c.out = tmp.path / "ro" / "out";
    EXPECT_NE(error_of([&] { build_dataset(c); }).find("not writable"), std::string::npos);
    fs::permissions(tmp.path / "ro", fs::perms::owner_all);
  }
  fs::create_directories(tmp.path / "exists");
  c.out = tmp.path / "exists";
  EXPECT_NE(error_of([&] { build_dataset(c); }).find("already exists"), std::string::npos);
  c.replace = true;
  EXPECT_NO_THROW(build_dataset(c));
  EXPECT_TRUE(fs::exists(tmp.path / "exists" / "Mean.npy"));
}

TEST(DatasetBuildBadInput, LabelTableWithMissingFile) {
  T2M_REQUIRE_SHARED(std::string(kBandai) + "/dataset-1/data/dataset-1_walk_normal_001.bvh.gz");
  TempDir tmp("table");
  fs::create_directories(tmp.path / "bvh");
  fs::copy_file(t2m::test::shared_path(std::string(kBandai) + "/dataset-1/data/dataset-1_kick_normal_001.bvh.gz"),
                tmp.path / "bvh" / "kick.bvh.gz");
  write(tmp.path / "labels.csv",
        "file,caption,start,end\n"
        "bvh/kick.bvh.gz,a person kicks with the right leg,0,0\n"
        "bvh/kick.bvh.gz,\"someone kicks, then steps back\",0,0\n"
        "bvh/kick.bvh.gz,the person stands still,0,3\n"
        "bvh/missing.bvh,a person waves,0,0\n");
  BuildConfig c = quiet_config(tmp.path / "out");
  c.labels = tmp.path / "labels.csv";
  const BuildSummary s = build_dataset(c);
  EXPECT_EQ(s.takes_found, 3);
  EXPECT_EQ(s.dropped.at("missing or bad label"), 1);
  ASSERT_FALSE(s.warnings.empty());
  EXPECT_NE(s.warnings[0].find("labels.csv: line 5: file"), std::string::npos) << s.warnings[0];
  // kick: 358 frames at 30 fps -> 239 at 20 -> two windows with the two captions; 0..3 s -> one window.
  EXPECT_EQ(s.motions, 3);
  const auto rows = read_lines(tmp.path / "out" / "index.csv");
  ASSERT_EQ(rows.size(), 4u);
  const auto lines = read_text_file(tmp.path / "out" / "texts" / "000000.txt");
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(lines[1].caption, "someone kicks, then steps back");
  const auto mirror = read_text_file(tmp.path / "out" / "texts" / "M000000.txt");
  EXPECT_EQ(mirror[0].caption, "a person kicks with the left leg");
}

// ---- a real build on real clips ------------------------------------------------------------

class DatasetBuildReal : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (!fs::exists(t2m::test::shared_path(std::string(kBandai) + "/dataset-2/cfg/content_label.txt"))) return;
    tmp_ = new TempDir("real");
    const std::map<std::string, std::vector<std::string>> clips = {
        {"dataset-1",
         {"dataset-1_walk-left_normal_001", "dataset-1_walk-right_happy_001", "dataset-1_walk-back_happy_001",
          "dataset-1_walk_old_001", "dataset-1_bow_normal_001", "dataset-1_kick_normal_001",
          "dataset-1_dash_normal_001"}},
        {"dataset-2",
         {"dataset-2_walk-turn-left_normal_001", "dataset-2_walk-turn-right_normal_001",
          "dataset-2_wave-left-hand_normal_001", "dataset-2_wave-right-hand_normal_001",
          "dataset-2_raise-up-left-hand_elderly_001", "dataset-2_raise-up-right-hand_masculine_001",
          "dataset-2_run_normal_001"}}};
    for (const auto& [ds, stems] : clips) {
      const fs::path from = t2m::test::shared_path(std::string(kBandai) + "/" + ds);
      const fs::path to = tmp_->path / "bandai" / ds;
      fs::create_directories(to / "data");
      fs::copy(from / "cfg", to / "cfg");
      for (const auto& s : stems) {
        fs::copy_file(from / "data" / (s + ".bvh.gz"), to / "data" / (s + ".bvh.gz"));
        fs::copy_file(from / "data" / (s + ".json"), to / "data" / (s + ".json"));
      }
    }
    // The plain .bvh of the dataset's own download is accepted as well.
    const fs::path gz = tmp_->path / "bandai" / "dataset-2" / "data" / "dataset-2_run_normal_001.bvh.gz";
    gunzip(gz, tmp_->path / "bandai" / "dataset-2" / "data" / "dataset-2_run_normal_001.bvh");
    fs::remove(gz);
    BuildConfig c;
    c.sources = {tmp_->path / "bandai"};
    c.out = tmp_->path / "out";
    c.seed = 7;
    c.threads = 2;
    c.progress = false;
    c.log = nullptr;
    summary_ = new BuildSummary(build_dataset(c));
  }
  static void TearDownTestSuite() {
    delete summary_;
    delete tmp_;
    summary_ = nullptr;
    tmp_ = nullptr;
  }
  void SetUp() override {
    T2M_REQUIRE_SHARED(std::string(kBandai) + "/dataset-2/cfg/content_label.txt");
    ASSERT_NE(summary_, nullptr);
  }
  static fs::path out() { return tmp_->path / "out"; }

  struct Row {
    std::string id, source;
    int begin, end;
    std::string content, style, described, split;
  };
  static std::vector<Row> index_rows() {
    std::vector<Row> rows;
    const auto lines = read_lines(out() / "index.csv");
    for (std::size_t i = 1; i < lines.size(); ++i) {
      const auto f = split_csv_line(lines[i], "index.csv", static_cast<int>(i + 1));
      rows.push_back({f[0], f[1], std::stoi(f[2]), std::stoi(f[3]), f[4], f[5], f[6], f[7]});
    }
    return rows;
  }
  static const Row& row_of(const std::vector<Row>& rows, const std::string& stem) {
    for (const auto& r : rows)
      if (r.source.find(stem) != std::string::npos) return r;
    throw std::runtime_error("no row for " + stem);
  }

  static TempDir* tmp_;
  static BuildSummary* summary_;
};
TempDir* DatasetBuildReal::tmp_ = nullptr;
BuildSummary* DatasetBuildReal::summary_ = nullptr;

TEST_F(DatasetBuildReal, LayoutAndSummary) {
  for (const char* f : {"new_joints", "new_joint_vecs", "texts"}) EXPECT_TRUE(fs::is_directory(out() / f)) << f;
  for (const char* f : {"train.txt", "val.txt", "test.txt", "train_val.txt", "all.txt", "Mean.npy", "Std.npy",
                        "index.csv", "summary.txt"})
    EXPECT_TRUE(fs::is_regular_file(out() / f)) << f;
  for (const auto& e : fs::directory_iterator(tmp_->path))
    EXPECT_EQ(e.path().filename().string().find(".partial-"), std::string::npos) << e.path();
  std::string warnings;
  for (const auto& w : summary_->warnings) warnings += w + "\n";
  EXPECT_EQ(summary_->warnings.size(), 1u) << warnings;
  EXPECT_EQ(summary_->takes_found, 14);
  EXPECT_EQ(summary_->takes_kept, 13);
  EXPECT_EQ(summary_->dropped.at("shorter than 40 frames at 20 fps"), 1);  // dash_normal_001: 20 frames at 30 fps
  // walk_old_001 (285 -> 190 frames) fits one window; kick (358 -> 239) needs two.
  EXPECT_EQ(summary_->motions, 14);
  EXPECT_EQ(summary_->motions_total, 28);
  const DatasetInfo info = read_dataset_info(out());
  EXPECT_EQ(info.motions, 28);
  EXPECT_EQ(info.mirrored, 14);
  EXPECT_EQ(info.feature_dim, 263);
  EXPECT_EQ(info.frames, summary_->frames);
  EXPECT_EQ(info.text_files, 28);
  EXPECT_EQ(info.captions, summary_->captions);
  EXPECT_EQ(info.vocabulary, summary_->vocabulary);
  EXPECT_GE(info.min_frames, 40);
  EXPECT_LE(info.max_frames, 196);
  EXPECT_NE(format_info(info).find("motions: 28 (14 mirrored)"), std::string::npos);
}

TEST_F(DatasetBuildReal, ShapesFpsAndTheFMinusOneRule) {
  const auto rows = index_rows();
  ASSERT_EQ(rows.size(), 14u);
  for (const auto& r : rows) {
    for (const std::string& id : {r.id, "M" + r.id}) {
      const t2m::FeatureMotion f = t2m::read_features_npy(out() / "new_joint_vecs" / (id + ".npy"));
      const t2m::JointMotion j = t2m::read_joints_npy(out() / "new_joints" / (id + ".npy"));
      EXPECT_EQ(f.dim, 263);
      EXPECT_EQ(j.num_joints, 22);
      EXPECT_EQ(f.num_frames, r.end - r.begin - 1) << id;  // features: one frame fewer than the joints
      EXPECT_EQ(j.num_frames, f.num_frames) << id;
      const t2m::NpyArray raw = t2m::read_npy(out() / "new_joint_vecs" / (id + ".npy"));
      EXPECT_EQ(raw.dtype, t2m::NpyDtype::F4);
    }
  }
  // 20 fps: a whole take spans resampled_frame_count(frames at 30 fps) joint frames.
  for (const char* stem : {"dataset-1_walk-left_normal_001", "dataset-2_wave-left-hand_normal_001"}) {
    const Row& r = row_of(rows, stem);
    const t2m::BvhMotion bvh = t2m::read_bvh(r.source);
    EXPECT_NEAR(bvh.fps(), 30.0, 1e-3);
    EXPECT_EQ(r.begin, 0);
    EXPECT_EQ(r.end, t2m::resampled_frame_count(bvh.num_frames, bvh.fps(), 20.0)) << stem;
  }
  // kick is cut into two windows sharing one joint frame.
  std::vector<Row> kick;
  for (const auto& r : rows)
    if (r.source.find("kick") != std::string::npos) kick.push_back(r);
  ASSERT_EQ(kick.size(), 2u);
  EXPECT_EQ(kick[0].begin, 0);
  EXPECT_EQ(kick[1].begin, kick[0].end - 1);
  EXPECT_EQ(kick[0].split, kick[1].split);
  // The plain .bvh take is there like the .bvh.gz ones.
  const Row& run = row_of(rows, "dataset-2_run_normal_001");
  EXPECT_EQ(fs::path(run.source).extension(), ".bvh");
}

TEST_F(DatasetBuildReal, FeaturesAreProcessFileOfTheJointsAndJointsAreRecoverFromRic) {
  const auto rows = index_rows();
  for (const char* stem : {"dataset-1_walk-left_normal_001", "dataset-1_kick_normal_001", "dataset-2_walk-turn-right_normal_001"}) {
    const Row& r = row_of(rows, stem);
    const t2m::JointMotion all = t2m::bvh_to_t2m_joints(t2m::read_bvh(r.source));
    t2m::JointMotion part(r.end - r.begin, 22);
    std::copy(all.positions.begin() + r.begin * 22, all.positions.begin() + r.end * 22, part.positions.begin());
    t2m::ProcessFileJob job;
    job.joints = &part;
    const t2m::FeatureMotion expected = job.run();
    const t2m::FeatureMotion got = t2m::read_features_npy(out() / "new_joint_vecs" / (r.id + ".npy"));
    ASSERT_EQ(got.values.size(), expected.values.size()) << stem;
    for (std::size_t i = 0; i < got.values.size(); ++i) ASSERT_EQ(got.values[i], expected.values[i]) << stem << " " << i;
    // The mirror is process_file of the mirrored joints.
    t2m::MirrorJointsJob mirror;
    mirror.joints = &part;
    const t2m::JointMotion mirrored = mirror.run();
    job.joints = &mirrored;
    const t2m::FeatureMotion mexpected = job.run();
    const t2m::FeatureMotion mgot = t2m::read_features_npy(out() / "new_joint_vecs" / ("M" + r.id + ".npy"));
    ASSERT_EQ(mgot.values, mexpected.values) << stem;
  }
  for (const auto& r : rows)
    for (const std::string& id : {r.id, "M" + r.id}) {
      const t2m::FeatureMotion f = t2m::read_features_npy(out() / "new_joint_vecs" / (id + ".npy"));
      const t2m::JointMotion j = t2m::read_joints_npy(out() / "new_joints" / (id + ".npy"));
      t2m::RecoverFromRicJob rec;
      rec.features = &f;
      const t2m::JointMotion back = rec.run();
      ASSERT_EQ(back.positions.size(), j.positions.size());
      float worst = 0;
      for (std::size_t i = 0; i < j.positions.size(); ++i)
        for (int k = 0; k < 3; ++k) worst = std::max(worst, std::fabs(back.positions[i][k] - j.positions[i][k]));
      EXPECT_LE(worst, 1e-5f) << id;
    }
}

TEST_F(DatasetBuildReal, MeanAndStdAreTheOfficialStatisticsOfAllFeatures) {
  FeatureMoments m(263);
  for (const auto& e : fs::directory_iterator(out() / "new_joint_vecs")) m.add(t2m::read_features_npy(e.path()));
  const FeatureStatistics expected = official_statistics(m, 22);
  const t2m::NpyArray mean = t2m::read_npy(out() / "Mean.npy"), std_ = t2m::read_npy(out() / "Std.npy");
  ASSERT_EQ(mean.shape, std::vector<std::size_t>{263});
  ASSERT_EQ(std_.shape, std::vector<std::size_t>{263});
  EXPECT_EQ(mean.dtype, t2m::NpyDtype::F4);
  for (int d = 0; d < 263; ++d) {
    EXPECT_NEAR(mean.f4[d], expected.mean[d], 1e-6f * std::max(1.0f, std::fabs(expected.mean[d]))) << d;
    EXPECT_NEAR(std_.f4[d], expected.std[d], 1e-6f * std::max(1.0f, expected.std[d])) << d;
  }
  for (const auto& [lo, hi] : feature_groups(22)) {
    for (int d = lo; d < hi; ++d) EXPECT_EQ(std_.f4[d], std_.f4[lo]) << d;
    EXPECT_GT(std_.f4[lo], 0.0f) << lo;
  }
  // Mirrors are in the statistics: the mean lateral velocity of originals and mirrors cancels.
  EXPECT_NEAR(mean.f4[0], 0.0f, 1e-3f);
  EXPECT_NEAR(mean.f4[1], 0.0f, 1e-3f);
}

TEST_F(DatasetBuildReal, SplitsDisjointByTakeWithMirrors) {
  std::map<std::string, std::string> where;
  for (const char* s : {"train", "val", "test"})
    for (const auto& id : read_lines(out() / (std::string(s) + ".txt"))) {
      EXPECT_TRUE(where.emplace(id, s).second) << id << " in two splits";
    }
  EXPECT_EQ(where.size(), 28u);
  for (const auto& [id, split] : where) {
    if (id[0] == 'M') continue;
    ASSERT_TRUE(where.count("M" + id)) << id;
    EXPECT_EQ(where.at("M" + id), split) << id;
  }
  for (const auto& r : index_rows()) EXPECT_EQ(where.at(r.id), r.split) << r.id;
  // Every content has a single take here, so every content is in test.
  std::set<std::string> test_contents;
  for (const auto& r : index_rows())
    if (r.split == "test") test_contents.insert(r.content);
  EXPECT_EQ(test_contents.size(), 13u);
  EXPECT_EQ(read_lines(out() / "all.txt").size(), 28u);
}

TEST_F(DatasetBuildReal, CaptionsParseAndMirrorsSwapLeftAndRight) {
  for (const auto& r : index_rows()) {
    const auto lines = read_text_file(out() / "texts" / (r.id + ".txt"));
    const auto mlines = read_text_file(out() / "texts" / ("M" + r.id + ".txt"));
    EXPECT_GE(lines.size(), 3u);
    EXPECT_LE(lines.size(), 5u);
    ASSERT_EQ(lines.size(), mlines.size());
    for (std::size_t i = 0; i < lines.size(); ++i) {
      EXPECT_EQ(lines[i].from, 0.0);
      EXPECT_EQ(lines[i].to, 0.0);
      EXPECT_FALSE(lines[i].tokens.empty());
      EXPECT_EQ(mlines[i].caption, swap_left_right(lines[i].caption));
      // The raw text lines end in #0.0#0.0 like HumanML3D's.
    }
    for (const auto& raw : read_lines(out() / "texts" / (r.id + ".txt")))
      EXPECT_EQ(raw.substr(raw.size() - 8), "#0.0#0.0") << raw;
  }
}

TEST_F(DatasetBuildReal, DirectionsMatchTheMotionInOriginalAndMirror) {
  struct Case {
    const char* stem;
    const char* word;  // direction word every caption of the original has (the mirror: the other)
    int sign;          // expected sign of the measured quantity in the original
    const char* what;  // "left_m", "turn", "hand"
  } cases[] = {
      {"dataset-1_walk-left_normal_001", "left", +1, "left_m"},
      {"dataset-1_walk-right_happy_001", "right", -1, "left_m"},
      {"dataset-2_walk-turn-left_normal_001", "left", +1, "turn"},
      {"dataset-2_walk-turn-right_normal_001", "right", -1, "turn"},
      {"dataset-2_wave-left-hand_normal_001", "left", +1, "hand"},
      {"dataset-2_wave-right-hand_normal_001", "right", -1, "hand"},
      {"dataset-2_raise-up-left-hand_elderly_001", "left", +1, "hand"},
      {"dataset-2_raise-up-right-hand_masculine_001", "right", -1, "hand"},
  };
  const auto rows = index_rows();
  const auto measure = [](const MotionDirections& d, const std::string& what) {
    if (what == "left_m") return d.left_m;
    if (what == "turn") return d.turn_deg;
    return d.left_hand_rise_m - d.right_hand_rise_m;
  };
  for (const auto& c : cases) {
    const Row& r = row_of(rows, c.stem);
    EXPECT_EQ(r.described, r.content) << c.stem << ": the label agrees with the motion";
    const MotionDirections d = probe_directions(t2m::read_joints_npy(out() / "new_joints" / (r.id + ".npy")));
    const MotionDirections md = probe_directions(t2m::read_joints_npy(out() / "new_joints" / ("M" + r.id + ".npy")));
    EXPECT_GT(c.sign * measure(d, c.what), 0) << c.stem;
    EXPECT_LT(c.sign * measure(md, c.what), 0) << c.stem << " (mirror)";
    if (std::string(c.what) == "turn") {
      EXPECT_GT(std::fabs(d.turn_deg), 45.0f) << c.stem;
      EXPECT_NEAR(d.turn_deg, -md.turn_deg, 1.0f) << c.stem;
    }
    const std::string other = std::string(c.word) == "left" ? "right" : "left";
    for (const auto& l : read_text_file(out() / "texts" / (r.id + ".txt"))) {
      EXPECT_NE(l.caption.find(c.word), std::string::npos) << l.caption;
      EXPECT_EQ(l.caption.find(other), std::string::npos) << l.caption;
      EXPECT_NE(l.tokens.find(std::string(c.word) + "/"), std::string::npos) << l.tokens;
    }
    for (const auto& l : read_text_file(out() / "texts" / ("M" + r.id + ".txt"))) {
      EXPECT_NE(l.caption.find(other), std::string::npos) << l.caption;
      EXPECT_EQ(l.caption.find(c.word), std::string::npos) << l.caption;
    }
  }
  // walk-back goes backwards, walk forwards.
  const MotionDirections back = probe_directions(t2m::read_joints_npy(out() / "new_joints" / (row_of(rows, "walk-back_happy").id + ".npy")));
  EXPECT_LT(back.forward_m, -0.5f);
  const MotionDirections walk = probe_directions(t2m::read_joints_npy(out() / "new_joints" / (row_of(rows, "walk_old").id + ".npy")));
  EXPECT_GT(walk.forward_m, 0.5f);
}

TEST_F(DatasetBuildReal, SameSeedSameDatasetWhateverTheThreads) {
  BuildConfig c;
  c.sources = {tmp_->path / "bandai"};
  c.out = tmp_->path / "out_one_thread";
  c.seed = 7;
  c.threads = 1;
  c.progress = false;
  c.log = nullptr;
  build_dataset(c);
  for (const char* f : {"train.txt", "val.txt", "test.txt", "index.csv", "texts/000003.txt", "texts/M000010.txt",
                        "new_joint_vecs/000005.npy", "Mean.npy", "Std.npy"}) {
    std::ifstream a(out() / f, std::ios::binary), b(c.out / f, std::ios::binary);
    const std::string sa((std::istreambuf_iterator<char>(a)), {}), sb((std::istreambuf_iterator<char>(b)), {});
    // (train and val are empty here: each content has a single take, which goes to test)
    if (std::string(f) != "train.txt" && std::string(f) != "val.txt") {
      EXPECT_FALSE(sa.empty()) << f;
    }
    EXPECT_EQ(sa, sb) << f;
  }
}
