#include "skeleton/gltf_writer.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include <glm/geometric.hpp>
#include <nlohmann/json.hpp>

#include "skeleton/atomic_file.h"
#include "skeleton/error.h"

namespace t2m {
namespace {

using nlohmann::json;

// glTF enums (spec 5.1.x).
constexpr int kFloat = 5126, kUnsignedByte = 5121, kUnsignedShort = 5123;
constexpr int kArrayBuffer = 34962, kElementArrayBuffer = 34963;

// Capsule tessellation: 12 around, 4 rings per hemisphere -> 98 vertices, 192 triangles a bone.
constexpr int kSegments = 12;
constexpr int kHemiRings = 4;
constexpr double kPi = 3.14159265358979323846;

bool ends_with_ci(const std::string& s, const std::string& suffix) {
  if (s.size() < suffix.size()) return false;
  for (std::size_t i = 0; i < suffix.size(); ++i)
    if (std::tolower(static_cast<unsigned char>(s[s.size() - suffix.size() + i])) != suffix[i]) return false;
  return true;
}

// Body radius of the bone that ends at a node, by the node's name (metres; a slim adult).
double bone_radius(const std::string& name) {
  struct Part { const char* key; double r; };
  static const Part parts[] = {
      {"head_End", 0.095}, {"head", 0.055},     {"neck", 0.065},     {"spine1", 0.11},    {"spine2", 0.115},
      {"spine3", 0.12},    {"collar", 0.055},   {"shoulder", 0.055}, {"elbow", 0.05},     {"wrist_End", 0.04},
      {"wrist", 0.042},    {"hip", 0.085},      {"knee", 0.075},     {"ankle", 0.055},    {"foot_End", 0.035},
      {"foot", 0.045},
  };
  for (const Part& p : parts)
    if (name.find(p.key) != std::string::npos) return p.r;
  return 0.04;
}

// The byte buffer and its views/accessors as they are appended.
struct Builder {
  std::string bin;
  json views = json::array();
  json accessors = json::array();

  int view(const void* data, std::size_t bytes, int target) {
    while (bin.size() % 4) bin.push_back('\0');
    json v = {{"buffer", 0}, {"byteOffset", bin.size()}, {"byteLength", bytes}};
    if (target) v["target"] = target;
    bin.append(static_cast<const char*>(data), bytes);
    views.push_back(v);
    return static_cast<int>(views.size()) - 1;
  }
  int accessor(int view_index, int component, std::size_t count, const char* type) {
    accessors.push_back({{"bufferView", view_index}, {"componentType", component}, {"count", count}, {"type", type}});
    return static_cast<int>(accessors.size()) - 1;
  }
  // Floats with their per-component min and max (required for POSITION and animation inputs).
  int float_accessor(const std::vector<float>& v, int width, const char* type, int target, bool bounds) {
    const int a = accessor(view(v.data(), v.size() * sizeof(float), target), kFloat, v.size() / width, type);
    if (bounds) {
      json lo = json::array(), hi = json::array();
      for (int c = 0; c < width; ++c) {
        float mn = v[c], mx = v[c];
        for (std::size_t i = c; i < v.size(); i += width) mn = std::min(mn, v[i]), mx = std::max(mx, v[i]);
        lo.push_back(mn);
        hi.push_back(mx);
      }
      accessors[a]["min"] = lo;
      accessors[a]["max"] = hi;
    }
    return a;
  }
};

struct Mesh {
  std::vector<float> positions, normals, weights;
  std::vector<std::uint8_t> joints;
  std::vector<std::uint16_t> indices;
};

// A capsule from a to b of radius r in rest coordinates, every vertex bound to `joint`.
void add_capsule(Mesh& m, const glm::dvec3& a, const glm::dvec3& b, double r, int joint) {
  const glm::dvec3 axis = glm::normalize(b - a);
  const glm::dvec3 helper = std::abs(axis.y) < 0.9 ? glm::dvec3(0, 1, 0) : glm::dvec3(1, 0, 0);
  const glm::dvec3 u = glm::normalize(glm::cross(axis, helper));
  const glm::dvec3 v = glm::cross(axis, u);
  const std::uint16_t base = static_cast<std::uint16_t>(m.positions.size() / 3);
  auto vertex = [&](const glm::dvec3& centre, const glm::dvec3& n) {
    const glm::dvec3 p = centre + r * n;
    m.positions.insert(m.positions.end(), {float(p.x), float(p.y), float(p.z)});
    m.normals.insert(m.normals.end(), {float(n.x), float(n.y), float(n.z)});
    m.joints.insert(m.joints.end(), {static_cast<std::uint8_t>(joint), 0, 0, 0});
    m.weights.insert(m.weights.end(), {1.0f, 0.0f, 0.0f, 0.0f});
  };
  vertex(a, -axis);  // pole at a
  // Rings from a's pole to b's: latitude -90 < phi <= 0 around a, then 0 <= phi < 90 around b.
  for (int i = 1; i <= 2 * kHemiRings; ++i) {
    const bool at_b = i > kHemiRings;
    const double phi = kPi / 2 * (at_b ? (i - kHemiRings - 1) : (i - kHemiRings)) / kHemiRings;
    for (int s = 0; s < kSegments; ++s) {
      const double th = 2 * kPi * s / kSegments;
      const glm::dvec3 n = std::sin(phi) * axis + std::cos(phi) * (std::cos(th) * u + std::sin(th) * v);
      vertex(at_b ? b : a, glm::normalize(n));
    }
  }
  vertex(b, axis);  // pole at b
  const int rings = 2 * kHemiRings;
  const int last = 1 + rings * kSegments;
  auto ring = [&](int i, int s) { return 1 + (i - 1) * kSegments + (s % kSegments); };
  auto tri = [&](int i0, int i1, int i2) {
    // Counter-clockwise seen from outside (glTF front faces): check against the normals.
    const auto P = [&](int k) { return glm::dvec3(m.positions[3 * (base + k)], m.positions[3 * (base + k) + 1],
                                                  m.positions[3 * (base + k) + 2]); };
    const auto N = [&](int k) { return glm::dvec3(m.normals[3 * (base + k)], m.normals[3 * (base + k) + 1],
                                                  m.normals[3 * (base + k) + 2]); };
    if (glm::dot(glm::cross(P(i1) - P(i0), P(i2) - P(i0)), N(i0) + N(i1) + N(i2)) < 0) std::swap(i1, i2);
    m.indices.insert(m.indices.end(), {std::uint16_t(base + i0), std::uint16_t(base + i1), std::uint16_t(base + i2)});
  };
  for (int s = 0; s < kSegments; ++s) {
    tri(0, ring(1, s), ring(1, s + 1));
    tri(last, ring(rings, s + 1), ring(rings, s));
    for (int i = 1; i < rings; ++i) {
      tri(ring(i, s), ring(i + 1, s), ring(i + 1, s + 1));
      tri(ring(i, s), ring(i + 1, s + 1), ring(i, s + 1));
    }
  }
}

std::string base64(const std::string& bytes) {
  static const char* abc = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const std::uint32_t v = (std::uint32_t(std::uint8_t(bytes[i])) << 16) |
                            (std::uint32_t(std::uint8_t(bytes[i + 1])) << 8) | std::uint8_t(bytes[i + 2]);
    out += abc[v >> 18];
    out += abc[(v >> 12) & 63];
    out += abc[(v >> 6) & 63];
    out += abc[v & 63];
  }
  if (i < bytes.size()) {
    std::uint32_t v = std::uint32_t(std::uint8_t(bytes[i])) << 16;
    if (i + 1 < bytes.size()) v |= std::uint32_t(std::uint8_t(bytes[i + 1])) << 8;
    out += abc[v >> 18];
    out += abc[(v >> 12) & 63];
    out += i + 1 < bytes.size() ? abc[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

void put_u32(std::string& s, std::uint32_t v) {
  for (int k = 0; k < 4; ++k) s.push_back(static_cast<char>((v >> (8 * k)) & 0xff));
}

}  // namespace

bool is_glb_path(const std::filesystem::path& path) { return ends_with_ci(path.filename().string(), ".glb"); }
bool is_gltf_path(const std::filesystem::path& path) {
  return is_glb_path(path) || ends_with_ci(path.filename().string(), ".gltf");
}

void GltfExportJob::validate() const {
  if (!rig) fail(source, "motion", "no motion given");
  const RigAnimation& r = *rig;
  if (r.num_frames < 2)
    fail(source, "frames", "a motion of " + std::to_string(r.num_frames) +
                               " frame(s) has no duration; a glTF animation needs at least 2 frames");
  if (!std::isfinite(r.fps) || r.fps <= 0.0) fail(source, "fps", "the frame rate must be positive");
  const std::size_t N = r.num_nodes();
  if (N == 0 || N > 255) fail(source, "nodes", std::to_string(N) + " nodes (1-255 fit a skin's byte joint indices)");
  if (r.local.size() != static_cast<std::size_t>(r.num_frames) * N || r.root.size() != static_cast<std::size_t>(r.num_frames))
    fail(source, "motion", "rotation or root counts do not match frames x nodes");
  for (std::size_t n = 0; n < N; ++n) {
    const int p = r.nodes[n].parent;
    if ((n == 0) != (p < 0) || p >= static_cast<int>(n))
      fail(source, "nodes", "node " + std::to_string(n) + " must come after its parent, and only node 0 is a root");
  }
  for (std::size_t i = 0; i < r.local.size(); ++i) {
    const glm::dquat& q = r.local[i];
    if (!std::isfinite(q.x + q.y + q.z + q.w) || std::abs(glm::length(q) - 1.0) > 1e-6)
      fail(source, "motion", "rotation of node " + std::to_string(i % N) + " at frame " + std::to_string(i / N) +
                                 " is not a finite unit quaternion");
  }
  for (const glm::dvec3& p : r.root)
    if (!std::isfinite(p.x + p.y + p.z)) fail(source, "motion", "non-finite root position");
}

std::string GltfExportJob::run() const {
  validate();
  const RigAnimation& r = *rig;
  const std::size_t N = r.num_nodes();
  const int F = r.num_frames;
  Builder b;

  // Rest pose: identity rotations, the root lifted so that the lowest rest node is on the ground.
  std::vector<glm::dvec3> rest(N);
  for (std::size_t n = 0; n < N; ++n)
    rest[n] = r.nodes[n].parent < 0 ? r.nodes[n].offset : rest[static_cast<std::size_t>(r.nodes[n].parent)] + r.nodes[n].offset;
  double lowest = 0.0;
  for (const auto& p : rest) lowest = std::min(lowest, p.y);
  const glm::dvec3 lift(0.0, -lowest, 0.0);
  for (auto& p : rest) p += lift;

  json nodes = json::array();
  std::vector<json> children(N, json::array());
  for (std::size_t n = 1; n < N; ++n) children[static_cast<std::size_t>(r.nodes[n].parent)].push_back(n);
  for (std::size_t n = 0; n < N; ++n) {
    const glm::dvec3 t = n == 0 ? r.nodes[0].offset + lift : r.nodes[n].offset;
    json node = {{"name", r.nodes[n].name}};
    if (t != glm::dvec3(0.0)) node["translation"] = {float(t.x), float(t.y), float(t.z)};
    if (!children[n].empty()) node["children"] = children[n];
    nodes.push_back(node);
  }

  json root = {{"asset", {{"version", "2.0"}, {"generator", "T2M Studio"}}}, {"scene", 0}};
  json scene_nodes = json::array({0});

  // Animation: shared key times, one rotation track per rotating node, the root's translation.
  std::vector<float> times(static_cast<std::size_t>(F));
  for (int f = 0; f < F; ++f) times[static_cast<std::size_t>(f)] = static_cast<float>(f / r.fps);
  const int input = b.float_accessor(times, 1, "SCALAR", 0, true);
  json samplers = json::array(), channels = json::array();
  std::vector<float> track;
  for (std::size_t n = 0; n < N; ++n) {
    if (r.nodes[n].end_site) continue;
    track.clear();
    for (int f = 0; f < F; ++f) {
      const glm::dquat q = glm::normalize(r.frame(f)[n]);
      track.insert(track.end(), {float(q.x), float(q.y), float(q.z), float(q.w)});
    }
    samplers.push_back({{"input", input}, {"output", b.float_accessor(track, 4, "VEC4", 0, false)},
                        {"interpolation", "LINEAR"}});
    channels.push_back({{"sampler", samplers.size() - 1}, {"target", {{"node", n}, {"path", "rotation"}}}});
  }
  track.clear();
  for (int f = 0; f < F; ++f) {
    const glm::dvec3 p = r.root[static_cast<std::size_t>(f)] + r.nodes[0].offset;
    track.insert(track.end(), {float(p.x), float(p.y), float(p.z)});
  }
  samplers.push_back({{"input", input}, {"output", b.float_accessor(track, 3, "VEC3", 0, false)},
                      {"interpolation", "LINEAR"}});
  channels.push_back({{"sampler", samplers.size() - 1}, {"target", {{"node", 0}, {"path", "translation"}}}});
  root["animations"] = json::array({{{"name", "motion"}, {"samplers", samplers}, {"channels", channels},
                                     {"extras", {{"fps", r.fps}, {"frames", F}}}}});

  if (body) {
    Mesh m;
    for (std::size_t n = 1; n < N; ++n) {
      const std::size_t p = static_cast<std::size_t>(r.nodes[n].parent);
      if (glm::length(r.nodes[n].offset) < 1e-6) continue;  // chain-start joints have no length
      add_capsule(m, rest[p], rest[n], bone_radius(r.nodes[n].name), static_cast<int>(p));
    }
    json attributes = {
        {"POSITION", b.float_accessor(m.positions, 3, "VEC3", kArrayBuffer, true)},
        {"NORMAL", b.float_accessor(m.normals, 3, "VEC3", kArrayBuffer, false)},
        {"JOINTS_0", b.accessor(b.view(m.joints.data(), m.joints.size(), kArrayBuffer), kUnsignedByte,
                                m.joints.size() / 4, "VEC4")},
        {"WEIGHTS_0", b.float_accessor(m.weights, 4, "VEC4", kArrayBuffer, false)}};
    const int indices = b.accessor(b.view(m.indices.data(), m.indices.size() * 2, kElementArrayBuffer),
                                   kUnsignedShort, m.indices.size(), "SCALAR");
    root["meshes"] = json::array({{{"name", "body"},
                                   {"primitives", json::array({{{"attributes", attributes},
                                                                {"indices", indices},
                                                                {"material", 0}}})}}});
    root["materials"] = json::array({{{"name", "body"},
                                      {"pbrMetallicRoughness",
                                       {{"baseColorFactor", {0.62, 0.68, 0.78, 1.0}},
                                        {"metallicFactor", 0.0},
                                        {"roughnessFactor", 0.7}}}}});
    // Inverse bind matrices: the rest pose is translations only.
    std::vector<float> ibm;
    for (std::size_t n = 0; n < N; ++n) {
      const glm::dvec3& t = rest[n];
      ibm.insert(ibm.end(), {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, float(-t.x), float(-t.y), float(-t.z), 1});
    }
    json joints = json::array();
    for (std::size_t n = 0; n < N; ++n) joints.push_back(n);
    root["skins"] = json::array({{{"name", "smpl"},
                                  {"joints", joints},
                                  {"skeleton", 0},
                                  {"inverseBindMatrices", b.float_accessor(ibm, 16, "MAT4", 0, false)}}});
    // A skinned mesh's node is a root without a transform (the joints place it).
    nodes.push_back({{"name", "body"}, {"mesh", 0}, {"skin", 0}});
    scene_nodes.push_back(N);
  }
  while (b.bin.size() % 4) b.bin.push_back('\0');
  root["nodes"] = nodes;
  root["scenes"] = json::array({{{"name", "motion"}, {"nodes", scene_nodes}}});
  root["bufferViews"] = b.views;
  root["accessors"] = b.accessors;
  json buffer = {{"byteLength", b.bin.size()}};
  if (!binary) buffer["uri"] = "data:application/octet-stream;base64," + base64(b.bin);
  root["buffers"] = json::array({buffer});

  if (!binary) return root.dump(1) + "\n";
  std::string text = root.dump();
  while (text.size() % 4) text.push_back(' ');
  std::string out;
  out.reserve(28 + text.size() + b.bin.size());
  put_u32(out, 0x46546C67u);  // "glTF"
  put_u32(out, 2);
  put_u32(out, static_cast<std::uint32_t>(12 + 8 + text.size() + 8 + b.bin.size()));
  put_u32(out, static_cast<std::uint32_t>(text.size()));
  put_u32(out, 0x4E4F534Au);  // "JSON"
  out += text;
  put_u32(out, static_cast<std::uint32_t>(b.bin.size()));
  put_u32(out, 0x004E4942u);  // "BIN\0"
  out += b.bin;
  return out;
}

void write_gltf(const std::filesystem::path& path, const RigAnimation& rig) {
  if (!is_gltf_path(path)) fail(path.string(), "", "a glTF file name ends in .glb or .gltf");
  GltfExportJob job;
  job.rig = &rig;
  job.binary = is_glb_path(path);
  job.source = path.string();
  write_file_atomic(path, job.run());
}

}  // namespace t2m
