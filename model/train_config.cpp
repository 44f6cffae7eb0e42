#include "model/train_config.h"

#include <fstream>
#include <functional>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>

#include "skeleton/error.h"

namespace t2m::train {
namespace {

using json = nlohmann::json;

// One settable key: reads its value from JSON (checking the type) and writes it back.
struct Key {
  std::function<void(const json&, const std::string& where)> set;
  std::function<json()> get;
};
using Keys = std::map<std::string, Key>;

std::string where_of(const std::string& prefix, const std::string& key) {
  return prefix.empty() ? key : prefix + "." + key;
}

template <typename T>
Key int_key(T& field, const std::string& source) {
  return {[&field, source](const json& v, const std::string& where) {
            if (!v.is_number_integer()) fail(source, where, "expected an integer, got " + v.dump());
            field = static_cast<T>(v.get<std::int64_t>());
          },
          [&field] { return json(field); }};
}

Key real_key(double& field, const std::string& source) {
  return {[&field, source](const json& v, const std::string& where) {
            if (!v.is_number()) fail(source, where, "expected a number, got " + v.dump());
            field = v.get<double>();
          },
          [&field] { return json(field); }};
}

Key bool_key(bool& field, const std::string& source) {
  return {[&field, source](const json& v, const std::string& where) {
            if (!v.is_boolean()) fail(source, where, "expected true or false, got " + v.dump());
            field = v.get<bool>();
          },
          [&field] { return json(field); }};
}

Keys stage_keys(StageConfig& s, const std::string& source, bool with_epochs = true) {
  Keys k;
  if (with_epochs) k["epochs"] = int_key(s.epochs, source);
  k["batch_size"] = int_key(s.batch_size, source);
  k["lr"] = real_key(s.lr, source);
  k["grad_clip"] = real_key(s.grad_clip, source);
  k["max_batches"] = int_key(s.max_batches, source);
  k["val_batches"] = int_key(s.val_batches, source);
  return k;
}

struct Schema {
  Keys top;
  std::map<std::string, Keys> sections;
};

Schema schema(TrainConfig& c, const std::string& source) {
  Schema s;
  s.top["seed"] = int_key(c.seed, source);
  s.top["threads"] = int_key(c.threads, source);
  s.top["checkpoint_every"] = int_key(c.checkpoint_every, source);
  s.top["bundle_f16"] = bool_key(c.bundle_f16, source);
  s.top["min_length"] = int_key(c.min_length, source);
  s.top["feat_bias"] = real_key(c.feat_bias, source);
  s.top["feat_bias_applications"] = int_key(c.feat_bias_applications, source);

  Keys ae = stage_keys(c.autoencoder, source);
  ae["window"] = int_key(c.window, source);
  ae["lambda_sparsity"] = real_key(c.lambda_sparsity, source);
  ae["lambda_smooth"] = real_key(c.lambda_smooth, source);
  s.sections["autoencoder"] = ae;
  s.sections["length"] = stage_keys(c.length, source);
  Keys gen = stage_keys(c.generator, source, false);
  gen["max_sub_epochs"] = int_key(c.generator.epochs, source);
  gen["mov_dec_lr_scale"] = real_key(c.mov_dec_lr_scale, source);
  gen["lambda_kld"] = real_key(c.lambda_kld, source);
  gen["tf_ratio"] = real_key(c.tf_ratio, source);
  gen["schedule_start"] = int_key(c.schedule_start, source);
  gen["schedule_end"] = int_key(c.schedule_end, source);
  gen["patience"] = int_key(c.patience, source);
  gen["max_rise"] = real_key(c.max_rise, source);
  gen["bucket_epochs"] = int_key(c.bucket_epochs, source);
  gen["bucket_balance"] = real_key(c.bucket_balance, source);
  gen["bucket_max_repeat"] = int_key(c.bucket_max_repeat, source);
  s.sections["generator"] = gen;
  Keys ev = stage_keys(c.evaluator, source);
  ev["margin"] = real_key(c.margin, source);
  s.sections["evaluator"] = ev;
  return s;
}

void apply(const Keys& keys, const json& object, const std::string& source, const std::string& prefix) {
  if (!object.is_object()) fail(source, prefix, "expected a JSON object, got " + object.dump());
  for (const auto& [key, value] : object.items()) {
    const auto it = keys.find(key);
    if (it == keys.end()) fail(source, where_of(prefix, key), "unknown key");
    it->second.set(value, where_of(prefix, key));
  }
}

}  // namespace

TrainConfig TrainConfig::t2m() { return TrainConfig{}; }

TrainConfig TrainConfig::kit() {
  TrainConfig c;
  c.dataset = "kit";
  c.network = nets::NetConfig::kit();
  c.min_length = 24;
  c.lambda_kld = 0.005;
  c.schedule_start = 6;
  return c;
}

void TrainConfig::validate(const std::string& source) const {
  network.validate(source + ": network");
  auto positive = [&](long long v, const std::string& field) {
    if (v < 1) fail(source, field, "must be positive, got " + std::to_string(v));
  };
  auto non_negative = [&](double v, const std::string& field) {
    if (!(v >= 0.0)) fail(source, field, "must not be negative");
  };
  const std::pair<const StageConfig*, const char*> stages[] = {
      {&autoencoder, "autoencoder"}, {&length, "length"}, {&generator, "generator"}, {&evaluator, "evaluator"}};
  for (const auto& [s, name] : stages) {
    const std::string n = name;
    positive(s->epochs, n + (s == &generator ? ".max_sub_epochs" : ".epochs"));
    positive(s->batch_size, n + ".batch_size");
    if (!(s->lr > 0.0)) fail(source, n + ".lr", "must be positive");
    non_negative(s->grad_clip, n + ".grad_clip");
    non_negative(s->max_batches, n + ".max_batches");
    non_negative(s->val_batches, n + ".val_batches");
  }
  if (evaluator.batch_size < 2) fail(source, "evaluator.batch_size", "needs at least 2 (shifted negatives)");
  if (threads < 0) fail(source, "threads", "must not be negative");
  positive(checkpoint_every, "checkpoint_every");
  positive(min_length, "min_length");
  if (window < 4 || window % 4 != 0) fail(source, "autoencoder.window", "must be a positive multiple of 4");
  if (!(feat_bias > 0.0)) fail(source, "feat_bias", "must be positive");
  non_negative(feat_bias_applications, "feat_bias_applications");
  if (schedule_start < 1 || schedule_end < schedule_start || schedule_end * network.unit_length > 196)
    fail(source, "generator.schedule_start", "need 1 <= schedule_start <= schedule_end <= 49");
  if (!(tf_ratio >= 0.0 && tf_ratio <= 1.0)) fail(source, "generator.tf_ratio", "must lie in [0, 1]");
  non_negative(lambda_kld, "generator.lambda_kld");
  non_negative(mov_dec_lr_scale, "generator.mov_dec_lr_scale");
  non_negative(patience, "generator.patience");
  non_negative(bucket_epochs, "generator.bucket_epochs");
  if (!(bucket_balance >= 0.0 && bucket_balance <= 2.0)) fail(source, "generator.bucket_balance", "must lie in [0, 2]");
  if (!(bucket_max_repeat >= 1 && bucket_max_repeat <= 32))
    fail(source, "generator.bucket_max_repeat", "must lie in [1, 32]");
  if (!(margin > 0.0)) fail(source, "evaluator.margin", "must be positive");
}

TrainConfig config_from_json(const std::string& text, const std::string& source, TrainConfig base) {
  json doc;
  try {
    doc = json::parse(text);
  } catch (const json::exception& e) {
    fail(source, "", std::string("not valid JSON: ") + e.what());
  }
  if (!doc.is_object()) fail(source, "", "expected a JSON object");
  TrainConfig c = base;
  if (doc.contains("dataset")) {
    const json& d = doc["dataset"];
    if (!d.is_string() || (d != "t2m" && d != "kit")) fail(source, "dataset", "expected \"t2m\" or \"kit\", got " + d.dump());
    c = d == "kit" ? TrainConfig::kit() : TrainConfig::t2m();
  }
  Schema s = schema(c, source);
  for (const auto& [key, value] : doc.items()) {
    if (key == "dataset") continue;
    if (key == "network") {
      if (!value.is_object()) fail(source, "network", "expected a JSON object");
      json merged = c.network.to_json();
      for (const auto& [k, v] : value.items()) {
        if (!merged.contains(k)) fail(source, "network." + k, "unknown key");
        if (!v.is_number_integer()) fail(source, "network." + k, "expected an integer, got " + v.dump());
        merged[k] = v;
      }
      c.network = nets::NetConfig::from_json(merged, source + ": network");
      continue;
    }
    if (const auto top = s.top.find(key); top != s.top.end()) {
      top->second.set(value, key);
      continue;
    }
    const auto section = s.sections.find(key);
    if (section == s.sections.end()) fail(source, key, "unknown key");
    apply(section->second, value, source, key);
  }
  c.validate(source);
  return c;
}

TrainConfig read_config(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) fail(path.string(), "", "cannot open the config file");
  std::stringstream ss;
  ss << in.rdbuf();
  return config_from_json(ss.str(), path.string());
}

std::string config_to_json(const TrainConfig& config) {
  TrainConfig c = config;
  Schema s = schema(c, "");
  json out = json::object();
  out["dataset"] = c.dataset;
  out["network"] = c.network.to_json();
  for (const auto& [key, k] : s.top) out[key] = k.get();
  for (const auto& [name, keys] : s.sections) {
    json section = json::object();
    for (const auto& [key, k] : keys) section[key] = k.get();
    out[name] = section;
  }
  return out.dump(2);
}

}  // namespace t2m::train
