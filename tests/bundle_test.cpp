// model/bundle.h: every invalid bundle first (each error names the file and field, all problems at
// once), then writing and loading a valid one (fixture weights, F32 and F16) and the expected names.
#include "model/bundle.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <limits>
#include <sstream>

#include <nlohmann/json.hpp>

#include "bundle_fixture.h"
#include "expect_error.h"
#include "skeleton/error.h"
#include "skeleton/npy.h"

namespace t2m {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using test::TempDir;

// Writes the fixture bundle to <tmp>/b and returns its path.
fs::path write_valid(const TempDir& tmp, bool f16 = false) {
  auto fb = test::make_fixture_contents(f16);
  const fs::path dir = tmp.path / "b";
  bundle::write_bundle(dir, fb->contents);
  return dir;
}

std::string all_errors(const bundle::CheckReport& r) {
  std::string s;
  for (const auto& e : r.errors) s += e + "\n";
  return s;
}

bool has_error(const bundle::CheckReport& r, const std::string& a, const std::string& b = "") {
  for (const auto& e : r.errors)
    if (e.find(a) != std::string::npos && e.find(b) != std::string::npos) return true;
  return false;
}

json read_json(const fs::path& p) {
  std::ifstream in(p);
  return json::parse(in);
}
void write_text(const fs::path& p, const std::string& s) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << s;
}
void edit_json(const fs::path& dir, const std::function<void(json&)>& f) {
  json j = read_json(dir / "bundle.json");
  f(j);
  write_text(dir / "bundle.json", j.dump(2));
}
// Rewrites a data file and fixes its manifest entry, so that only the content is wrong.
void replace_file_fix_manifest(const fs::path& dir, const std::string& name, const std::function<void()>& write) {
  write();
  edit_json(dir, [&](json& j) {
    j["manifest"][name] = {{"sha256", bundle::sha256_file(dir / name)}, {"bytes", fs::file_size(dir / name)}};
  });
}

// ---- invalid bundles ---------------------------------------------------------------------------

TEST(BundleInvalid, MissingFolder) {
  TempDir tmp;
  const auto r = bundle::check_bundle(tmp.path / "nope");
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(has_error(r, "nope", "no such bundle folder")) << all_errors(r);
  EXPECT_THROW(bundle::load_bundle(tmp.path / "nope"), Error);
}

TEST(BundleInvalid, MissingJson) {
  T2M_REQUIRE_FIXTURE_BUNDLE();
  TempDir tmp;
  const fs::path dir = write_valid(tmp);
  fs::remove(dir / "bundle.json");
  const auto r = bundle::check_bundle(dir);
  EXPECT_TRUE(has_error(r, "bundle.json", "missing")) << all_errors(r);
}

TEST(BundleInvalid, BadJson) {
  T2M_REQUIRE_FIXTURE_BUNDLE();
  TempDir tmp;
  const fs::path dir = write_valid(tmp);
  write_text(dir / "bundle.json", "{\"format\": \"t2m-bundle\", ");
  const auto r = bundle::check_bundle(dir);
  EXPECT_TRUE(has_error(r, "bundle.json", "not valid JSON")) << all_errors(r);
  write_text(dir / "bundle.json", "[1, 2]");
  EXPECT_TRUE(has_error(bundle::check_bundle(dir), "bundle.json", "JSON object"));
}

TEST(BundleInvalid, UnknownFormatVersion) {
  T2M_REQUIRE_FIXTURE_BUNDLE();
  TempDir tmp;
  const fs::path dir = write_valid(tmp);
  edit_json(dir, [](json& j) { j["format_version"] = 2; });
  const auto r = bundle::check_bundle(dir);
  ASSERT_EQ(r.errors.size(), 1u) << all_errors(r);
  EXPECT_TRUE(has_error(r, "bundle.json: format_version", "unknown format version 2")) << all_errors(r);
  edit_json(dir, [](json& j) { j["format"] = "something-else"; j["format_version"] = 1; });
  EXPECT_TRUE(has_error(bundle::check_bundle(dir), "format", "something-else"));
}

TEST(BundleInvalid, WrongFieldTypesAllReported) {
  T2M_REQUIRE_FIXTURE_BUNDLE();
  TempDir tmp;
  const fs::path dir = write_valid(tmp);
  edit_json(dir, [](json& j) {
    j["feature_dim"] = "263";
    j["fps"] = "fast";
    j["components"] = {"generator", "teleporter"};
    j["provenance"]["commands"] = "not a list";
    j["metrics"] = {{{"name", 3}, {"value", "x"}}};
    j["colour"] = "blue";
    j.erase("min_sample_codes");
  });
  const auto r = bundle::check_bundle(dir);
  EXPECT_TRUE(has_error(r, "feature_dim", "must be an integer")) << all_errors(r);
  EXPECT_TRUE(has_error(r, "fps", "must be a number")) << all_errors(r);
  EXPECT_TRUE(has_error(r, "components[1]", "teleporter")) << all_errors(r);
  EXPECT_TRUE(has_error(r, "provenance.commands", "array")) << all_errors(r);
  EXPECT_TRUE(has_error(r, "metrics[0].name", "string")) << all_errors(r);
  EXPECT_TRUE(has_error(r, "metrics[0].value", "number")) << all_errors(r);
  EXPECT_TRUE(has_error(r, "colour", "unknown field")) << all_errors(r);
  EXPECT_TRUE(has_error(r, "min_sample_codes", "missing")) << all_errors(r);
}

TEST(BundleInvalid, NetworkConfigProblems) {
  T2M_REQUIRE_FIXTURE_BUNDLE();
  TempDir tmp;
  const fs::path dir = write_valid(tmp);
  edit_json(dir, [](json& j) { j["network"].erase("dim_z"); });
  EXPECT_TRUE(has_error(bundle::check_bundle(dir), "network", "dim_z"));
  edit_json(dir, [](json& j) { j["network"]["dim_z"] = -8; });
  EXPECT_TRUE(has_error(bundle::check_bundle(dir), "network", "dim_z"));
}

TEST(BundleInvalid, SkeletonFeatureDimMismatch) {
  T2M_REQUIRE_FIXTURE_BUNDLE();
  TempDir tmp;
  const fs::path dir = write_valid(tmp);
  edit_json(dir, [](json& j) { j["skeleton"] = "kit"; });
  auto r = bundle::check_bundle(dir);
  EXPECT_TRUE(has_error(r, "feature_dim", "does not match the kit skeleton (251)")) << all_errors(r);
  EXPECT_TRUE(has_error(r, "fps", "kit")) << all_errors(r);
  edit_json(dir, [](json& j) { j["skeleton"] = "t2m"; j["feature_dim"] = 251; });
  r = bundle::check_bundle(dir);
  EXPECT_TRUE(has_error(r, "feature_dim", "t2m")) << all_errors(r);
  EXPECT_TRUE(has_error(r, "network.dim_pose", "feature_dim")) << all_errors(r);
  edit_json(dir, [](json& j) { j["feature_dim"] = 263; j["skeleton"] = "horse"; });
  EXPECT_TRUE(has_error(bundle::check_bundle(dir), "skeleton", "horse"));
}

TEST(BundleInvalid, MissingDataFile) {
  T2M_REQUIRE_FIXTURE_BUNDLE();
  TempDir tmp;
  const fs::path dir = write_valid(tmp);
  fs::remove(dir / "word_vectors.npy");
  const auto r = bundle::check_bundle(dir);
  EXPECT_TRUE(has_error(r, "word_vectors.npy", "missing")) << all_errors(r);
}

TEST(BundleInvalid, MeanStdShapeAndValues) {
  T2M_REQUIRE_FIXTURE_BUNDLE();
  TempDir tmp;
  const fs::path dir = write_valid(tmp);
  std::vector<float> small(10, 1.0f);
  replace_file_fix_manifest(dir, "mean.npy", [&] { write_npy(dir / "mean.npy", small.data(), {10}); });
  std::vector<float> std_bad = read_npy(dir / "std.npy").as_float();
  std_bad[7] = std::numeric_limits<float>::quiet_NaN();
  std_bad[9] = 0.0f;
  replace_file_fix_manifest(dir, "std.npy", [&] { write_npy(dir / "std.npy", std_bad.data(), {std_bad.size()}); });
  auto r = bundle::check_bundle(dir);
  EXPECT_TRUE(has_error(r, "mean.npy", "(10), expected (263,)")) << all_errors(r);
  EXPECT_TRUE(has_error(r, "std.npy: [7]", "not finite")) << all_errors(r);
  EXPECT_TRUE(has_error(r, "std.npy: [9]", "> 0")) << all_errors(r);
}

TEST(BundleInvalid, VocabularyProblems) {
  T2M_REQUIRE_FIXTURE_BUNDLE();
  TempDir tmp;
  const fs::path dir = write_valid(tmp);
  std::string words;
  for (const auto& w : test::fixture_words()) words += (w == "unk" ? std::string("a") : w) + "\n";
  replace_file_fix_manifest(dir, "words.txt", [&] { write_text(dir / "words.txt", words); });
  const auto r = bundle::check_bundle(dir);
  EXPECT_TRUE(has_error(r, "words.txt", "duplicate word \"a\"")) << all_errors(r);
  EXPECT_TRUE(has_error(r, "words.txt", "lacks \"unk\"")) << all_errors(r);
}

TEST(BundleInvalid, ChecksumAndSize) {
  T2M_REQUIRE_FIXTURE_BUNDLE();
  TempDir tmp;
  const fs::path dir = write_valid(tmp);
  {  // same size, one byte different
    std::fstream f(dir / "word_vectors.npy", std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(-1, std::ios::end);
    f.put('\x7f');
  }
  auto r = bundle::check_bundle(dir);
  EXPECT_TRUE(has_error(r, "word_vectors.npy", "SHA-256")) << all_errors(r);
  bundle::LoadOptions no_hash;
  no_hash.verify_checksums = false;
  EXPECT_FALSE(has_error(bundle::check_bundle(dir, no_hash), "SHA-256"));
}

TEST(BundleInvalid, TruncatedWeights) {
  T2M_REQUIRE_FIXTURE_BUNDLE();
  TempDir tmp;
  const fs::path dir = write_valid(tmp);
  fs::resize_file(dir / "weights.safetensors", fs::file_size(dir / "weights.safetensors") - 100);
  const auto r = bundle::check_bundle(dir);
  EXPECT_TRUE(has_error(r, "weights.safetensors", "size")) << all_errors(r);  // the manifest
  EXPECT_TRUE(has_error(r, "weights.safetensors", "")) << all_errors(r);
  EXPECT_GE(r.errors.size(), 2u) << all_errors(r);  // and the reader's own complaint
}

TEST(BundleInvalid, WeightsMissingExtraShapeDtypeNanAllAtOnce) {
  T2M_REQUIRE_FIXTURE_BUNDLE();
  TempDir tmp;
  const fs::path dir = write_valid(tmp);
  safetensors::File orig(dir / "weights.safetensors");
  safetensors::Writer w;
  std::vector<float> nan_copy;
  std::vector<double> f64;
  for (const auto& v : orig.tensors()) {
    if (v.name == "seq_pri.mu_net.bias") continue;  // missing
    if (v.name == "att_layer.W_q.bias") {             // wrong shape
      w.add(v.name, v.dtype, {3, 4}, v.data, v.size);
      continue;
    }
    if (v.name == "mov_dec.out_net.bias") {  // wrong dtype
      for (float x : safetensors::decode_f32(v)) f64.push_back(x);
      w.add(v.name, safetensors::Dtype::F64, v.shape, f64.data(), f64.size() * 8);
      continue;
    }
    if (v.name == "text_enc.hidden") {  // NaN
      nan_copy = safetensors::decode_f32(v);
      nan_copy[3] = std::numeric_limits<float>::quiet_NaN();
      w.add(v.name, v.dtype, v.shape, nan_copy.data(), nan_copy.size() * 4);
      continue;
    }
    w.add(v.name, v.dtype, v.shape, v.data, v.size);
  }
  const float extra[2] = {1, 2};
  w.add("seq_dec.surprise.weight", safetensors::Dtype::F32, {2}, extra, sizeof extra);
  // The old file stays mapped by `orig` while the new one is renamed over it.
  replace_file_fix_manifest(dir, "weights.safetensors", [&] { w.write(dir / "weights.safetensors"); });
  const auto r = bundle::check_bundle(dir);
  EXPECT_TRUE(has_error(r, "seq_pri.mu_net.bias", "missing")) << all_errors(r);
  EXPECT_TRUE(has_error(r, "att_layer.W_q.bias", "shape [3, 4], expected [12]")) << all_errors(r);
  EXPECT_TRUE(has_error(r, "mov_dec.out_net.bias", "dtype F64")) << all_errors(r);
  EXPECT_TRUE(has_error(r, "text_enc.hidden", "element 3 is not finite")) << all_errors(r);
  EXPECT_TRUE(has_error(r, "seq_dec.surprise.weight", "unexpected")) << all_errors(r);
  try {
    bundle::load_bundle(dir);
    FAIL() << "load_bundle accepted a broken bundle";
  } catch (const Error& e) {
    const std::string msg = e.what();
    for (const char* name : {"seq_pri.mu_net.bias", "att_layer.W_q.bias", "mov_dec.out_net.bias", "text_enc.hidden",
                             "seq_dec.surprise.weight"})
      EXPECT_NE(msg.find(name), std::string::npos) << name << " not in one message: " << msg;
  }
}

TEST(BundleInvalid, WriteRefusesBadContentsAndNonBundleFolder) {
  T2M_REQUIRE_FIXTURE_BUNDLE();
  TempDir tmp;
  auto fb = test::make_fixture_contents();
  auto bad = fb->contents;
  bad.std[4] = -1.0f;
  bad.mean.resize(5);
  EXPECT_THROW(bundle::write_bundle(tmp.path / "x", bad), Error);
  EXPECT_FALSE(fs::exists(tmp.path / "x"));
  fs::create_directories(tmp.path / "precious");
  write_text(tmp.path / "precious" / "notes.txt", "keep me");
  EXPECT_THROW(bundle::write_bundle(tmp.path / "precious", fb->contents), Error);
  EXPECT_TRUE(fs::exists(tmp.path / "precious" / "notes.txt"));
  EXPECT_THROW(bundle::write_bundle(tmp.path / "no" / "such" / "parent", fb->contents), Error);
}

// ---- valid bundles -----------------------------------------------------------------------------

TEST(Bundle, WriteLoadRoundTrip) {
  T2M_REQUIRE_FIXTURE_BUNDLE();
  TempDir tmp;
  auto fb = test::make_fixture_contents();
  const fs::path dir = tmp.path / "b";
  const bundle::BundleInfo written = bundle::write_bundle(dir, fb->contents);
  EXPECT_EQ(written.manifest.size(), 5u);
  for (const auto& e : fs::directory_iterator(tmp.path)) EXPECT_EQ(e.path().filename(), "b");  // no temp left

  const bundle::Bundle b = bundle::load_bundle(dir);
  EXPECT_EQ(b.info.skeleton, "t2m");
  EXPECT_EQ(b.info.feature_dim, 263);
  EXPECT_EQ(b.info.network, test::fixture_config());
  EXPECT_TRUE(b.info.has(bundle::Component::LengthEstimator));
  EXPECT_EQ(b.info.provenance.source, fb->contents.info.provenance.source);
  EXPECT_FALSE(b.info.provenance.training_time_s.has_value());
  ASSERT_EQ(b.info.metrics.size(), 1u);
  EXPECT_EQ(b.info.metrics[0].name, "FID");
  EXPECT_DOUBLE_EQ(*b.info.metrics[0].conf95, 0.02);
  EXPECT_EQ(b.mean, fb->contents.mean);
  EXPECT_EQ(b.std, fb->contents.std);
  EXPECT_NEAR(b.std[0] * 25.0f, read_npy(test::shared_path("data/humanml3d/Std.npy")).as_float()[0], 1e-7);
  EXPECT_EQ(b.vocabulary.words, test::fixture_words());
  EXPECT_EQ(b.vocabulary.vectors, fb->contents.vocabulary.vectors);
  // Every tensor equals the fixture's, byte for byte.
  for (const auto& v : fb->file->tensors()) {
    const auto* got = b.weights->find(v.name);
    ASSERT_NE(got, nullptr) << v.name;
    EXPECT_EQ(got->shape, v.shape);
    EXPECT_EQ(std::memcmp(got->data, v.data, v.size), 0) << v.name;
  }
  // Writing again replaces the bundle in place.
  fb->contents.info.provenance.data = "second";
  bundle::write_bundle(dir, fb->contents);
  EXPECT_EQ(bundle::load_bundle(dir).info.provenance.data, "second");
}

TEST(Bundle, Float16Storage) {
  T2M_REQUIRE_FIXTURE_BUNDLE();
  TempDir tmp;
  const fs::path dir = write_valid(tmp, true);
  const bundle::Bundle b = bundle::load_bundle(dir);
  EXPECT_EQ(b.info.weights_dtype, safetensors::Dtype::F16);
  safetensors::File fixture(test::shared_path(test::kFixtureWeights));
  const auto half = safetensors::decode_f32(b.weights->at("seq_dec.output.3.weight"));
  const auto full = safetensors::decode_f32(fixture.at("seq_dec.output.3.weight"));
  ASSERT_EQ(half.size(), full.size());
  for (std::size_t i = 0; i < half.size(); ++i) EXPECT_NEAR(half[i], full[i], 1e-3 * std::abs(full[i]) + 1e-7);
  // A bundle that says F32 but stores F16 is refused, naming the tensors.
  edit_json(dir, [](json& j) { j["weights_dtype"] = "F32"; });
  EXPECT_TRUE(has_error(bundle::check_bundle(dir), "seq_dec.output.3.weight", "dtype F16"));
}

TEST(Bundle, ExpectedWeightsOfTheOfficialConfig) {
  const auto all = bundle::expected_weights(
      nets::NetConfig::t2m(),
      {bundle::Component::Generator, bundle::Component::LengthEstimator, bundle::Component::Evaluator});
  auto shape_of = [&](const std::string& name) {
    for (const auto& e : all)
      if (e.name == name) return e.shape;
    return std::vector<std::int64_t>{};
  };
  // docs/official_t2m.md §1 tables.
  EXPECT_EQ(shape_of("text_enc.input_emb.weight"), (std::vector<std::int64_t>{512, 300}));
  EXPECT_EQ(shape_of("seq_pri.gru.0.weight_ih"), (std::vector<std::int64_t>{3072, 1024}));
  EXPECT_EQ(shape_of("seq_post.emb.0.weight"), (std::vector<std::int64_t>{1024, 1536}));
  EXPECT_EQ(shape_of("seq_dec.output.3.bias"), (std::vector<std::int64_t>{512}));
  EXPECT_EQ(shape_of("att_layer.W_k.weight"), (std::vector<std::int64_t>{512, 1024}));
  EXPECT_EQ(shape_of("mov_dec.main.0.weight"), (std::vector<std::int64_t>{512, 512, 4}));
  EXPECT_EQ(shape_of("estimator.output.9.bias"), (std::vector<std::int64_t>{50}));
  EXPECT_EQ(shape_of("seq_pri.positional_encoder.pe"), (std::vector<std::int64_t>{300, 1024}));
  EXPECT_EQ(shape_of("motion_encoder.hidden"), (std::vector<std::int64_t>{2, 1, 1024}));
  EXPECT_EQ(shape_of("movement_encoder.main.0.weight"), (std::vector<std::int64_t>{512, 259, 4}));
  const auto gen_only = bundle::expected_weights(nets::NetConfig::t2m(), {bundle::Component::Generator});
  for (const auto& e : gen_only) {
    const std::string prefix = e.name.substr(0, e.name.find('.'));
    const auto& p = bundle::component_prefixes(bundle::Component::Generator);
    EXPECT_NE(std::find(p.begin(), p.end(), prefix), p.end()) << e.name;
  }
}

// The configs the torch-free table (model/weight_names.cpp) is checked on: the official sizes, the
// bundled model's and edited ones that move every size the shapes derive from.
struct WeightsCase {
  std::string name;
  nets::NetConfig network;
};

std::vector<WeightsCase> weights_cases() {
  std::vector<WeightsCase> cases = {{"t2m", nets::NetConfig::t2m()}, {"kit", nets::NetConfig::kit()}};
  // The bundled model (assets/default): its bundle.json, without loading (load_bundle checks the
  // weights against the very function under test).
  const fs::path bundled = test::source_path("assets/default/bundle.json");
  if (fs::exists(bundled)) {
    std::ifstream in(bundled);
    std::stringstream text;
    text << in.rdbuf();
    std::vector<std::string> errors;
    const bundle::BundleInfo info = bundle::info_from_json(text.str(), bundled.string(), errors);
    EXPECT_TRUE(errors.empty()) << errors.front();
    cases.push_back({"assets/default", info.network});
  }
  // Three GRU layers, odd and all-different sizes (dim_pos_hidden != dim_dec_hidden: the
  // attention query is the decoder's), an odd positional table.
  nets::NetConfig odd;
  odd.n_layers = 3;
  odd.dim_text_hidden = 17;
  odd.dim_att_vec = 13;
  odd.dim_z = 7;
  odd.dim_movement_enc_hidden = 23;
  odd.dim_movement_dec_hidden = 21;
  odd.dim_movement_latent = 19;
  odd.dim_pri_hidden = 27;
  odd.dim_dec_hidden = 29;
  odd.dim_pos_hidden = 31;
  odd.dim_len_hidden = 11;
  odd.dim_coemb_hidden = 9;
  odd.dim_text_hidden_eval = 15;
  odd.dim_motion_hidden_eval = 25;
  odd.max_pe_len = 37;
  cases.push_back({"n_layers 3, odd sizes", odd});
  // Another vocabulary, tagger and pose: dim_word, dim_pos_ohot, num_classes, dim_pose.
  nets::NetConfig text = odd;
  text.n_layers = 1;
  text.dim_word = 50;
  text.dim_pos_ohot = 7;
  text.num_classes = 13;
  text.dim_pose = 67;
  text.unit_length = 2;
  cases.push_back({"n_layers 1, other text and pose sizes", text});
  // Two layers, every size at its smallest valid value.
  nets::NetConfig tiny;
  for (std::int64_t* v : {&tiny.unit_length, &tiny.dim_word, &tiny.dim_pos_ohot, &tiny.dim_text_hidden,
                          &tiny.dim_att_vec, &tiny.dim_z, &tiny.dim_movement_enc_hidden,
                          &tiny.dim_movement_dec_hidden, &tiny.dim_movement_latent, &tiny.dim_pri_hidden,
                          &tiny.dim_dec_hidden, &tiny.dim_pos_hidden, &tiny.dim_len_hidden, &tiny.num_classes,
                          &tiny.dim_coemb_hidden, &tiny.dim_text_hidden_eval, &tiny.dim_motion_hidden_eval,
                          &tiny.max_pe_len})
    *v = 1;
  tiny.n_layers = 2;
  tiny.dim_pose = 5;
  cases.push_back({"n_layers 2, smallest sizes", tiny});
  return cases;
}

std::string components_text(const std::vector<bundle::Component>& components) {
  std::string s;
  for (bundle::Component c : components) s += (s.empty() ? "" : ",") + std::string(bundle::component_name(c));
  return "{" + s + "}";
}

TEST(Bundle, ExpectedWeightsTableEqualsTheModules) {
  using bundle::Component;
  // Each component alone, all three, and an unordered list with a repeat (the order is always
  // generator, estimator, evaluator), and none.
  const std::vector<std::vector<Component>> subsets = {
      {Component::Generator},
      {Component::LengthEstimator},
      {Component::Evaluator},
      {Component::Generator, Component::LengthEstimator, Component::Evaluator},
      {Component::Evaluator, Component::Generator, Component::Evaluator},
      {}};
  for (const WeightsCase& c : weights_cases()) {
    for (const auto& components : subsets) {
      SCOPED_TRACE(c.name + " " + components_text(components));
      const auto table = bundle::expected_weights(c.network, components);
      const auto modules = bundle::expected_weights_from_modules(c.network, components);
      EXPECT_EQ(table.size(), modules.size());
      EXPECT_EQ(table.empty(), components.empty());
      for (std::size_t i = 0; i < std::min(table.size(), modules.size()); ++i) {
        EXPECT_EQ(table[i].name, modules[i].name) << "entry " << i;
        EXPECT_EQ(table[i].shape, modules[i].shape) << modules[i].name;
      }
      for (std::size_t i = table.size(); i < modules.size(); ++i) ADD_FAILURE() << "table lacks " << modules[i].name;
      for (std::size_t i = modules.size(); i < table.size(); ++i) ADD_FAILURE() << "table adds " << table[i].name;
    }
  }
}

TEST(Bundle, ExpectedWeightsRefuseAnInvalidNetwork) {
  const std::vector<bundle::Component> all = {bundle::Component::Generator, bundle::Component::LengthEstimator,
                                              bundle::Component::Evaluator};
  nets::NetConfig no_layers = nets::NetConfig::t2m();
  no_layers.n_layers = 0;
  test::expect_error_with([&] { bundle::expected_weights(no_layers, all); }, {"network", "n_layers"});
  nets::NetConfig no_pose = nets::NetConfig::t2m();
  no_pose.dim_pose = 4;  // nothing left for the snippet encoder beside the foot contacts
  test::expect_error_with([&] { bundle::expected_weights(no_pose, {bundle::Component::Evaluator}); },
                          {"network", "dim_pose"});
  nets::NetConfig negative = nets::NetConfig::t2m();
  negative.dim_z = -3;
  test::expect_error_with([&] { bundle::expected_weights(negative, {bundle::Component::Generator}); },
                          {"network", "dim_z"});
  // Refused before anything is built, whatever the components.
  test::expect_error_with([&] { bundle::expected_weights(no_layers, {}); }, {"network", "n_layers"});
  // As the modules' version refuses it.
  EXPECT_THROW(bundle::expected_weights_from_modules(no_layers, all), Error);
}

}  // namespace
}  // namespace t2m
