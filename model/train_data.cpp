#include "model/train_data.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <numeric>
#include <set>
#include <sstream>

#include "model/dataset/text_lines.h"
#include "skeleton/error.h"
#include "skeleton/npy.h"

namespace t2m::train {
namespace fs = std::filesystem;

int joints_of_dim(int dim_pose) {
  if (dim_pose < 23 || (dim_pose + 1) % 12 != 0)
    fail("", "dim_pose", std::to_string(dim_pose) + " is not a feature layout 4 + 9(J-1) + 3J + 4");
  return (dim_pose + 1) / 12;
}

// ---- statistics ---------------------------------------------------------------------------

namespace {

std::vector<float> read_vector(const fs::path& path, int dim) {
  if (!fs::exists(path)) fail(path.string(), "", "missing (the dataset's statistics)");
  const NpyArray a = read_npy(path);
  if (a.ndim() != 1 || a.shape[0] != static_cast<std::size_t>(dim))
    fail(path.string(), "shape", "expected (" + std::to_string(dim) + ",), the dataset's feature size");
  std::vector<float> v = a.as_float();
  for (std::size_t i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i])) fail(path.string(), "value " + std::to_string(i), "not finite");
  return v;
}

}  // namespace

Stats read_dataset_stats(const fs::path& dir, int dim_pose) {
  Stats s;
  s.mean = read_vector(dir / "Mean.npy", dim_pose);
  s.std = read_vector(dir / "Std.npy", dim_pose);
  for (int i = 0; i < dim_pose; ++i)
    if (!(s.std[i] > 0.0f)) fail((dir / "Std.npy").string(), "value " + std::to_string(i), "not positive");
  return s;
}

Stats feature_scaled(const Stats& raw, double feat_bias, int applications) {
  const int dim = static_cast<int>(raw.std.size());
  joints_of_dim(dim);
  if (raw.mean.size() != raw.std.size()) fail("", "stats", "mean and std differ in size");
  Stats out = raw;
  const double divisor = std::pow(feat_bias, applications);
  // Root rotation velocity, root linear velocity (2), root height: dims 0..3; foot contacts: the last 4.
  for (int i = 0; i < 4; ++i) out.std[i] = static_cast<float>(raw.std[i] / divisor);
  for (int i = dim - 4; i < dim; ++i) out.std[i] = static_cast<float>(raw.std[i] / divisor);
  return out;
}

// ---- the dataset --------------------------------------------------------------------------

namespace {

std::vector<std::string> read_id_list(const fs::path& path) {
  if (!fs::exists(path)) fail(path.string(), "", "missing split list");
  std::ifstream in(path);
  if (!in) fail(path.string(), "", "cannot open");
  std::vector<std::string> ids;
  std::string line;
  while (std::getline(in, line)) {
    const auto b = line.find_first_not_of(" \t\r");
    if (b == std::string::npos) continue;
    const auto e = line.find_last_not_of(" \t\r");
    ids.push_back(line.substr(b, e - b + 1));
  }
  if (ids.empty()) fail(path.string(), "", "empty split (no ids)");
  return ids;
}

std::vector<std::string> split_tokens(const std::string& tokens) {
  std::istringstream ss(tokens);
  std::vector<std::string> out;
  std::string t;
  while (ss >> t) out.push_back(t);
  return out;
}

}  // namespace

DataSplit load_split(const fs::path& dir, const std::string& split, const Stats& stats, const DataOptions& options,
                     bool with_texts) {
  if (!fs::is_directory(dir)) fail(dir.string(), "", "no such dataset folder");
  const int dim = options.dim_pose;
  joints_of_dim(dim);
  if (static_cast<int>(stats.mean.size()) != dim || static_cast<int>(stats.std.size()) != dim)
    fail(dir.string(), "statistics", "mean/std do not have " + std::to_string(dim) + " values");
  for (const char* sub : {"new_joint_vecs", "texts"}) {
    if (!with_texts && std::string(sub) == "texts") continue;
    if (!fs::is_directory(dir / sub)) fail((dir / sub).string(), "", "missing folder");
  }
  const fs::path list = dir / (split + ".txt");
  const std::vector<std::string> ids = read_id_list(list);

  DataSplit out;
  out.name = split;
  out.dim = dim;
  Rng key_rng(mix_seed(options.seed, 0x6b657973 /*"keys"*/));
  std::set<std::string> keys;
  for (const std::string& id : ids) {
    const fs::path motion_path = dir / "new_joint_vecs" / (id + ".npy");
    if (!fs::exists(motion_path)) fail(motion_path.string(), "", "listed in " + list.string() + " but missing");
    const FeatureMotion m = read_features_npy(motion_path);  // rejects NaN/inf and empty arrays
    if (m.dim != dim)
      fail(motion_path.string(), "shape", "has " + std::to_string(m.dim) + " features per frame, expected " +
                                              std::to_string(dim));
    Clip clip;
    clip.id = id;
    clip.frames = m.num_frames;
    clip.features.resize(m.values.size());
    for (int f = 0; f < m.num_frames; ++f)
      for (int d = 0; d < dim; ++d) {
        const std::size_t i = static_cast<std::size_t>(f) * dim + d;
        clip.features[i] = (m.values[i] - stats.mean[d]) / stats.std[d];
      }
    const int clip_index = static_cast<int>(out.clips.size());
    out.clips.push_back(std::move(clip));
    if (!with_texts) continue;

    const fs::path text_path = dir / "texts" / (id + ".txt");
    if (!fs::exists(text_path)) fail(text_path.string(), "", "listed in " + list.string() + " but missing");
    const std::vector<dataset::TextLine> lines = dataset::read_text_file(text_path);  // throws naming the line
    const int length = m.num_frames;
    if (length < options.min_length || length >= kMaxLoadLength) continue;  // whole clip out of range
    TextItem whole;
    whole.key = id;
    whole.clip = clip_index;
    whole.length = length;
    for (const dataset::TextLine& line : lines) {
      Caption c{line.caption, split_tokens(line.tokens)};
      if (line.from == 0.0 && line.to == 0.0) {
        whole.captions.push_back(std::move(c));
        continue;
      }
      // A timed caption is its own item over frames [int(from*20), int(to*20)) (Python slicing).
      const int begin = std::clamp(static_cast<int>(line.from * kTextFps), 0, length);
      const int end = std::clamp(static_cast<int>(line.to * kTextFps), begin, length);
      if (end - begin < options.min_length || end - begin >= kMaxLoadLength) continue;
      static const char kLetters[] = "ABCDEFGHIJKLMNOPQRSTUVW";
      std::uniform_int_distribution<int> letter(0, 22);
      std::string key;
      do key = std::string(1, kLetters[letter(key_rng)]) + "_" + id;
      while (keys.count(key));
      keys.insert(key);
      TextItem sub;
      sub.key = key;
      sub.clip = clip_index;
      sub.begin = begin;
      sub.length = end - begin;
      sub.captions.push_back(std::move(c));
      out.items.push_back(std::move(sub));
    }
    if (!whole.captions.empty()) out.items.push_back(std::move(whole));
  }
  if (with_texts && out.items.empty())
    fail(list.string(), "", "no text-motion item left after the length filter (" + std::to_string(options.min_length) +
                                " <= frames < " + std::to_string(kMaxLoadLength) + ")");
  std::stable_sort(out.items.begin(), out.items.end(),
                   [](const TextItem& a, const TextItem& b) { return a.length < b.length; });
  return out;
}

std::vector<int> items_at_least(const DataSplit& split, int min_frames) {
  std::vector<int> out;
  for (int i = 0; i < static_cast<int>(split.items.size()); ++i)
    if (split.items[i].length >= min_frames) out.push_back(i);
  return out;
}

// ---- crops --------------------------------------------------------------------------------

std::uint64_t mix_seed(std::uint64_t seed, std::uint64_t a, std::uint64_t b, std::uint64_t c) {
  auto splitmix = [](std::uint64_t x) {
    x += 0x9e3779b97f4a7c15ull;
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
    return x ^ (x >> 31);
  };
  std::uint64_t h = splitmix(seed);
  h = splitmix(h ^ a);
  h = splitmix(h ^ b);
  return splitmix(h ^ c);
}

WindowIndex::WindowIndex(const DataSplit& split, int window) : window_(window) {
  if (window < kUnitLength) fail("", "window", "must be at least " + std::to_string(kUnitLength) + " frames");
  cumsum_.push_back(0);
  for (int k = 0; k < static_cast<int>(split.clips.size()); ++k) {
    const int frames = split.clips[k].frames;
    if (frames < window) continue;
    clips_.push_back(k);
    cumsum_.push_back(cumsum_.back() + (frames - window));
  }
  if (clips_.empty()) cumsum_.clear();
}

WindowIndex::Window WindowIndex::at(std::int64_t item) const {
  if (item < 0 || item >= size()) fail("", "window", "item " + std::to_string(item) + " out of range");
  if (item == 0) return {clips_[0], 0};
  // searchsorted(cumsum, item, 'left') - 1: the k with cumsum[k] < item <= cumsum[k+1].
  const auto it = std::lower_bound(cumsum_.begin(), cumsum_.end(), item);
  const std::size_t k = static_cast<std::size_t>(it - cumsum_.begin()) - 1;
  return {clips_[k], static_cast<int>(item - cumsum_[k] - 1)};
}

namespace {

bool draw_double(Rng& rng) { return std::uniform_int_distribution<int>(0, 2)(rng) == 2; }  // single, single, double

int draw_start(Rng& rng, int last) { return std::uniform_int_distribution<int>(0, last)(rng); }

}  // namespace

Crop train_crop(int length, int max_length, Rng& rng) {
  if (max_length < kUnitLength || length < max_length)
    fail("", "train_crop", "clip of " + std::to_string(length) + " frames is shorter than the crop of " +
                               std::to_string(max_length));
  if (length == max_length) return {0, max_length};
  const bool twice = draw_double(rng);
  const int gap = (length - max_length) / kUnitLength;
  if (gap == 0 || (gap == 1 && twice)) return {0, max_length};  // randint(0, 0): always from frame 0
  const int m_len = max_length + kUnitLength * (twice ? gap - 1 : gap);
  return {draw_start(rng, length - m_len), m_len};
}

Crop eval_crop(int length, Rng& rng) {
  const bool twice = draw_double(rng);
  const int units = length / kUnitLength - (twice ? 1 : 0);
  if (units < 1) fail("", "eval_crop", "clip of " + std::to_string(length) + " frames is too short");
  const int m_len = std::min(units * kUnitLength, kMaxMotionLength);
  return {draw_start(rng, length - m_len), m_len};
}

// ---- batches ------------------------------------------------------------------------------

Batch text_batch(const DataSplit& split, const std::vector<int>& chosen, CropKind kind, int max_length,
                 const text::WordVectorizer& vectorizer, Rng& rng) {
  struct Sample {
    text::EncodedText text;
    Crop crop;
    int item;
    const Caption* caption;
  };
  std::vector<Sample> samples;
  samples.reserve(chosen.size());
  for (int index : chosen) {
    const TextItem& item = split.items.at(static_cast<std::size_t>(index));
    const Caption& caption =
        item.captions[std::uniform_int_distribution<std::size_t>(0, item.captions.size() - 1)(rng)];
    Sample s;
    s.item = index;
    s.caption = &caption;
    s.crop = kind == CropKind::Evaluator ? eval_crop(item.length, rng) : train_crop(item.length, max_length, rng);
    s.text = text::encode_tokens(vectorizer, caption.tokens);
    samples.push_back(std::move(s));
  }
  // collate_fn: sorted by cap_len, descending, stable.
  std::stable_sort(samples.begin(), samples.end(),
                   [](const Sample& a, const Sample& b) { return a.text.cap_len > b.text.cap_len; });

  Batch b;
  b.size = static_cast<int>(samples.size());
  b.text_length = static_cast<int>(text::kTextSequence);
  b.word_dim = static_cast<int>(vectorizer.dim());
  b.dim = split.dim;
  b.frames = kind == CropKind::Length ? 0 : kind == CropKind::Evaluator ? kMaxMotionLength : max_length;
  b.word_emb.reserve(static_cast<std::size_t>(b.size) * b.text_length * b.word_dim);
  b.pos_ohot.reserve(static_cast<std::size_t>(b.size) * b.text_length * text::kPosCategories);
  b.motion.assign(static_cast<std::size_t>(b.size) * b.frames * b.dim, 0.0f);
  for (int i = 0; i < b.size; ++i) {
    const Sample& s = samples[i];
    b.word_emb.insert(b.word_emb.end(), s.text.word_emb.begin(), s.text.word_emb.end());
    b.pos_ohot.insert(b.pos_ohot.end(), s.text.pos_ohot.begin(), s.text.pos_ohot.end());
    b.cap_lens.push_back(static_cast<std::int64_t>(s.text.cap_len));
    b.captions.push_back(s.caption->text);
    b.tokens.push_back(s.caption->tokens);
    b.keys.push_back(split.items[s.item].key);
    b.m_lens.push_back(s.crop.m_len);
    if (b.frames == 0) continue;
    const TextItem& item = split.items[s.item];
    const Clip& clip = split.clips[item.clip];
    const int shown = kind == CropKind::Evaluator ? s.crop.m_len : max_length;  // rest stays zero padding
    const float* src = clip.features.data() + static_cast<std::size_t>(item.begin + s.crop.start) * b.dim;
    std::copy(src, src + static_cast<std::size_t>(shown) * b.dim,
              b.motion.begin() + static_cast<std::ptrdiff_t>(i) * b.frames * b.dim);
  }
  return b;
}

Batch window_batch(const DataSplit& split, const WindowIndex& windows, const std::vector<std::int64_t>& chosen) {
  Batch b;
  b.size = static_cast<int>(chosen.size());
  b.frames = windows.window();
  b.dim = split.dim;
  b.motion.resize(static_cast<std::size_t>(b.size) * b.frames * b.dim);
  for (int i = 0; i < b.size; ++i) {
    const WindowIndex::Window w = windows.at(chosen[i]);
    const Clip& clip = split.clips[w.clip];
    const float* src = clip.features.data() + static_cast<std::size_t>(w.start) * b.dim;
    std::copy(src, src + static_cast<std::size_t>(b.frames) * b.dim,
              b.motion.begin() + static_cast<std::ptrdiff_t>(i) * b.frames * b.dim);
    b.m_lens.push_back(b.frames);
  }
  return b;
}

std::vector<std::vector<std::int64_t>> epoch_batches(std::int64_t count, int batch_size, std::uint64_t seed,
                                                     bool drop_last) {
  if (batch_size < 1) fail("", "batch_size", "must be positive");
  std::vector<std::int64_t> order(static_cast<std::size_t>(std::max<std::int64_t>(count, 0)));
  std::iota(order.begin(), order.end(), 0);
  Rng rng(seed);
  std::shuffle(order.begin(), order.end(), rng);
  std::vector<std::vector<std::int64_t>> out;
  for (std::int64_t b = 0; b + batch_size <= count; b += batch_size)
    out.emplace_back(order.begin() + b, order.begin() + b + batch_size);
  const std::int64_t rest = count % batch_size;
  if (!drop_last && rest > 0 && count > 0) out.emplace_back(order.end() - rest, order.end());
  return out;
}

std::vector<LengthBatch> length_batches(const DataSplit& split, int batch_size, int max_frames, std::uint64_t seed,
                                        bool drop_last, const std::vector<int>* repeats) {
  if (batch_size < 1) fail("", "batch_size", "must be positive");
  if (max_frames < kUnitLength) fail("", "max_frames", "must be at least one unit");
  const int count = static_cast<int>(split.items.size());
  std::vector<int> order(static_cast<std::size_t>(count));
  std::iota(order.begin(), order.end(), 0);
  if (repeats != nullptr) {
    if (repeats->size() != split.items.size())
      fail("", "repeats", "one count per item needed, got " + std::to_string(repeats->size()) + " for " +
                              std::to_string(split.items.size()) + " items");
    order.clear();
    for (int i = 0; i < count; ++i) {
      const int r = (*repeats)[static_cast<std::size_t>(i)];
      if (r < 0) fail("", "repeats", "must be >= 0, got " + std::to_string(r));
      order.insert(order.end(), static_cast<std::size_t>(r), i);
    }
  }
  Rng rng(seed);
  std::shuffle(order.begin(), order.end(), rng);
  if (drop_last) order.resize(order.size() - order.size() % static_cast<std::size_t>(batch_size));
  std::uniform_int_distribution<int> jitter(0, kLengthJitter - 1);
  std::vector<std::pair<int, int>> keyed;  // (length + jitter, item)
  for (int i : order) keyed.emplace_back(split.items[static_cast<std::size_t>(i)].length + jitter(rng), i);
  std::stable_sort(keyed.begin(), keyed.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<LengthBatch> out;
  for (std::size_t b = 0; b < keyed.size(); b += static_cast<std::size_t>(batch_size)) {
    LengthBatch batch;
    int shortest = std::numeric_limits<int>::max();
    for (std::size_t k = b; k < std::min(keyed.size(), b + static_cast<std::size_t>(batch_size)); ++k) {
      batch.items.push_back(keyed[k].second);
      shortest = std::min(shortest, split.items[static_cast<std::size_t>(keyed[k].second)].length);
    }
    batch.max_length = std::min(shortest, max_frames) / kUnitLength * kUnitLength;
    out.push_back(std::move(batch));
  }
  std::shuffle(out.begin(), out.end(), rng);
  return out;
}

std::vector<int> content_balance_repeats(const DataSplit& split, const fs::path& dir, double power, int max_repeat) {
  if (!(power >= 0.0)) fail("", "bucket_balance", "must be >= 0");
  if (max_repeat < 1) fail("", "max_repeat", "must be >= 1");
  std::vector<int> out(split.items.size(), 1);
  if (power == 0.0 || split.items.empty()) return out;
  const fs::path csv = dir / "index.csv";
  std::ifstream in(csv);
  if (!in) fail(csv.string(), "", "missing (needed to balance the bucketed epochs by action)");
  std::string line;
  std::getline(in, line);
  const auto columns = [](const std::string& l) {
    std::vector<std::string> f(1);
    for (char c : l) {
      if (c == ',') f.emplace_back();
      else if (c != '\r') f.back() += c;
    }
    return f;
  };
  const std::vector<std::string> head = columns(line);
  const auto col = [&](const char* name) {
    const auto it = std::find(head.begin(), head.end(), name);
    if (it == head.end()) fail(csv.string(), name, "column missing");
    return static_cast<std::size_t>(it - head.begin());
  };
  const std::size_t id_col = col("id"), action_col = col("described_as");
  std::map<std::string, std::string> action_of;
  while (std::getline(in, line)) {
    const std::vector<std::string> f = columns(line);
    if (f.size() > std::max(id_col, action_col)) action_of[f[id_col]] = f[action_col];
  }
  // A mirror shows the other side: "wave-left-hand" -> "wave-right-hand".
  const auto mirrored = [](std::string a) {
    for (const auto& [from, to] : {std::pair<std::string, std::string>{"left", "\x01"}, {"right", "left"}, {"\x01", "right"}})
      for (auto p = a.find(from); p != std::string::npos; p = a.find(from, p + to.size())) a.replace(p, from.size(), to);
    return a;
  };
  std::vector<std::string> item_action(split.items.size());
  std::map<std::string, int> count;
  for (std::size_t k = 0; k < split.items.size(); ++k) {
    const std::string& id = split.clips[static_cast<std::size_t>(split.items[k].clip)].id;
    const bool mirror = !id.empty() && id[0] == 'M';
    const auto it = action_of.find(mirror ? id.substr(1) : id);
    if (it == action_of.end()) fail(csv.string(), id, "clip of the " + split.name + " split not listed");
    item_action[k] = mirror ? mirrored(it->second) : it->second;
    ++count[item_action[k]];
  }
  int most = 0;
  for (const auto& [a, n] : count) most = std::max(most, n);
  for (std::size_t k = 0; k < out.size(); ++k) {
    const double w = std::pow(static_cast<double>(most) / count[item_action[k]], power);
    out[k] = static_cast<int>(std::lround(std::min<double>(max_repeat, w)));
  }
  return out;
}

// ---- background assembly ------------------------------------------------------------------

BatchQueue::BatchQueue(int first, int count, std::function<Batch(int)> make, int capacity)
    : make_(std::move(make)), next_make_(first), next_take_(first), count_(count), capacity_(std::max(1, capacity)) {
  thread_ = std::thread([this] { run(); });
}

BatchQueue::~BatchQueue() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

void BatchQueue::run() {
  for (;;) {
    int index;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      cv_.wait(lock, [&] { return stop_ || static_cast<int>(ready_.size()) < capacity_; });
      if (stop_ || next_make_ >= count_) return;
      index = next_make_;
    }
    try {
      Batch b = make_(index);
      std::lock_guard<std::mutex> lock(mutex_);
      ready_.push_back(std::move(b));
      ++next_make_;
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex_);
      error_ = std::current_exception();
      stop_ = true;
    }
    cv_.notify_all();
  }
}

std::optional<Batch> BatchQueue::next() {
  std::unique_lock<std::mutex> lock(mutex_);
  if (next_take_ >= count_) return std::nullopt;
  cv_.wait(lock, [&] { return !ready_.empty() || error_ || stop_; });
  if (ready_.empty()) {
    if (error_) std::rethrow_exception(error_);
    return std::nullopt;
  }
  Batch b = std::move(ready_.front());
  ready_.pop_front();
  ++next_take_;
  lock.unlock();
  cv_.notify_all();
  return b;
}

}  // namespace t2m::train
