#include "skeleton/bvh.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>

#include <zlib.h>

#include "skeleton/error.h"

namespace t2m {
namespace {

constexpr int kMaxChannelsPerJoint = 6;
constexpr std::size_t kReadChunk = 1u << 20;
// Real rigs nest a few dozen levels; the limit keeps a hostile file from exhausting the stack.
constexpr int kMaxDepth = 256;
constexpr double kFpsSnap = 1e-4;
constexpr double kMinFrameTime = 1e-6;  // 1 MHz
constexpr double kMaxFrameTime = 10.0;  // 0.1 fps

bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    char x = a[i], y = b[i];
    if (x >= 'A' && x <= 'Z') x = static_cast<char>(x - 'A' + 'a');
    if (y >= 'A' && y <= 'Z') y = static_cast<char>(y - 'A' + 'a');
    if (x != y) return false;
  }
  return true;
}

inline bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\v' || c == '\f'; }
inline bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

// Parses one number in [p, end) as strtod would (a leading '+' allowed); returns the end of it or
// nullptr if the text there is not a finite number.
inline const char* parse_double(const char* p, const char* end, double& out) {
  if (p < end && *p == '+') ++p;
  auto r = std::from_chars(p, end, out, std::chars_format::general);
  if (r.ec != std::errc() || !std::isfinite(out)) return nullptr;
  return r.ptr;
}

class Parser {
 public:
  Parser(std::string_view text, const std::string& source)
      : src_(source), p_(text.data()), end_(text.data() + text.size()) {}

  BvhMotion run() {
    BvhMotion m;
    m.source = src_;
    Token t = next();
    if (!t.text.empty() && t.text.size() >= 3 && static_cast<unsigned char>(t.text[0]) == 0xEF)
      t.text.remove_prefix(3);  // UTF-8 byte order mark
    if (!iequals(t.text, "HIERARCHY")) bad(t.line, "expected HIERARCHY at the start, got '" + shown(t) + "'");
    while (true) {
      t = next();
      if (t.text.empty()) bad(t.line, "no MOTION section (end of file inside the hierarchy)");
      if (iequals(t.text, "MOTION")) break;
      if (!iequals(t.text, "ROOT")) bad(t.line, "expected ROOT or MOTION, got '" + shown(t) + "'");
      parse_joint(m, -1, false, t.line, 0);
    }
    if (m.joints.empty()) bad(t.line, "MOTION before any ROOT joint");
    m.channels_per_frame = channels_;
    if (channels_ == 0) bad(t.line, "the hierarchy declares no channels");

    // Frames: N
    t = next();
    if (iequals(t.text, "Frames")) {
      Token c = next();
      if (c.text != ":") bad(c.line, "expected ':' after Frames");
    } else if (!iequals(t.text, "Frames:")) {
      bad(t.line, "expected 'Frames:' after MOTION, got '" + shown(t) + "'");
    }
    t = next();
    const long long frames = parse_int(t, "frame count");
    if (frames < 0 || frames > std::numeric_limits<int>::max()) bad(t.line, "bad frame count " + shown(t));
    // Frame Time: T
    t = next();
    if (!iequals(t.text, "Frame")) bad(t.line, "expected 'Frame Time:', got '" + shown(t) + "'");
    t = next();
    if (iequals(t.text, "Time")) {
      Token c = next();
      if (c.text != ":") bad(c.line, "expected ':' after Frame Time");
    } else if (!iequals(t.text, "Time:")) {
      bad(t.line, "expected 'Frame Time:', got 'Frame " + shown(t) + "'");
    }
    t = next();
    m.frame_time = parse_number(t, "frame time");
    // Outside this range no capture exists, and resampling would make absurd frame counts (a
    // frame time of 1e300 s at 20 fps overflows int; hours per frame make gigabytes of output).
    if (!(m.frame_time >= kMinFrameTime && m.frame_time <= kMaxFrameTime))
      bad(t.line, "frame time must be positive (between 1e-06 and 10 seconds), got " + shown(t));
    m.num_frames = static_cast<int>(frames);
    parse_frames(m);
    return m;
  }

 private:
  struct Token {
    std::string_view text;  // empty at the end of the text
    int line;
  };

  [[noreturn]] void bad(int line, const std::string& problem) const {
    fail(src_, "line " + std::to_string(line), problem);
  }
  static std::string shown(const Token& t) {
    if (t.text.empty()) return "end of file";
    return std::string(t.text.substr(0, 40));
  }

  // Whitespace-separated tokens; braces are tokens of their own even when glued to a word.
  Token next() {
    while (p_ < end_ && is_space(*p_)) {
      if (*p_ == '\n') ++line_;
      ++p_;
    }
    if (p_ >= end_) return {{}, line_};
    const char* s = p_;
    if (*p_ == '{' || *p_ == '}') {
      ++p_;
    } else {
      while (p_ < end_ && !is_space(*p_) && *p_ != '{' && *p_ != '}') ++p_;
    }
    return {std::string_view(s, static_cast<std::size_t>(p_ - s)), line_};
  }

  double parse_number(const Token& t, const char* what) {
    double v = 0;
    const char* e = t.text.empty() ? nullptr : parse_double(t.text.data(), t.text.data() + t.text.size(), v);
    if (!e || e != t.text.data() + t.text.size())
      bad(t.line, std::string("bad number for ") + what + ": '" + shown(t) + "'");
    return v;
  }
  long long parse_int(const Token& t, const char* what) {
    long long v = 0;
    auto r = std::from_chars(t.text.data(), t.text.data() + t.text.size(), v);
    if (t.text.empty() || r.ec != std::errc() || r.ptr != t.text.data() + t.text.size())
      bad(t.line, std::string("bad integer for ") + what + ": '" + shown(t) + "'");
    return v;
  }

  bool channel_of(std::string_view s, BvhChannel& c) {
    static const std::pair<const char*, BvhChannel> kNames[] = {
        {"Xposition", BvhChannel::Xposition}, {"Yposition", BvhChannel::Yposition},
        {"Zposition", BvhChannel::Zposition}, {"Xrotation", BvhChannel::Xrotation},
        {"Yrotation", BvhChannel::Yrotation}, {"Zrotation", BvhChannel::Zrotation}};
    for (const auto& [name, ch] : kNames)
      if (iequals(s, name)) {
        c = ch;
        return true;
      }
    return false;
  }

  // After ROOT / JOINT / End: name (or "Site"), '{', OFFSET, CHANNELS, children, '}'.
  void parse_joint(BvhMotion& m, int parent, bool end_site, int start_line, int depth) {
    if (depth > kMaxDepth) bad(start_line, "hierarchy nested deeper than " + std::to_string(kMaxDepth) + " levels");
    BvhJoint j;
    j.parent = parent;
    j.is_end_site = end_site;
    Token t = next();
    if (end_site) {
      if (!iequals(t.text, "Site")) bad(t.line, "expected 'End Site', got 'End " + shown(t) + "'");
      j.name = m.joints[static_cast<std::size_t>(parent)].name + "_End";
    } else {
      if (t.text.empty() || t.text == "{" || t.text == "}") bad(t.line, "joint without a name");
      j.name = std::string(t.text);
    }
    t = next();
    if (t.text != "{") bad(t.line, "expected '{' after '" + j.name + "', got '" + shown(t) + "'");
    const int index = static_cast<int>(m.joints.size());
    m.joints.push_back(j);
    bool have_offset = false, have_channels = false;
    while (true) {
      t = next();
      if (t.text.empty()) bad(t.line, "no MOTION section (end of file inside joint '" + j.name + "')");
      if (t.text == "}") break;
      if (iequals(t.text, "OFFSET")) {
        if (have_offset) bad(t.line, "second OFFSET in '" + j.name + "'");
        glm::dvec3 o;
        for (int k = 0; k < 3; ++k) o[k] = parse_number(next(), "OFFSET");
        m.joints[static_cast<std::size_t>(index)].offset = o;
        have_offset = true;
      } else if (iequals(t.text, "CHANNELS")) {
        if (end_site) bad(t.line, "an End Site cannot have CHANNELS");
        if (have_channels) bad(t.line, "second CHANNELS in '" + j.name + "'");
        const Token nt = next();
        const long long n = parse_int(nt, "channel count");
        if (n < 0 || n > kMaxChannelsPerJoint)
          bad(nt.line, "channel count " + std::to_string(n) + " out of range 0..6 for '" + j.name + "'");
        std::vector<BvhChannel> chans;
        for (long long k = 0; k < n; ++k) {
          const Token ct = next();
          BvhChannel c;
          if (!channel_of(ct.text, c))
            bad(ct.line, "unknown channel '" + shown(ct) + "' in '" + j.name +
                             "' (expected X/Y/Z position/rotation; or CHANNELS count too large)");
          if (std::find(chans.begin(), chans.end(), c) != chans.end())
            bad(ct.line, "channel '" + shown(ct) + "' twice in '" + j.name + "'");
          chans.push_back(c);
        }
        BvhJoint& me = m.joints[static_cast<std::size_t>(index)];
        me.channels = std::move(chans);
        me.first_channel = channels_;
        channels_ += static_cast<int>(n);
        have_channels = true;
      } else if (iequals(t.text, "JOINT")) {
        if (end_site) bad(t.line, "an End Site cannot have children");
        parse_joint(m, index, false, t.line, depth + 1);
      } else if (iequals(t.text, "End")) {
        if (end_site) bad(t.line, "an End Site cannot have children");
        parse_joint(m, index, true, t.line, depth + 1);
      } else if (iequals(t.text, "MOTION")) {
        bad(t.line, "MOTION inside joint '" + j.name + "' (unbalanced braces)");
      } else {
        bad(t.line, "unexpected '" + shown(t) + "' in joint '" + j.name + "'");
      }
    }
    if (!have_offset) bad(start_line, "joint '" + j.name + "' has no OFFSET");
  }

  void parse_frames(BvhMotion& m) {
    // The rest of the "Frame Time" line must be empty.
    while (p_ < end_ && is_blank(*p_)) ++p_;
    if (p_ < end_ && *p_ != '\n') bad(line_, "unexpected text after the frame time");
    const std::size_t cpf = static_cast<std::size_t>(m.channels_per_frame);
    // Every value needs at least two characters (digit and separator): check before allocating.
    const std::size_t remaining = static_cast<std::size_t>(end_ - p_);
    if (static_cast<std::size_t>(m.num_frames) > remaining / (2 * cpf) + 1)
      bad(line_, "frame count mismatch: header says " + std::to_string(m.num_frames) + " frames of " +
                     std::to_string(cpf) + " channels but only " + std::to_string(remaining) + " bytes follow");
    m.values.resize(static_cast<std::size_t>(m.num_frames) * cpf);
    double* out = m.values.data();
    for (int f = 0; f < m.num_frames; ++f) {
      // Skip to the first non-blank line.
      while (p_ < end_ && is_space(*p_)) {
        if (*p_ == '\n') ++line_;
        ++p_;
      }
      if (p_ >= end_)
        bad(line_, "frame count mismatch: header says " + std::to_string(m.num_frames) + " frames, file has " +
                       std::to_string(f));
      std::size_t k = 0;
      double* row = out + static_cast<std::size_t>(f) * cpf;
      while (p_ < end_ && *p_ != '\n') {
        if (is_blank(*p_)) {
          ++p_;
          continue;
        }
        double v;
        const char* e = parse_double(p_, end_, v);
        if (!e || (e < end_ && !is_space(*e))) {
          const char* s = p_;
          while (p_ < end_ && !is_space(*p_)) ++p_;
          bad(line_, "bad number '" + std::string(s, static_cast<std::size_t>(std::min<std::ptrdiff_t>(p_ - s, 40))) +
                         "' in frame " + std::to_string(f) + ", value " + std::to_string(k));
        }
        if (k == cpf)
          bad(line_, "wrong channel count: frame " + std::to_string(f) + " has more than " + std::to_string(cpf) +
                         " values (the hierarchy declares " + std::to_string(cpf) + " channels)");
        row[k++] = v;
        p_ = e;
      }
      if (k != cpf)
        bad(line_, "wrong channel count: frame " + std::to_string(f) + " has " + std::to_string(k) +
                       " values, the hierarchy declares " + std::to_string(cpf) + " channels");
    }
    while (p_ < end_ && is_space(*p_)) {
      if (*p_ == '\n') ++line_;
      ++p_;
    }
    if (p_ < end_)
      bad(line_, "frame count mismatch: more frame lines than the header's " + std::to_string(m.num_frames) +
                     " frames");
  }

  const std::string& src_;
  const char* p_;
  const char* end_;
  int line_ = 1;
  int channels_ = 0;
};

struct GzCloser {
  void operator()(gzFile f) const { gzclose(f); }
};

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};

// Gzip bombs: deflate reaches ~1000:1, real BVH text 2.8-4.9:1 (the 2,775 Bandai-Namco clips, the
// CMU files gzipped). Any file may inflate to kGzipFloorBytes (a constant-pose take compresses
// far better than motion); beyond that the text may be at most kMaxGzipRatio times the
// compressed size, and never more than kMaxGzipBytes (plain BVH that large is not a motion clip).
constexpr std::size_t kGzipFloorBytes = std::size_t{16} << 20;
constexpr std::size_t kMaxGzipRatio = 64;
constexpr std::size_t kMaxGzipBytes = std::size_t{1} << 30;

std::size_t gzip_text_limit(std::size_t compressed_size) {
  const std::size_t by_ratio = compressed_size > kMaxGzipBytes / kMaxGzipRatio ? kMaxGzipBytes
                                                                               : compressed_size * kMaxGzipRatio;
  return std::min(kMaxGzipBytes, std::max(kGzipFloorBytes, by_ratio));
}

std::string read_gzip(const std::string& name, std::size_t compressed_size) {
  std::unique_ptr<gzFile_s, GzCloser> f(gzopen(name.c_str(), "rb"));
  if (!f) fail(name, "", std::string("cannot open: ") + std::strerror(errno));
  gzbuffer(f.get(), 128 * 1024);
  const std::size_t limit = gzip_text_limit(compressed_size);
  // BVH text compresses about 5:1; grow geometrically from there, up to one byte past the limit
  // (reading that byte is how a bomb is recognised without inflating it further).
  std::string text(std::min(limit + 1, std::max<std::size_t>(kReadChunk, 8 * compressed_size)), '\0');
  std::size_t used = 0;
  while (true) {
    if (used == text.size()) {
      if (used > limit) {
        char what[256];
        std::snprintf(what, sizeof what,
                      "decompresses to more than %zu MiB from %zu bytes (over %zu:1; BVH text compresses about "
                      "3-5:1): refused as a gzip bomb",
                      limit >> 20, compressed_size, limit / std::max<std::size_t>(compressed_size, 1));
        fail(name, "", what);
      }
      text.resize(std::min(limit + 1, text.size() * 2));
    }
    const std::size_t want = std::min<std::size_t>(text.size() - used, 1u << 30);
    const int got = gzread(f.get(), text.data() + used, static_cast<unsigned>(want));
    if (got < 0) {
      int err = 0;
      const char* msg = gzerror(f.get(), &err);
      fail(name, "", std::string("read error (corrupt or truncated gzip?): ") + msg);
    }
    if (got == 0) break;
    used += static_cast<std::size_t>(got);
  }
  int err = Z_OK;
  const char* msg = gzerror(f.get(), &err);
  if (err != Z_OK && err != Z_STREAM_END)
    fail(name, "", std::string("read error (corrupt or truncated gzip?): ") + msg);
  text.resize(used);
  return text;
}

// The whole file as text; gzip is recognised by its magic bytes, not the name.
std::string read_all(const std::filesystem::path& path) {
  const std::string name = path.string();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) fail(name, "", "no such file");
  const std::size_t size = static_cast<std::size_t>(std::filesystem::file_size(path, ec));
  if (ec) fail(name, "", "cannot stat: " + ec.message());
  std::unique_ptr<std::FILE, FileCloser> f(std::fopen(name.c_str(), "rb"));
  if (!f) fail(name, "", std::string("cannot open: ") + std::strerror(errno));
  std::string text(size, '\0');
  if (size && std::fread(text.data(), 1, size, f.get()) != size) fail(name, "", "read error");
  if (size >= 2 && static_cast<unsigned char>(text[0]) == 0x1F && static_cast<unsigned char>(text[1]) == 0x8B) {
    f.reset();
    return read_gzip(name, size);
  }
  return text;
}

glm::dquat axis_rotation(BvhChannel c, double degrees) {
  const double h = 0.5 * degrees * (3.14159265358979323846 / 180.0);
  const double s = std::sin(h), w = std::cos(h);
  switch (c) {
    case BvhChannel::Xrotation: return glm::dquat(w, s, 0, 0);
    case BvhChannel::Yrotation: return glm::dquat(w, 0, s, 0);
    default: return glm::dquat(w, 0, 0, s);
  }
}

}  // namespace

const char* bvh_channel_name(BvhChannel c) {
  switch (c) {
    case BvhChannel::Xposition: return "Xposition";
    case BvhChannel::Yposition: return "Yposition";
    case BvhChannel::Zposition: return "Zposition";
    case BvhChannel::Xrotation: return "Xrotation";
    case BvhChannel::Yrotation: return "Yrotation";
    case BvhChannel::Zrotation: return "Zrotation";
  }
  return "?";
}

double BvhMotion::fps() const {
  const double raw = 1.0 / frame_time;
  const double rounded = std::round(raw);
  return rounded >= 1.0 && std::abs(raw - rounded) <= kFpsSnap * rounded ? rounded : raw;
}

int BvhMotion::find(std::string_view name) const {
  for (std::size_t i = 0; i < joints.size(); ++i)
    if (joints[i].name == name) return static_cast<int>(i);
  return -1;
}

std::vector<int> BvhMotion::real_joints() const {
  std::vector<int> out;
  for (std::size_t i = 0; i < joints.size(); ++i)
    if (!joints[i].is_end_site) out.push_back(static_cast<int>(i));
  return out;
}

BvhMotion parse_bvh(std::string_view text, const std::string& source) { return Parser(text, source).run(); }

BvhMotion read_bvh(const std::filesystem::path& path) {
  const std::string text = read_all(path);
  return parse_bvh(text, path.string());
}

BvhLocalPose bvh_local_pose(const BvhMotion& m) {
  const std::size_t nj = m.joints.size();
  BvhLocalPose pose;
  pose.rotations.resize(static_cast<std::size_t>(m.num_frames) * nj);
  pose.translations.resize(pose.rotations.size());
  for (int f = 0; f < m.num_frames; ++f) {
    const double* row = m.frame(f);
    for (std::size_t j = 0; j < nj; ++j) {
      const BvhJoint& jt = m.joints[j];
      glm::dquat r(1, 0, 0, 0);
      glm::dvec3 t = jt.offset;
      for (std::size_t c = 0; c < jt.channels.size(); ++c) {
        const double v = row[jt.first_channel + static_cast<int>(c)];
        switch (jt.channels[c]) {
          case BvhChannel::Xposition: t.x = v; break;
          case BvhChannel::Yposition: t.y = v; break;
          case BvhChannel::Zposition: t.z = v; break;
          default: r = r * axis_rotation(jt.channels[c], v); break;
        }
      }
      const std::size_t i = static_cast<std::size_t>(f) * nj + j;
      pose.rotations[i] = r;
      pose.translations[i] = t;
    }
  }
  return pose;
}

int resampled_frame_count(int frames, double src_fps, double dst_fps) {
  if (frames <= 0) return 0;
  // The epsilon keeps exact multiples (120 -> 20) from losing their last frame to round-off.
  const double n = std::floor((frames - 1) * dst_fps / src_fps + 1e-9) + 1.0;
  // Saturates instead of overflowing the cast for absurd rate ratios.
  return n < static_cast<double>(std::numeric_limits<int>::max()) ? static_cast<int>(n)
                                                                   : std::numeric_limits<int>::max();
}

JointMotion bvh_positions(const BvhMotion& m, const BvhPositionOptions& opt) {
  const std::size_t nj = m.joints.size();
  std::vector<int> out_joints;
  if (opt.include_end_sites) {
    for (std::size_t j = 0; j < nj; ++j) out_joints.push_back(static_cast<int>(j));
  } else {
    out_joints = m.real_joints();
  }
  const double src_fps = m.fps();
  const double dst_fps = opt.target_fps > 0.0 ? opt.target_fps : src_fps;
  const int frames = opt.target_fps > 0.0 ? resampled_frame_count(m.num_frames, src_fps, dst_fps) : m.num_frames;
  JointMotion out(frames, static_cast<int>(out_joints.size()), static_cast<float>(dst_fps));
  if (frames == 0) return out;

  const BvhLocalPose pose = bvh_local_pose(m);
  std::vector<glm::dquat> rot(nj), grot(nj);
  std::vector<glm::dvec3> trans(nj), gpos(nj);
  for (int i = 0; i < frames; ++i) {
    // Source position of output frame i; exact frames need no interpolation.
    const double s = opt.target_fps > 0.0 ? i * src_fps / dst_fps : static_cast<double>(i);
    int a = static_cast<int>(std::floor(s + 1e-9));
    a = std::min(a, m.num_frames - 1);
    const double w = std::max(0.0, s - a);
    const int b = std::min(a + 1, m.num_frames - 1);
    const std::size_t ia = static_cast<std::size_t>(a) * nj, ib = static_cast<std::size_t>(b) * nj;
    for (std::size_t j = 0; j < nj; ++j) {
      if (w < 1e-9 || a == b) {
        rot[j] = pose.rotations[ia + j];
        trans[j] = pose.translations[ia + j];
      } else {
        rot[j] = glm::slerp(pose.rotations[ia + j], pose.rotations[ib + j], w);
        trans[j] = glm::mix(pose.translations[ia + j], pose.translations[ib + j], w);
      }
    }
    for (std::size_t j = 0; j < nj; ++j) {
      const int p = m.joints[j].parent;
      if (p < 0) {
        grot[j] = rot[j];
        gpos[j] = trans[j];
      } else {
        grot[j] = grot[static_cast<std::size_t>(p)] * rot[j];
        gpos[j] = gpos[static_cast<std::size_t>(p)] + grot[static_cast<std::size_t>(p)] * trans[j];
      }
    }
    glm::vec3* dst = out.frame(i);
    for (std::size_t k = 0; k < out_joints.size(); ++k)
      dst[k] = glm::vec3(gpos[static_cast<std::size_t>(out_joints[k])] * opt.scale);
  }
  return out;
}

}  // namespace t2m
