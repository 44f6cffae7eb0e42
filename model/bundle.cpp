#include "model/bundle.h"

#include <openssl/evp.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <set>
#include <sstream>
#include <system_error>

#include <nlohmann/json.hpp>

#include "model/runtime/thread_pool.h"
#include "skeleton/atomic_file.h"
#include "skeleton/error.h"
#include "skeleton/npy.h"
#include "skeleton/skeleton_def.h"

namespace t2m::bundle {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr std::size_t kHashChunk = 1 << 20;

// Collects "file: field: problem" lines.
class Problems {
 public:
  Problems(std::vector<std::string>& out, std::string file) : out_(out), file_(std::move(file)) {}
  void add(const std::string& field, const std::string& problem) {
    out_.push_back(error_message(file_, field, problem));
  }
  std::size_t count() const { return out_.size(); }

 private:
  std::vector<std::string>& out_;
  std::string file_;
};

std::string join_lines(const std::vector<std::string>& lines) {
  std::string out;
  for (const auto& l : lines) out += (out.empty() ? "" : "\n") + l;
  return out;
}

bool all_finite(const std::vector<float>& v, std::size_t* first_bad = nullptr) {
  for (std::size_t i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i])) {
      if (first_bad) *first_bad = i;
      return false;
    }
  return true;
}

// Typed field readers: they record a problem and return nullopt when the field is absent or of the
// wrong type.
const json* field(const json& obj, const char* name, Problems& p, const std::string& where, bool required = true) {
  const auto it = obj.find(name);
  if (it == obj.end()) {
    if (required) p.add(where + name, "missing");
    return nullptr;
  }
  return &*it;
}

std::optional<std::int64_t> get_int(const json& obj, const char* name, Problems& p, const std::string& where = "") {
  const json* v = field(obj, name, p, where);
  if (!v) return std::nullopt;
  if (!v->is_number_integer()) {
    p.add(where + name, "must be an integer, got " + v->dump());
    return std::nullopt;
  }
  return v->get<std::int64_t>();
}

std::optional<double> get_number(const json& obj, const char* name, Problems& p, const std::string& where = "") {
  const json* v = field(obj, name, p, where);
  if (!v) return std::nullopt;
  if (!v->is_number()) {
    p.add(where + name, "must be a number, got " + v->dump());
    return std::nullopt;
  }
  return v->get<double>();
}

std::optional<std::string> get_string(const json& obj, const char* name, Problems& p, const std::string& where = "",
                                      bool required = true) {
  const json* v = field(obj, name, p, where, required);
  if (!v) return std::nullopt;
  if (!v->is_string()) {
    p.add(where + name, "must be a string, got " + v->dump());
    return std::nullopt;
  }
  return v->get<std::string>();
}

bool is_hex64(const std::string& s) {
  return s.size() == 64 &&
         std::all_of(s.begin(), s.end(), [](char c) { return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'); });
}

const std::set<std::string>& known_top_level() {
  static const std::set<std::string> keys = {"format",      "format_version",   "skeleton",      "feature_dim",
                                             "unit_length", "fps",              "min_sample_codes",
                                             "weights_dtype", "components",     "network",       "vocabulary",
                                             "provenance",  "metrics",          "manifest"};
  return keys;
}

std::string now_iso8601() {
  const std::time_t t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

}  // namespace

const std::vector<std::string>& data_files() {
  static const std::vector<std::string> files = {kMeanFile, kStdFile, kWeightsFile, kVectorsFile, kWordsFile};
  return files;
}

const std::vector<std::string>& optional_files() {
  static const std::vector<std::string> files = {kCaptionWordsFile};
  return files;
}

const char* component_name(Component component) {
  switch (component) {
    case Component::Generator: return "generator";
    case Component::LengthEstimator: return "length_estimator";
    case Component::Evaluator: return "evaluator";
  }
  return "?";
}

std::optional<Component> parse_component(const std::string& name) {
  for (Component c : {Component::Generator, Component::LengthEstimator, Component::Evaluator})
    if (name == component_name(c)) return c;
  return std::nullopt;
}

const std::vector<std::string>& component_prefixes(Component component) {
  static const std::vector<std::string> gen = {"text_enc", "seq_pri", "seq_post", "seq_dec",
                                               "att_layer", "mov_enc", "mov_dec"};
  static const std::vector<std::string> est = {"estimator"};
  static const std::vector<std::string> ev = {"text_encoder", "motion_encoder", "movement_encoder"};
  switch (component) {
    case Component::Generator: return gen;
    case Component::LengthEstimator: return est;
    case Component::Evaluator: return ev;
  }
  return gen;
}

bool BundleInfo::has(Component component) const {
  return std::find(components.begin(), components.end(), component) != components.end();
}

BundleInfo BundleInfo::t2m() {
  BundleInfo info;
  info.components = {Component::Generator, Component::LengthEstimator, Component::Evaluator};
  info.network = nets::NetConfig::t2m();
  return info;
}

BundleInfo BundleInfo::kit() {
  BundleInfo info = t2m();
  info.skeleton = "kit";
  info.feature_dim = 251;
  info.fps = 12.5;
  info.min_sample_codes = 6;
  info.network = nets::NetConfig::kit();
  return info;
}

// ---- bundle.json -------------------------------------------------------------------------------

std::string info_to_json(const BundleInfo& info) {
  json j = json::object();
  j["format"] = kFormatName;
  j["format_version"] = info.format_version;
  j["skeleton"] = info.skeleton;
  j["feature_dim"] = info.feature_dim;
  j["unit_length"] = info.unit_length;
  j["fps"] = info.fps;
  j["min_sample_codes"] = info.min_sample_codes;
  j["weights_dtype"] = std::string(safetensors::dtype_name(info.weights_dtype));
  j["components"] = json::array();
  for (Component c : info.components) j["components"].push_back(component_name(c));
  j["network"] = info.network.to_json();
  j["vocabulary"] = {{"size", info.vocabulary_size}, {"dim", info.network.dim_word}};
  json prov = json::parse(info.provenance.extra_json.empty() ? "{}" : info.provenance.extra_json);
  prov["source"] = info.provenance.source;
  prov["data"] = info.provenance.data;
  prov["commands"] = info.provenance.commands;
  prov["code_version"] = info.provenance.code_version;
  prov["created"] = info.provenance.created;
  prov["training_time_s"] = info.provenance.training_time_s ? json(*info.provenance.training_time_s) : json(nullptr);
  j["provenance"] = prov;
  j["metrics"] = json::array();
  for (const Metric& m : info.metrics) {
    json e = {{"name", m.name}, {"value", m.value}};
    if (m.conf95) e["conf95"] = *m.conf95;
    if (!m.split.empty()) e["split"] = m.split;
    if (!m.note.empty()) e["note"] = m.note;
    j["metrics"].push_back(e);
  }
  j["manifest"] = json::object();
  for (const FileEntry& f : info.manifest) j["manifest"][f.name] = {{"sha256", f.sha256}, {"bytes", f.bytes}};
  return j.dump(2) + "\n";
}

namespace {

// Parses the provenance object into `out`; unknown keys go to extra_json.
void parse_provenance(const json& j, Provenance& out, Problems& p) {
  if (!j.is_object()) {
    p.add("provenance", "must be an object");
    return;
  }
  const std::string w = "provenance.";
  if (auto s = get_string(j, "source", p, w)) out.source = *s;
  if (auto s = get_string(j, "data", p, w)) out.data = *s;
  if (auto s = get_string(j, "code_version", p, w)) out.code_version = *s;
  if (auto s = get_string(j, "created", p, w)) out.created = *s;
  if (const json* c = field(j, "commands", p, w)) {
    if (!c->is_array()) {
      p.add("provenance.commands", "must be an array of strings");
    } else {
      for (std::size_t i = 0; i < c->size(); ++i) {
        if (!(*c)[i].is_string())
          p.add("provenance.commands[" + std::to_string(i) + "]", "must be a string, got " + (*c)[i].dump());
        else
          out.commands.push_back((*c)[i].get<std::string>());
      }
    }
  }
  if (const json* t = field(j, "training_time_s", p, w)) {
    if (t->is_null()) {
      out.training_time_s.reset();
    } else if (!t->is_number() || t->get<double>() < 0 || !std::isfinite(t->get<double>())) {
      p.add("provenance.training_time_s", "must be a number >= 0 or null, got " + t->dump());
    } else {
      out.training_time_s = t->get<double>();
    }
  }
  json extra = json::object();
  for (auto it = j.begin(); it != j.end(); ++it) {
    static const std::set<std::string> known = {"source", "data", "commands", "code_version", "created",
                                                "training_time_s"};
    if (!known.count(it.key())) extra[it.key()] = it.value();
  }
  out.extra_json = extra.dump();
}

void parse_metrics(const json& j, std::vector<Metric>& out, Problems& p) {
  if (!j.is_array()) {
    p.add("metrics", "must be an array");
    return;
  }
  for (std::size_t i = 0; i < j.size(); ++i) {
    const std::string w = "metrics[" + std::to_string(i) + "].";
    const json& e = j[i];
    if (!e.is_object()) {
      p.add("metrics[" + std::to_string(i) + "]", "must be an object");
      continue;
    }
    Metric m;
    if (auto s = get_string(e, "name", p, w)) m.name = *s;
    if (auto v = get_number(e, "value", p, w)) m.value = *v;
    if (e.contains("conf95")) {
      if (auto v = get_number(e, "conf95", p, w)) m.conf95 = *v;
    }
    if (auto s = get_string(e, "split", p, w, false)) m.split = *s;
    if (auto s = get_string(e, "note", p, w, false)) m.note = *s;
    for (auto it = e.begin(); it != e.end(); ++it)
      if (it.key() != "name" && it.key() != "value" && it.key() != "conf95" && it.key() != "split" &&
          it.key() != "note")
        p.add(w + it.key(), "unknown field");
    out.push_back(m);
  }
}

void parse_manifest(const json& j, std::vector<FileEntry>& out, Problems& p) {
  if (!j.is_object()) {
    p.add("manifest", "must be an object");
    return;
  }
  for (const std::string& name : data_files())
    if (!j.contains(name)) p.add("manifest." + name, "missing");
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string w = "manifest." + it.key();
    if (std::find(data_files().begin(), data_files().end(), it.key()) == data_files().end() &&
        std::find(optional_files().begin(), optional_files().end(), it.key()) == optional_files().end()) {
      p.add(w, "not a bundle file");
      continue;
    }
    if (!it->is_object()) {
      p.add(w, "must be an object {sha256, bytes}");
      continue;
    }
    FileEntry f;
    f.name = it.key();
    auto sha = get_string(*it, "sha256", p, w + ".");
    if (sha && !is_hex64(*sha)) p.add(w + ".sha256", "must be 64 lower-case hex digits");
    if (sha) f.sha256 = *sha;
    auto bytes = get_int(*it, "bytes", p, w + ".");
    if (bytes && *bytes < 0) p.add(w + ".bytes", "must be >= 0");
    if (bytes) f.bytes = static_cast<std::uint64_t>(*bytes);
    out.push_back(f);
  }
}

}  // namespace

BundleInfo info_from_json(const std::string& text, const std::string& source, std::vector<std::string>& errors) {
  Problems p(errors, source);
  BundleInfo info;
  info.components.clear();
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {  // parse_error, and out_of_range for numbers like 1e999
    p.add("", std::string("not valid JSON: ") + e.what());
    return info;
  }
  if (!j.is_object()) {
    p.add("", "must be a JSON object");
    return info;
  }
  for (auto it = j.begin(); it != j.end(); ++it)
    if (!known_top_level().count(it.key())) p.add(it.key(), "unknown field");

  if (auto f = get_string(j, "format", p)) {
    if (*f != kFormatName) p.add("format", "is \"" + *f + "\", expected \"" + kFormatName + "\"");
  }
  const std::size_t before_version = p.count();
  if (auto v = get_int(j, "format_version", p)) {
    if (*v != kFormatVersion) {
      p.add("format_version", "unknown format version " + std::to_string(*v) + " (this build reads version " +
                                  std::to_string(kFormatVersion) + ")");
      return info;  // the rest may mean something else in another version
    }
    info.format_version = static_cast<int>(*v);
  }
  if (p.count() != before_version) return info;

  const SkeletonDef* skel = nullptr;
  if (auto s = get_string(j, "skeleton", p)) {
    if (*s != "t2m" && *s != "kit") {
      p.add("skeleton", "is \"" + *s + "\", expected \"t2m\" or \"kit\"");
    } else {
      info.skeleton = *s;
      skel = &skeleton_by_name(*s);
    }
  }
  if (auto v = get_int(j, "feature_dim", p)) {
    info.feature_dim = static_cast<int>(*v);
    if (skel && *v != skel->feature_dim())
      p.add("feature_dim", std::to_string(*v) + " does not match the " + skel->name + " skeleton (" +
                               std::to_string(skel->feature_dim()) + ")");
  }
  if (auto v = get_int(j, "unit_length", p)) {
    info.unit_length = static_cast<int>(*v);
    if (*v < 1) p.add("unit_length", "must be >= 1");
  }
  if (auto v = get_number(j, "fps", p)) {
    info.fps = *v;
    if (!(*v > 0) || !std::isfinite(*v))
      p.add("fps", "must be > 0");
    else if (skel && std::abs(*v - skel->fps) > 1e-6)
      p.add("fps", std::to_string(*v) + " does not match the " + skel->name + " skeleton (" +
                       std::to_string(skel->fps) + ")");
  }
  if (auto v = get_int(j, "min_sample_codes", p)) {
    info.min_sample_codes = static_cast<int>(*v);
    if (*v < 0) p.add("min_sample_codes", "must be >= 0");
  }
  if (auto s = get_string(j, "weights_dtype", p)) {
    if (*s == "F32")
      info.weights_dtype = safetensors::Dtype::F32;
    else if (*s == "F16")
      info.weights_dtype = safetensors::Dtype::F16;
    else
      p.add("weights_dtype", "is \"" + *s + "\", expected \"F32\" or \"F16\"");
  }
  if (const json* c = field(j, "components", p, "")) {
    if (!c->is_array()) {
      p.add("components", "must be an array of strings");
    } else {
      for (std::size_t i = 0; i < c->size(); ++i) {
        const json& e = (*c)[i];
        const std::string w = "components[" + std::to_string(i) + "]";
        std::optional<Component> comp;
        if (e.is_string()) comp = parse_component(e.get<std::string>());
        if (!comp) {
          p.add(w, "is " + e.dump() + ", expected \"generator\", \"length_estimator\" or \"evaluator\"");
        } else if (info.has(*comp)) {
          p.add(w, "\"" + e.get<std::string>() + "\" is listed twice");
        } else {
          info.components.push_back(*comp);
        }
      }
      if (!info.has(Component::Generator)) p.add("components", "must include \"generator\"");
    }
  }
  bool network_ok = false;
  if (const json* n = field(j, "network", p, "")) {
    try {
      info.network = nets::NetConfig::from_json(*n, source + ": network");
      network_ok = true;
    } catch (const Error& e) {
      errors.push_back(e.what());
    }
  }
  if (network_ok) {
    if (info.network.dim_pose != info.feature_dim)
      p.add("network.dim_pose", std::to_string(info.network.dim_pose) + " does not match feature_dim " +
                                    std::to_string(info.feature_dim));
    if (info.network.unit_length != info.unit_length)
      p.add("network.unit_length", std::to_string(info.network.unit_length) + " does not match unit_length " +
                                       std::to_string(info.unit_length));
    if (info.min_sample_codes >= info.network.num_classes)
      p.add("min_sample_codes", std::to_string(info.min_sample_codes) + " must be below network.num_classes " +
                                    std::to_string(info.network.num_classes));
  }
  if (const json* v = field(j, "vocabulary", p, "")) {
    if (!v->is_object()) {
      p.add("vocabulary", "must be an object {size, dim}");
    } else {
      auto size = get_int(*v, "size", p, "vocabulary.");
      auto dim = get_int(*v, "dim", p, "vocabulary.");
      if (size && *size < 3) p.add("vocabulary.size", "must be >= 3 (sos, eos, unk)");
      if (size) info.vocabulary_size = static_cast<int>(*size);
      if (dim && network_ok && *dim != info.network.dim_word)
        p.add("vocabulary.dim", std::to_string(*dim) + " does not match network.dim_word " +
                                    std::to_string(info.network.dim_word));
    }
  }
  if (const json* v = field(j, "provenance", p, "")) parse_provenance(*v, info.provenance, p);
  if (const json* v = field(j, "metrics", p, "")) parse_metrics(*v, info.metrics, p);
  if (const json* v = field(j, "manifest", p, "")) parse_manifest(*v, info.manifest, p);
  return info;
}

// ---- files --------------------------------------------------------------------------------------

std::string sha256_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path.string(), "", "cannot open for reading");
  std::unique_ptr<EVP_MD_CTX, void (*)(EVP_MD_CTX*)> ctx(EVP_MD_CTX_new(), EVP_MD_CTX_free);
  if (!ctx || EVP_DigestInit_ex(ctx.get(), EVP_sha256(), nullptr) != 1)
    fail(path.string(), "", "cannot initialise SHA-256");
  std::vector<char> buf(kHashChunk);
  while (in) {
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    const std::streamsize n = in.gcount();
    if (n > 0) EVP_DigestUpdate(ctx.get(), buf.data(), static_cast<std::size_t>(n));
  }
  if (in.bad()) fail(path.string(), "", "read error");
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  EVP_DigestFinal_ex(ctx.get(), digest, &len);
  static const char* hex = "0123456789abcdef";
  std::string out;
  for (unsigned int i = 0; i < len; ++i) {
    out += hex[digest[i] >> 4];
    out += hex[digest[i] & 15];
  }
  return out;
}

namespace {

// words.txt: one word a line, non-empty, no white space, unique; sos/eos/unk present.
std::vector<std::string> read_words(const fs::path& path, std::vector<std::string>& errors) {
  Problems p(errors, path.string());
  std::ifstream in(path, std::ios::binary);
  std::vector<std::string> words;
  if (!in) {
    p.add("", "missing or unreadable");
    return words;
  }
  std::set<std::string> seen;
  std::string line;
  int bad = 0;
  for (int n = 1; std::getline(in, line); ++n) {
    const std::string where = "line " + std::to_string(n);
    if (line.empty() || std::any_of(line.begin(), line.end(), [](unsigned char c) { return std::isspace(c); })) {
      if (bad++ < 5) p.add(where, line.empty() ? "empty word" : "word \"" + line + "\" contains white space");
    } else if (!seen.insert(line).second) {
      if (bad++ < 5) p.add(where, "duplicate word \"" + line + "\"");
    }
    words.push_back(line);
  }
  if (bad > 5) p.add("", std::to_string(bad - 5) + " more bad lines");
  for (const char* needed : {"sos", "eos", "unk"})
    if (!seen.count(needed)) p.add("", std::string("the vocabulary lacks \"") + needed + "\"");
  return words;
}

std::vector<float> read_stat(const fs::path& path, int dim, bool positive, std::vector<std::string>& errors) {
  Problems p(errors, path.string());
  NpyArray a;
  try {
    a = read_npy(path);
  } catch (const Error& e) {
    errors.push_back(e.what());
    return {};
  }
  if (a.ndim() != 1 || static_cast<int>(a.shape[0]) != dim) {
    std::string shape;
    for (auto s : a.shape) shape += (shape.empty() ? "" : ", ") + std::to_string(s);
    p.add("shape", "(" + shape + "), expected (" + std::to_string(dim) + ",)");
    return {};
  }
  std::vector<float> v = a.as_float();
  std::size_t bad = 0;
  if (!all_finite(v, &bad)) p.add("[" + std::to_string(bad) + "]", "is not finite");
  if (positive)
    for (std::size_t i = 0; i < v.size(); ++i)
      if (std::isfinite(v[i]) && !(v[i] > 0)) {
        p.add("[" + std::to_string(i) + "]", "std must be > 0, is " + std::to_string(v[i]));
        break;
      }
  return v;
}

void check_weights(const safetensors::File& file, const BundleInfo& info, const LoadOptions& options,
                   std::vector<std::string>& errors) {
  Problems p(errors, file.path().string());
  std::vector<ExpectedTensor> expected;
  try {
    expected = expected_weights(info.network, info.components);
  } catch (const Error& e) {
    errors.push_back(e.what());
    return;
  }
  std::set<std::string> wanted;
  for (const ExpectedTensor& e : expected) {
    wanted.insert(e.name);
    const safetensors::TensorView* v = file.find(e.name);
    if (!v) {
      p.add(e.name, "missing");
      continue;
    }
    if (v->shape != e.shape) {
      auto str = [](const std::vector<std::int64_t>& s) {
        std::string o;
        for (auto x : s) o += (o.empty() ? "" : ", ") + std::to_string(x);
        return "[" + o + "]";
      };
      p.add(e.name, "shape " + str(v->shape) + ", expected " + str(e.shape));
    }
    if (v->dtype != info.weights_dtype) {
      p.add(e.name, "dtype " + std::string(safetensors::dtype_name(v->dtype)) + ", bundle.json says weights_dtype " +
                        std::string(safetensors::dtype_name(info.weights_dtype)));
    } else if (options.check_finite) {
      const std::int64_t bad = safetensors::first_non_finite(*v);
      if (bad >= 0) p.add(e.name, "element " + std::to_string(bad) + " is not finite");
    }
  }
  for (const safetensors::TensorView& v : file.tensors())
    if (!wanted.count(v.name)) p.add(v.name, "unexpected tensor (not part of the listed components)");
}

}  // namespace

CheckReport check_bundle(const fs::path& dir, const LoadOptions& options) {
  CheckReport report;
  auto& errors = report.errors;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    errors.push_back(error_message(dir.string(), "", fs::exists(dir, ec) ? "is not a folder" : "no such bundle folder"));
    return report;
  }
  Bundle b;
  b.dir = dir;
  const fs::path json_path = dir / kJsonFile;
  {
    std::ifstream in(json_path, std::ios::binary);
    if (!in) {
      errors.push_back(error_message(json_path.string(), "", "missing or unreadable"));
      return report;
    }
    std::stringstream ss;
    ss << in.rdbuf();
    const std::size_t before = errors.size();
    b.info = info_from_json(ss.str(), json_path.string(), errors);
    // A version we cannot read, or a broken header, makes the files meaningless to check.
    if (errors.size() != before) {
      for (std::size_t i = before; i < errors.size(); ++i)
        if (errors[i].find("format_version") != std::string::npos || errors[i].find("not valid JSON") != std::string::npos ||
            errors[i].find("must be a JSON object") != std::string::npos)
          return report;
    }
  }
  for (const std::string& name : data_files())
    if (!fs::is_regular_file(dir / name, ec)) errors.push_back(error_message((dir / name).string(), "", "missing"));
  for (const std::string& name : optional_files()) {
    const bool listed = std::any_of(b.info.manifest.begin(), b.info.manifest.end(),
                                    [&](const FileEntry& f) { return f.name == name; });
    if (listed && !fs::is_regular_file(dir / name, ec))
      errors.push_back(error_message((dir / name).string(), "", "missing (the manifest lists it)"));
    else if (!listed && fs::exists(dir / name, ec))
      errors.push_back(error_message((dir / name).string(), "", "not in the manifest of " + json_path.string()));
  }
  if (fs::is_regular_file(dir / kCaptionWordsFile, ec)) {
    std::ifstream in(dir / kCaptionWordsFile, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    b.caption_words = caption_words_from_json(ss.str(), (dir / kCaptionWordsFile).string(), errors);
  }

  // Manifest: sizes always, hashes on request.
  std::vector<fs::path> to_hash;
  std::vector<std::string> expected_hash;
  for (const FileEntry& f : b.info.manifest) {
    const fs::path path = dir / f.name;
    if (!fs::is_regular_file(path, ec)) continue;
    const auto size = fs::file_size(path, ec);
    if (size != f.bytes) {
      errors.push_back(error_message(path.string(), "", "size " + std::to_string(size) + " bytes, the manifest says " +
                                                            std::to_string(f.bytes) + " (truncated or replaced?)"));
      continue;
    }
    if (options.verify_checksums && !f.sha256.empty()) {
      to_hash.push_back(path);
      expected_hash.push_back(f.sha256);
    }
  }
  // The hashes (SHA-256 of a bundle's 40 MB, ~20 ms) run beside the rest of the checks, as the
  // runtime pool's second task; their problems take the place in the report they had in the loop.
  const std::size_t hash_errors_at = errors.size();
  std::vector<std::string> hash_errors;
  auto hash_files = [&] {
    for (std::size_t i = 0; i < to_hash.size(); ++i) {
      try {
        const std::string h = sha256_file(to_hash[i]);
        if (h != expected_hash[i])
          hash_errors.push_back(error_message(to_hash[i].string(), "",
                                              "SHA-256 " + h + " differs from the manifest's " + expected_hash[i]));
      } catch (const Error& e) {
        hash_errors.push_back(e.what());
      }
    }
  };
  auto check_contents = [&] {
    const int dim = b.info.feature_dim;
    if (fs::is_regular_file(dir / kMeanFile, ec)) b.mean = read_stat(dir / kMeanFile, dim, false, errors);
    if (fs::is_regular_file(dir / kStdFile, ec)) b.std = read_stat(dir / kStdFile, dim, true, errors);

    if (fs::is_regular_file(dir / kWordsFile, ec)) {
      b.vocabulary.words = read_words(dir / kWordsFile, errors);
      if (static_cast<int>(b.vocabulary.words.size()) != b.info.vocabulary_size)
        errors.push_back(error_message(json_path.string(), "vocabulary.size",
                                       std::to_string(b.info.vocabulary_size) + " but words.txt has " +
                                           std::to_string(b.vocabulary.words.size()) + " words"));
    }
    if (fs::is_regular_file(dir / kVectorsFile, ec)) {
      const fs::path vp = dir / kVectorsFile;
      try {
        NpyArray a = read_npy(vp);
        const auto dw = static_cast<std::size_t>(b.info.network.dim_word);
        if (a.ndim() != 2 || a.shape[1] != dw || a.shape[0] != b.vocabulary.words.size()) {
          std::string shape;
          for (auto s : a.shape) shape += (shape.empty() ? "" : ", ") + std::to_string(s);
          errors.push_back(error_message(vp.string(), "shape",
                                         "(" + shape + "), expected (" + std::to_string(b.vocabulary.words.size()) +
                                             ", " + std::to_string(dw) + ") (words in words.txt, network.dim_word)"));
        } else {
          b.vocabulary.vectors = a.as_float();
          b.vocabulary.dim = static_cast<int>(dw);
          std::size_t bad = 0;
          if (!all_finite(b.vocabulary.vectors, &bad))
            errors.push_back(error_message(vp.string(), "row " + std::to_string(bad / dw), "is not finite"));
        }
      } catch (const Error& e) {
        errors.push_back(e.what());
      }
    }

    if (fs::is_regular_file(dir / kWeightsFile, ec)) {
      try {
        auto file = std::make_shared<const safetensors::File>(dir / kWeightsFile);
        check_weights(*file, b.info, options, errors);
        b.weights = std::move(file);
      } catch (const Error& e) {
        errors.push_back(e.what());
      }
    }
  };
  {
    runtime::ThreadsLease lease;  // the pool's workers are let go afterwards if nothing else holds them
    runtime::pool().run_tasks(2, [&](std::int64_t task, int) { task == 0 ? check_contents() : hash_files(); });
  }
  errors.insert(errors.begin() + static_cast<std::ptrdiff_t>(hash_errors_at), hash_errors.begin(), hash_errors.end());
  if (errors.empty()) report.bundle = std::move(b);
  return report;
}

Bundle load_bundle(const fs::path& dir, const LoadOptions& options) {
  CheckReport r = check_bundle(dir, options);
  if (!r.ok()) {
    std::string msg = "invalid bundle " + dir.string() + " (" + std::to_string(r.errors.size()) + " problem" +
                      (r.errors.size() == 1 ? "" : "s") + "):\n" + join_lines(r.errors);
    throw Error(msg);
  }
  return std::move(*r.bundle);
}

// ---- writing ------------------------------------------------------------------------------------

BundleInfo write_bundle(const fs::path& dir_in, const BundleContents& c) {
  const fs::path dir = fs::absolute(dir_in).lexically_normal();
  const std::string where = dir.string();
  std::vector<std::string> errors;
  BundleInfo info = c.info;
  info.format_version = kFormatVersion;
  if (info.provenance.created.empty()) info.provenance.created = now_iso8601();
  {
    // Round-trip the header through the reader so that a bundle we write is one we can read.
    BundleInfo probe = info;
    probe.manifest.clear();
    for (const std::string& n : data_files()) probe.manifest.push_back({n, std::string(64, '0'), 0});
    probe.vocabulary_size = static_cast<int>(c.vocabulary.words.size());
    info_from_json(info_to_json(probe), where + "/" + kJsonFile, errors);
  }
  auto need = [&](bool ok, const std::string& file, const std::string& problem) {
    if (!ok) errors.push_back(error_message(where + "/" + file, "", problem));
  };
  need(static_cast<int>(c.mean.size()) == info.feature_dim, kMeanFile, "mean has " + std::to_string(c.mean.size()) +
                                                                           " values, expected feature_dim");
  need(static_cast<int>(c.std.size()) == info.feature_dim, kStdFile, "std has " + std::to_string(c.std.size()) +
                                                                         " values, expected feature_dim");
  need(all_finite(c.mean) && all_finite(c.std) &&
           std::all_of(c.std.begin(), c.std.end(), [](float s) { return s > 0; }),
       kStdFile, "mean/std must be finite and std > 0");
  need(c.vocabulary.dim == info.network.dim_word &&
           c.vocabulary.vectors.size() == c.vocabulary.words.size() * static_cast<std::size_t>(c.vocabulary.dim),
       kVectorsFile, "vectors must be words x network.dim_word");
  need(c.weights != nullptr, kWeightsFile, "no weights given");
  if (!errors.empty()) throw Error("cannot write bundle " + where + ":\n" + join_lines(errors));

  const fs::path parent = dir.parent_path();
  std::error_code ec;
  if (!fs::is_directory(parent, ec)) fail(parent.string(), "", "output parent folder does not exist");
  if (fs::exists(dir, ec) && !fs::is_regular_file(dir / kJsonFile, ec))
    fail(where, "", "exists and is not a bundle; refusing to replace it");
  const std::string pid = std::to_string(::getpid());
  const fs::path tmp = parent / ("." + dir.filename().string() + ".tmp." + pid);
  fs::remove_all(tmp, ec);
  if (!fs::create_directory(tmp, ec)) fail(tmp.string(), "", "cannot create the temporary folder: " + ec.message());
  try {
    write_npy(tmp / kMeanFile, c.mean.data(), {c.mean.size()});
    write_npy(tmp / kStdFile, c.std.data(), {c.std.size()});
    std::string words;
    for (const std::string& w : c.vocabulary.words) words += w + "\n";
    write_file_atomic(tmp / kWordsFile, words);
    write_npy(tmp / kVectorsFile, c.vocabulary.vectors.data(),
              {c.vocabulary.words.size(), static_cast<std::size_t>(c.vocabulary.dim)});
    c.weights->write(tmp / kWeightsFile);
    std::vector<std::string> files = data_files();
    if (c.caption_words) {
      write_file_atomic(tmp / kCaptionWordsFile, caption_words_to_json(*c.caption_words));
      files.push_back(kCaptionWordsFile);
    }
    info.manifest.clear();
    for (const std::string& n : files)
      info.manifest.push_back({n, sha256_file(tmp / n), static_cast<std::uint64_t>(fs::file_size(tmp / n))});
    info.vocabulary_size = static_cast<int>(c.vocabulary.words.size());
    write_file_atomic(tmp / kJsonFile, info_to_json(info));

    // Validate what is on disk before it replaces anything.
    CheckReport r = check_bundle(tmp, LoadOptions{false, true});
    if (!r.ok()) throw Error("the written bundle does not validate:\n" + join_lines(r.errors));

    fs::path old;
    if (fs::exists(dir, ec)) {
      old = parent / ("." + dir.filename().string() + ".old." + pid);
      fs::remove_all(old, ec);
      fs::rename(dir, old);
    }
    fs::rename(tmp, dir);
    if (!old.empty()) fs::remove_all(old, ec);
  } catch (const fs::filesystem_error& e) {
    fs::remove_all(tmp, ec);
    fail(where, "", std::string("cannot write the bundle: ") + e.what());
  } catch (...) {
    fs::remove_all(tmp, ec);
    throw;
  }
  return info;
}

}  // namespace t2m::bundle
