// app/sample_export.h: what `t2m sample` and the viewer write for one sample, on the real HumanML3D
// sample 012314 (features and joints as a generated sample holds them): a missing folder and
// attention of the wrong size first, then the files, their round trip and the JSON's fields.
#include "app/sample_export.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include <nlohmann/json.hpp>

#include "bundle_fixture.h"
#include "expect_error.h"
#include "skeleton/npy.h"

namespace t2m {
namespace {

namespace fs = std::filesystem;

constexpr const char* kFeatures = "data/humanml3d/new_joint_vecs/012314.npy";
constexpr const char* kJoints = "data/humanml3d/new_joints/012314.npy";

struct Fixture {
  sampler::TextInput text;
  sampler::Sample sample;
  Fixture() {
    text.text = "a person walks forward";
    text.tokens = {"a/DET", "person/NOUN", "walk/VERB", "forward/ADV"};
    text.cap_len = 6;
    sample.index = 2;
    sample.features = read_features_npy(test::shared_path(kFeatures));
    sample.joints = read_joints_npy(test::shared_path(kJoints));
    sample.frames = sample.features.num_frames / 4 * 4;
    sample.codes = sample.frames / 4;
    sample.length_sampled = true;
    sample.length_draws = 1;
    sample.attention.assign(static_cast<std::size_t>(sample.codes * text.cap_len), 1.0f / text.cap_len);
  }
};

app::SampleExport where_in(const fs::path& dir) {
  app::SampleExport w;
  w.dir = dir;
  w.stem = "sample_02";
  w.seed = 7;
  w.bundle = dir / "bundle";
  w.threads = 2;
  w.precision = "fp16";
  return w;
}

TEST(SampleExport, BadFolderAndAttentionAreNamed) {
  T2M_REQUIRE_SHARED(kFeatures);
  T2M_REQUIRE_SHARED(kJoints);
  Fixture f;
  test::TempDir tmp;
  test::expect_error_with([&] { app::write_sample_files(where_in(tmp.path / "missing"), f.text, f.sample); },
                          {"missing", "does not exist"});
  f.sample.attention.pop_back();
  test::expect_error_with([&] { app::write_sample_files(where_in(tmp.path), f.text, f.sample); },
                          {"sample_02", "attention"});
  EXPECT_TRUE(fs::is_empty(tmp.path));  // nothing written for a bad sample
}

TEST(SampleExport, WritesEveryFileAndRecordsHowItWasMade) {
  T2M_REQUIRE_SHARED(kFeatures);
  T2M_REQUIRE_SHARED(kJoints);
  const Fixture f;
  test::TempDir tmp;
  const auto written = app::write_sample_files(where_in(tmp.path), f.text, f.sample);
  ASSERT_EQ(written.size(), 4u);
  for (const fs::path& p : written) EXPECT_TRUE(fs::exists(p)) << p;
  const FeatureMotion features = read_features_npy(tmp.path / "sample_02_features.npy");
  EXPECT_EQ(features.values, f.sample.features.values);
  const JointMotion joints = read_joints_npy(tmp.path / "sample_02_joints.npy");
  EXPECT_EQ(joints.positions, f.sample.joints.positions);
  EXPECT_TRUE(fs::file_size(tmp.path / "sample_02.bvh") > 0);

  std::ifstream in(tmp.path / "sample_02.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j.at("text"), "a person walks forward");
  EXPECT_EQ(j.at("tokens").size(), 4u);
  EXPECT_EQ(j.at("sample"), 2);
  EXPECT_EQ(j.at("seed"), 7);
  EXPECT_EQ(j.at("sample_seed"), sampler::sample_seed(7, 2));
  EXPECT_EQ(j.at("length").at("frames"), f.sample.frames);
  EXPECT_EQ(j.at("length").at("codes"), f.sample.codes);
  EXPECT_EQ(j.at("threads"), 2);
  EXPECT_EQ(j.at("precision"), "fp16");  // the arithmetic is part of what reproduces a sample
  EXPECT_EQ(j.at("bundle"), fs::absolute(tmp.path / "bundle").string());
}

TEST(SampleExport, WritesOnlyWhatIsAskedFor) {
  T2M_REQUIRE_SHARED(kFeatures);
  T2M_REQUIRE_SHARED(kJoints);
  const Fixture f;
  test::TempDir tmp;
  app::SampleExport w = where_in(tmp.path);
  w.features = w.bvh = w.json = false;
  const auto written = app::write_sample_files(w, f.text, f.sample);
  ASSERT_EQ(written.size(), 1u);
  EXPECT_EQ(written[0].filename(), "sample_02_joints.npy");
}

TEST(SampleExport, FormatListsAndBadOnesAreNamed) {
  app::SampleExport w;
  test::expect_error_with([&] { app::parse_export_formats("npy,fbx", w); }, {"--format", "'fbx'"});
  test::expect_error_with([&] { app::parse_export_formats(",", w); }, {"--format", "no format"});
  app::parse_export_formats("npy,glb", w);
  EXPECT_TRUE(w.features && w.joints && w.glb);
  EXPECT_FALSE(w.bvh || w.gltf);
  app::parse_export_formats("bvh,gltf,joints", w);
  EXPECT_TRUE(w.bvh && w.gltf && w.joints);
  EXPECT_FALSE(w.features || w.glb);
}

TEST(SampleExport, GltfAndOtherRatesWithBadRatesNamed) {
  T2M_REQUIRE_SHARED(kFeatures);
  T2M_REQUIRE_SHARED(kJoints);
  const Fixture f;
  test::TempDir tmp;
  app::SampleExport w = where_in(tmp.path);
  w.glb = w.gltf = true;
  for (double bad : {-1.0, 241.0}) {
    w.fps = bad;
    test::expect_error_with([&] { app::write_sample_files(w, f.text, f.sample); }, {"sample_02", "fps", "out of range"});
  }
  EXPECT_TRUE(fs::is_empty(tmp.path));
  w.fps = 30.0;
  const auto written = app::write_sample_files(w, f.text, f.sample);
  ASSERT_EQ(written.size(), 6u);
  EXPECT_EQ(written[3].filename(), "sample_02.glb");
  EXPECT_EQ(written[4].filename(), "sample_02.gltf");
  // Joints at 30 fps over the same duration; features stay the model's frames.
  const JointMotion joints = read_joints_npy(tmp.path / "sample_02_joints.npy");
  const int F = f.sample.joints.num_frames;
  EXPECT_EQ(joints.num_frames, static_cast<int>(std::ceil((F - 1) * 1.5 - 1e-6)) + 1);
  EXPECT_EQ(read_features_npy(tmp.path / "sample_02_features.npy").num_frames, f.sample.features.num_frames);
  std::ifstream in(tmp.path / "sample_02.json");
  EXPECT_EQ(nlohmann::json::parse(in).at("export_fps"), 30.0);
}

}  // namespace
}  // namespace t2m
