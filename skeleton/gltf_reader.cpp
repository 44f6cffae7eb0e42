#include "skeleton/gltf_reader.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <iterator>
#include <map>
#include <string>
#include <vector>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/mat4x4.hpp>
#include <nlohmann/json.hpp>

#include "skeleton/error.h"
#include "skeleton/skeleton_def.h"

namespace fs = std::filesystem;

namespace t2m {
namespace {

using nlohmann::json;

std::uint32_t u32(const std::string& s, std::size_t at) {
  std::uint32_t v = 0;
  for (int k = 3; k >= 0; --k) v = (v << 8) | static_cast<std::uint8_t>(s[at + static_cast<std::size_t>(k)]);
  return v;
}

std::string read_all(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path.string(), "", "cannot open the file");
  return std::string(std::istreambuf_iterator<char>(in), {});
}

std::string unbase64(const std::string& s, const std::string& source) {
  auto val = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    return -1;
  };
  std::string out;
  std::uint32_t acc = 0;
  int bits = 0;
  for (char c : s) {
    if (c == '=') break;
    const int v = val(c);
    if (v < 0) fail(source, "buffers", "bad base64 in a data URI");
    acc = (acc << 6) | static_cast<std::uint32_t>(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(static_cast<char>((acc >> bits) & 0xff));
    }
  }
  return out;
}

struct Gltf {
  std::string source;
  json doc;
  std::vector<std::string> buffers;

  // Float components of accessor `a`, `width` per element.
  std::vector<float> floats(int a, int width) const {
    const json& acc = doc.at("accessors").at(static_cast<std::size_t>(a));
    if (acc.value("componentType", 0) != 5126) fail(source, "accessors", "only float animation data is read");
    if (acc.contains("sparse")) fail(source, "accessors", "sparse accessors are not read");
    const std::size_t count = acc.at("count").get<std::size_t>();
    if (!acc.contains("bufferView")) fail(source, "accessors", "accessor " + std::to_string(a) + " has no data");
    const json& view = doc.at("bufferViews").at(acc.at("bufferView").get<std::size_t>());
    const std::size_t b = view.at("buffer").get<std::size_t>();
    if (b >= buffers.size()) fail(source, "bufferViews", "a view names a missing buffer");
    const std::string& buf = buffers[b];
    const std::size_t stride = view.value("byteStride", static_cast<std::size_t>(width) * 4);
    const std::size_t start = view.value("byteOffset", std::size_t{0}) + acc.value("byteOffset", std::size_t{0});
    // Checked before allocating (a count of 1e18 must not reach the allocator).
    const std::size_t need = static_cast<std::size_t>(width) * 4;
    if (count > buf.size() || stride < need || start > buf.size() ||
        (count > 0 && (count - 1) > (buf.size() - start) / stride) ||
        (count > 0 && start + (count - 1) * stride + need > buf.size()))
      fail(source, "accessors", "accessor " + std::to_string(a) + " runs past its buffer");
    std::vector<float> out(count * static_cast<std::size_t>(width), 0.0f);
    for (std::size_t i = 0; i < count; ++i)
      std::memcpy(&out[i * static_cast<std::size_t>(width)], buf.data() + start + i * stride,
                  static_cast<std::size_t>(width) * 4);
    return out;
  }
};

Gltf load(const fs::path& path) {
  Gltf g;
  g.source = path.string();
  std::error_code ec;
  if (!fs::exists(path, ec)) fail(g.source, "", "no such file");
  const std::string bytes = read_all(path);
  std::string bin;
  try {
    if (bytes.size() >= 12 && bytes.compare(0, 4, "glTF") == 0) {
      if (u32(bytes, 4) != 2) fail(g.source, "header", "not a glTF 2.0 binary");
      std::size_t at = 12;
      bool first = true;
      while (at + 8 <= bytes.size()) {
        const std::size_t len = u32(bytes, at), type = u32(bytes, at + 4);
        if (at + 8 + len > bytes.size()) fail(g.source, "chunks", "a chunk runs past the end of the file");
        if (first && type != 0x4E4F534Au) fail(g.source, "chunks", "the first chunk is not JSON");
        if (first) g.doc = json::parse(bytes.substr(at + 8, len));
        else if (type == 0x004E4942u && bin.empty()) bin = bytes.substr(at + 8, len);
        first = false;
        at += 8 + len;
      }
      if (first) fail(g.source, "chunks", "no JSON chunk");
    } else {
      g.doc = json::parse(bytes);
    }
    for (const json& b : g.doc.value("buffers", json::array())) {
      if (!b.contains("uri")) {
        g.buffers.push_back(bin);
        continue;
      }
      const std::string uri = b.at("uri").get<std::string>();
      if (uri.rfind("data:", 0) == 0) {
        const auto comma = uri.find(";base64,");
        if (comma == std::string::npos) fail(g.source, "buffers", "only base64 data URIs are read");
        g.buffers.push_back(unbase64(uri.substr(comma + 8), g.source));
      } else {
        // A file beside the .gltf: relative, inside its folder, a regular file (never a device
        // or a FIFO that would not end).
        const fs::path rel(uri);
        if (rel.is_absolute() || uri.find("..") != std::string::npos || uri.find(':') != std::string::npos)
          fail(g.source, "buffers", "a buffer's uri must name a file beside the .gltf: " + uri);
        const fs::path file = path.parent_path() / rel;
        std::error_code ec;
        if (!fs::is_regular_file(file, ec)) fail(g.source, "buffers", "no such buffer file: " + file.string());
        g.buffers.push_back(read_all(file));
      }
    }
  } catch (const json::exception& e) {
    fail(g.source, "json", e.what());
  }
  return g;
}

struct Track {
  int node = 0;
  int path = 0;  // 0 translation, 1 rotation, 2 scale
  int mode = 0;  // 0 LINEAR, 1 STEP, 2 CUBICSPLINE
  std::vector<float> times, values;
};

std::vector<Track> tracks_of(const Gltf& g) {
  std::vector<Track> out;
  if (!g.doc.contains("animations") || g.doc["animations"].empty()) fail(g.source, "animations", "the file has no animation");
  const json& anim = g.doc["animations"][0];
  for (const json& ch : anim.at("channels")) {
    const json& target = ch.at("target");
    if (!target.contains("node")) continue;
    const std::string p = target.at("path").get<std::string>();
    Track t;
    t.node = target["node"].get<int>();
    if (p == "translation") t.path = 0;
    else if (p == "rotation") t.path = 1;
    else if (p == "scale") t.path = 2;
    else continue;  // morph weights do not move joints
    const json& s = anim.at("samplers").at(ch.at("sampler").get<std::size_t>());
    const std::string mode = s.value("interpolation", std::string("LINEAR"));
    t.mode = mode == "STEP" ? 1 : mode == "CUBICSPLINE" ? 2 : 0;
    t.times = g.floats(s.at("input").get<int>(), 1);
    for (std::size_t k = 0; k < t.times.size(); ++k)
      if (!std::isfinite(t.times[k]) || (k > 0 && !(t.times[k] > t.times[k - 1])))
        fail(g.source, "animations", "key times must be finite and increase");
    const int width = t.path == 1 ? 4 : 3;
    std::vector<float> v = g.floats(s.at("output").get<int>(), width);
    if (t.mode == 2) {  // in-tangent, value, out-tangent per key: keep the values
      std::vector<float> kept;
      for (std::size_t k = 0; k * 3 * width < v.size(); ++k)
        kept.insert(kept.end(), v.begin() + static_cast<std::ptrdiff_t>((3 * k + 1) * width),
                    v.begin() + static_cast<std::ptrdiff_t>((3 * k + 2) * width));
      v = kept;
    }
    if (t.times.empty() || v.size() != t.times.size() * static_cast<std::size_t>(width))
      fail(g.source, "animations", "a sampler's input and output counts differ");
    t.values = std::move(v);
    out.push_back(std::move(t));
  }
  if (out.empty()) fail(g.source, "animations", "the first animation moves no node");
  return out;
}

// The track's value at time t (clamped to its keys).
glm::dvec4 sample(const Track& t, double time) {
  const int width = t.path == 1 ? 4 : 3;
  auto key = [&](std::size_t k) {
    const float* v = &t.values[k * static_cast<std::size_t>(width)];
    return glm::dvec4(v[0], v[1], v[2], width == 4 ? v[3] : 0.0f);
  };
  const std::size_t n = t.times.size();
  if (time <= t.times[0]) return key(0);
  if (time >= t.times[n - 1]) return key(n - 1);
  const std::size_t k1 = static_cast<std::size_t>(std::upper_bound(t.times.begin(), t.times.end(), time) - t.times.begin());
  const std::size_t k0 = k1 - 1;
  const double a = (time - t.times[k0]) / (t.times[k1] - t.times[k0]);
  if (t.mode == 1) return key(k0);
  if (t.path != 1) return glm::mix(key(k0), key(k1), a);
  const glm::dvec4 q0 = key(k0), q1 = key(k1);
  const glm::dquat a0(q0.w, q0.x, q0.y, q0.z);
  glm::dquat a1(q1.w, q1.x, q1.y, q1.z);
  if (glm::dot(a0, a1) < 0) a1 = -a1;
  const glm::dquat q = glm::normalize(glm::slerp(a0, a1, a));
  return {q.x, q.y, q.z, q.w};
}

}  // namespace

double gltf_animation_fps(const fs::path& path) {
  const Gltf g = load(path);
  std::vector<Track> tracks;
  try {
    tracks = tracks_of(g);
  } catch (const json::exception& e) {
    fail(path.string(), "json", e.what());
  }
  const Track* longest = &tracks[0];
  for (const Track& t : tracks)
    if (t.times.size() > longest->times.size()) longest = &t;
  const double span = longest->times.back() - longest->times.front();
  if (longest->times.size() < 2 || !(span > 0)) fail(path.string(), "animations", "the animation has no duration");
  return (longest->times.size() - 1) / span;
}

JointMotion read_gltf_joints(const fs::path& path, double fps) {
  const Gltf g = load(path);
  const std::string& src = g.source;
  const SkeletonDef& skel = t2m_skeleton();
  try {
    const json& nodes = g.doc.at("nodes");
    const std::size_t N = nodes.size();
    std::vector<int> parent(N, -1);
    for (std::size_t n = 0; n < N; ++n)
      for (const json& c : nodes[n].value("children", json::array())) {
        const std::size_t ci = c.get<std::size_t>();
        if (ci >= N || parent[ci] >= 0) fail(src, "nodes", "node " + std::to_string(ci) + " has two parents or does not exist");
        parent[ci] = static_cast<int>(n);
      }
    // The SMPL joints by name (the first node of each name).
    std::vector<int> joint_node(static_cast<std::size_t>(skel.num_joints), -1);
    for (std::size_t n = 0; n < N; ++n) {
      const std::string name = nodes[n].value("name", std::string());
      for (int j = 0; j < skel.num_joints; ++j)
        if (name == skel.joint_names[static_cast<std::size_t>(j)] && joint_node[static_cast<std::size_t>(j)] < 0)
          joint_node[static_cast<std::size_t>(j)] = static_cast<int>(n);
    }
    for (int j = 0; j < skel.num_joints; ++j)
      if (joint_node[static_cast<std::size_t>(j)] < 0)
        fail(src, "nodes", "no node named '" + skel.joint_names[static_cast<std::size_t>(j)] +
                               "' (a motion needs the 22 t2m joint names)");
    // Static local transforms.
    struct Trs { glm::dvec3 t{0.0}; glm::dquat r{1, 0, 0, 0}; glm::dvec3 s{1.0}; bool has_matrix = false; glm::dmat4 m{1.0}; };
    std::vector<Trs> rest(N);
    for (std::size_t n = 0; n < N; ++n) {
      const json& nd = nodes[n];
      if (nd.contains("matrix")) {
        rest[n].has_matrix = true;
        for (int k = 0; k < 16; ++k) rest[n].m[k / 4][k % 4] = nd["matrix"][static_cast<std::size_t>(k)].get<double>();
      }
      if (nd.contains("translation")) rest[n].t = {nd["translation"][0], nd["translation"][1], nd["translation"][2]};
      if (nd.contains("rotation"))
        rest[n].r = glm::dquat(nd["rotation"][3].get<double>(), nd["rotation"][0].get<double>(),
                               nd["rotation"][1].get<double>(), nd["rotation"][2].get<double>());
      if (nd.contains("scale")) rest[n].s = {nd["scale"][0], nd["scale"][1], nd["scale"][2]};
    }
    const std::vector<Track> tracks = tracks_of(g);
    double t0 = 1e300, t1 = -1e300;
    for (const Track& t : tracks) {
      if (t.node < 0 || static_cast<std::size_t>(t.node) >= N) fail(src, "animations", "a channel targets a missing node");
      t0 = std::min(t0, static_cast<double>(t.times.front()));
      t1 = std::max(t1, static_cast<double>(t.times.back()));
    }
    if (!(fps > 0) || !std::isfinite(fps)) fail(src, "fps", "the reading rate must be positive");
    // An hour is far beyond any motion clip; it also keeps the frame count in range.
    if (!std::isfinite(t0) || !std::isfinite(t1) || t1 < t0 || t1 - t0 > 3600.0)
      fail(src, "animations", "key times must be finite and span at most an hour");
    const int frames = static_cast<int>(std::lround((t1 - t0) * fps)) + 1;
    JointMotion out(frames, skel.num_joints, static_cast<float>(fps));
    std::vector<glm::dmat4> world(N);
    std::vector<char> done(N);
    for (int f = 0; f < frames; ++f) {
      const double time = std::min(t1, t0 + f / fps);
      std::vector<Trs> pose = rest;
      for (const Track& t : tracks) {
        const glm::dvec4 v = sample(t, time);
        Trs& p = pose[static_cast<std::size_t>(t.node)];
        p.has_matrix = false;  // animated nodes use TRS (spec: no matrix on animated nodes)
        if (t.path == 0) p.t = glm::dvec3(v);
        else if (t.path == 1) p.r = glm::normalize(glm::dquat(v.w, v.x, v.y, v.z));
        else p.s = glm::dvec3(v);
      }
      std::fill(done.begin(), done.end(), 0);
      std::function<const glm::dmat4&(std::size_t)> world_of = [&](std::size_t n) -> const glm::dmat4& {
        if (done[n] == 1) return world[n];
        if (done[n] == 2) fail(src, "nodes", "the node hierarchy has a cycle");
        done[n] = 2;
        const Trs& p = pose[n];
        const glm::dmat4 local = p.has_matrix ? p.m
                                              : glm::translate(glm::dmat4(1.0), p.t) * glm::mat4_cast(p.r) *
                                                    glm::scale(glm::dmat4(1.0), p.s);
        world[n] = parent[n] < 0 ? local : world_of(static_cast<std::size_t>(parent[n])) * local;
        done[n] = 1;
        return world[n];
      };
      for (int j = 0; j < skel.num_joints; ++j)
        out.at(f, j) = glm::vec3(world_of(static_cast<std::size_t>(joint_node[static_cast<std::size_t>(j)]))[3]);
    }
    return out;
  } catch (const json::exception& e) {
    fail(src, "json", e.what());
  } catch (const std::out_of_range& e) {
    fail(src, "json", std::string("an index is out of range: ") + e.what());
  }
}

}  // namespace t2m
