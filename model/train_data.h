// The official training data handling (docs/official_t2m.md §4, §5), torch-free: a HumanML3D-layout folder
// (new_joint_vecs/, texts/, <split>.txt, Mean.npy, Std.npy) -> normalised clips and caption items
// -> the crops of each stage -> batches of flat float arrays that the trainer wraps as tensors.
//
// Randomness: every batch is drawn from its own std::mt19937_64 seeded from (seed, stream, epoch,
// batch), and an epoch's order from (seed, stream, epoch). So a batch does not depend on which thread
// made it or on how many batches were made before it, and a resumed run sees exactly the batches an
// uninterrupted one would.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <exception>
#include <filesystem>
#include <functional>
#include <mutex>
#include <optional>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "model/text/word_vectorizer.h"

namespace t2m::train {

inline constexpr int kUnitLength = 4;           // frames per snippet code
inline constexpr int kMaxMotionLength = 196;    // eval-style padding target (49 codes)
inline constexpr int kMaxLoadLength = 200;      // clips must be shorter than this (exclusive)
inline constexpr int kT2MMinLength = 40;        // min_motion_len, HumanML3D
inline constexpr int kKitMinLength = 24;        // min_motion_len, KIT-ML
inline constexpr double kTextFps = 20.0;        // caption times -> frames (hard-coded officially)
inline constexpr double kFeatBias = 5.0;        // feat_bias
// The train and val datasets share one std array (docs/official_t2m.md §5.6).
inline constexpr int kFeatBiasApplications = 2;

// Joints of a feature layout dim = 4 + 9(J-1) + 3J + 4 = 12J - 1; throws t2m::Error otherwise.
int joints_of_dim(int dim_pose);

// ---- statistics ---------------------------------------------------------------------------

struct Stats {
  std::vector<float> mean, std;
};

// Mean.npy / Std.npy of a dataset folder, each (dim_pose,), finite, std > 0.
Stats read_dataset_stats(const std::filesystem::path& dir, int dim_pose);

// The official feature scaling: std of the root dims 0..3 and the 4 foot-contact dims divided by
// feat_bias `applications` times (twice officially: /25); the other groups unchanged. These are the
// model's "meta" statistics, used for training and stored in the bundle.
Stats feature_scaled(const Stats& raw, double feat_bias = kFeatBias, int applications = kFeatBiasApplications);

// ---- the dataset --------------------------------------------------------------------------

struct Caption {
  std::string text;
  std::vector<std::string> tokens;  // "word/UPOS"
};

// One normalised motion file.
struct Clip {
  std::string id;
  int frames = 0;
  std::vector<float> features;  // frames x dim, (x - mean) / std
};

// A text-motion item: a whole clip with its whole-clip captions, or a timed sub-segment with its one
// caption (key "<letter>_<id>" as officially, the letter drawn from the load seed).
struct TextItem {
  std::string key;
  int clip = 0;
  int begin = 0, length = 0;  // frames within the clip
  std::vector<Caption> captions;
};

struct DataOptions {
  int dim_pose = 263;
  int min_length = kT2MMinLength;  // items keep min_length <= frames < kMaxLoadLength
  std::uint64_t seed = 0;          // for the sub-segment key letters only
};

struct DataSplit {
  std::string name;  // "train", "val", ...
  int dim = 0;
  std::vector<Clip> clips;      // every clip of the split list, in list order
  std::vector<TextItem> items;  // the text-motion items, stably sorted by length (official order)
};

// Loads `<dir>/<split>.txt` and every listed clip, normalised by `stats`. Every problem is a
// t2m::Error naming the file and the field, raised before any training starts: missing folder or split
// file, empty split, a listed id without its motion or text file, a motion of the wrong width, with
// NaN/inf or no frames, a caption line that does not parse, no item left after the length filters.
// `with_texts` false (autoencoder) skips the texts and the item list.
DataSplit load_split(const std::filesystem::path& dir, const std::string& split, const Stats& stats,
                     const DataOptions& options, bool with_texts = true);

// Items of `split` (indices into split.items) at least `min_frames` long (the curriculum's pointer).
std::vector<int> items_at_least(const DataSplit& split, int min_frames);

// ---- crops (docs/official_t2m.md §4.1, §4.2, §4.3, §5.7) ---------------------------------------------------

using Rng = std::mt19937_64;

// SplitMix64 of a few words: the seed of one epoch's order or one batch.
std::uint64_t mix_seed(std::uint64_t seed, std::uint64_t a, std::uint64_t b = 0, std::uint64_t c = 0);

// The autoencoder's windows over clips (MotionDatasetV2): a clip of L >= window frames contributes
// L - window starts. Item 0 -> (clip 0, start 0); item in (cumsum[k], cumsum[k+1]] -> (clip k,
// item - cumsum[k] - 1), reproducing the official searchsorted mapping (so (first, 0) appears twice
// and the last window of the last clip never).
class WindowIndex {
 public:
  WindowIndex(const DataSplit& split, int window);
  std::int64_t size() const { return cumsum_.empty() ? 0 : cumsum_.back(); }
  struct Window {
    int clip = 0;
    int start = 0;
  };
  Window at(std::int64_t item) const;
  int window() const { return window_; }

 private:
  int window_;
  std::vector<int> clips_;             // clip index of each contributing clip
  std::vector<std::int64_t> cumsum_;   // [0, n0, n0+n1, ...]
};

struct Crop {
  int start = 0;  // first frame within the item
  int m_len = 0;  // the length the networks are told (frames)
};

// The training crop of Text2MotionDataset for max length ML (= 4 * schedule_len; 20 for the length
// estimator) of an item of L >= ML frames: L == ML -> (0, ML); else gap = (L - ML) / 4 and a coin
// single/single/double; gap 0, or gap 1 with double -> (0, ML); else m_len = ML + 4 gap (single) or
// ML + 4 (gap - 1) (double), start ~ U{0..L - m_len}. The motion shown is frames [start, start + ML).
Crop train_crop(int length, int max_length, Rng& rng);

// The eval-style crop (Text2MotionDatasetV2): m_len = 4 floor(L/4) or, with P 1/3, 4 (floor(L/4) - 1);
// start ~ U{0..L - m_len}. The motion is zero-padded to kMaxMotionLength frames.
Crop eval_crop(int length, Rng& rng);

// ---- batches ------------------------------------------------------------------------------

// Flat row-major arrays; the trainer wraps them as tensors.
struct Batch {
  int size = 0;
  // Text (absent for the autoencoder): sorted by cap_len, descending (the packed GRUs need it).
  int text_length = 0;           // 22
  int word_dim = 0;              // 300
  std::vector<float> word_emb;   // size x text_length x word_dim
  std::vector<float> pos_ohot;   // size x text_length x 15
  std::vector<std::int64_t> cap_lens;
  std::vector<std::string> captions, keys;  // per row: the caption's text and its item's key
  std::vector<std::vector<std::string>> tokens;  // per row: the caption's tokens
  // Motion (absent for the length estimator), in the same sample order as the text.
  int frames = 0;
  int dim = 0;
  std::vector<float> motion;     // size x frames x dim
  std::vector<std::int64_t> m_lens;  // frames the networks are told (generator, evaluator, labels)
};

enum class CropKind {
  Length,     // train crop with ML = 20: only m_lens (label = m_len / 4), no motion
  Generator,  // train crop with ML = max_length: ML frames, m_len virtual
  Evaluator,  // eval crop, zero-padded to 196
};

// One text-motion batch of the items `chosen` (indices into split.items): per item a random caption
// and the crop of `kind`, encoded by `vectorizer`, then stably sorted by cap_len descending.
Batch text_batch(const DataSplit& split, const std::vector<int>& chosen, CropKind kind, int max_length,
                 const text::WordVectorizer& vectorizer, Rng& rng);

// One autoencoder batch: the windows `chosen` (indices into `windows`).
Batch window_batch(const DataSplit& split, const WindowIndex& windows, const std::vector<std::int64_t>& chosen);

// An epoch's batches: a seeded shuffle of 0..count-1 cut into batches; drop_last drops a partial one.
std::vector<std::vector<std::int64_t>> epoch_batches(std::int64_t count, int batch_size, std::uint64_t seed,
                                                     bool drop_last = true);

// A batch of items of similar length and the crop length they share.
struct LengthBatch {
  std::vector<int> items;  // indices into split.items
  int max_length = 0;      // ML: the shortest item's length floored to whole units, at most max_frames
};

// An epoch in which every item takes part at about its own length (the bucketed epochs after the
// generator's curriculum, whose long schedule lengths leave out short clips). Seeded: a shuffle; with
// drop_last, the count % batch_size items shuffled last sit the epoch out; the rest sorted by length
// plus a jitter of under kLengthJitter frames (so batches differ from epoch to epoch), cut into
// batches, and the batches shuffled.
inline constexpr int kLengthJitter = 8;
// `repeats` (optional, one count per item): an item takes part that many times in the epoch (0: not at
// all), so rare actions are drawn more often (content_balance_repeats); null: every item once.
std::vector<LengthBatch> length_batches(const DataSplit& split, int batch_size, int max_frames, std::uint64_t seed,
                                        bool drop_last = true, const std::vector<int>* repeats = nullptr);
// How often each item of `split` takes part in a bucketed epoch so that an action's share of the draws
// grows for rare actions: the items grouped by the action of their clip in <dir>/index.csv (column
// described_as; a mirror "M<id>" counted on the side it shows, left and right swapped), an action of n
// items repeated round(min(max_repeat, (n_max / n)^power)) times, n_max the largest action's count.
// power 0 gives every item once. Bandai-Namco at power 0.5: walk-back 4x, the diagonal walks 4x, the large
// actions 1x. Throws t2m::Error naming index.csv when it is missing, lacks the id/described_as columns or
// does not list a clip of the split, and for power < 0 or max_repeat < 1.
std::vector<int> content_balance_repeats(const DataSplit& split, const std::filesystem::path& dir, double power,
                                         int max_repeat = 4);

// ---- background assembly ------------------------------------------------------------------

// Makes batches first..count-1 with `make` on one background thread, at most `capacity` ahead of the
// consumer, so the cores compute instead of waiting. An exception in `make` is rethrown by next().
class BatchQueue {
 public:
  BatchQueue(int first, int count, std::function<Batch(int)> make, int capacity = 3);
  ~BatchQueue();
  BatchQueue(const BatchQueue&) = delete;
  BatchQueue& operator=(const BatchQueue&) = delete;
  // The next batch in order, or nullopt after the last.
  std::optional<Batch> next();

 private:
  void run();
  std::function<Batch(int)> make_;
  int next_make_, next_take_, count_, capacity_;
  std::deque<Batch> ready_;
  std::exception_ptr error_;
  bool stop_ = false;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::thread thread_;
};

}  // namespace t2m::train
