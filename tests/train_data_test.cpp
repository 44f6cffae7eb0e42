// model/train_data.h: the official data handling of the training scripts (docs/official_t2m.md §4, §5).
#include "model/train_data.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>

#include <unistd.h>

#include "shared_data.h"
#include "skeleton/error.h"
#include "skeleton/npy.h"
#include "train_fixture.h"

namespace fs = std::filesystem;
using namespace t2m::train;

namespace {

fs::path temp_dir(const std::string& name) {
  return fs::temp_directory_path() / ("t2m_train_data_" + name + "_" + std::to_string(::getpid()));
}

Stats unit_stats(int dim = t2m::test::kFixtureDim) {
  return Stats{std::vector<float>(dim, 0.0f), std::vector<float>(dim, 1.0f)};
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const t2m::Error& e) {
    return e.what();
  }
  return "";
}

t2m::text::WordVectors tiny_vectors(const fs::path& glove) { return t2m::text::read_glove_text(glove); }

}  // namespace

// ---- bad input first ----------------------------------------------------------------------

TEST(TrainData, RefusesBadFolders) {
  const fs::path dir = temp_dir("bad");
  t2m::test::make_tiny_dataset(dir, 6, 2);
  const Stats s = unit_stats();
  DataOptions o;
  EXPECT_NE(error_of([&] { load_split(dir / "nope", "train", s, o); }).find("no such dataset folder"), std::string::npos);
  EXPECT_NE(error_of([&] { load_split(dir, "missing_split", s, o); }).find("missing split list"), std::string::npos);

  t2m::test::write_text(dir / "empty.txt", "\n\n");
  EXPECT_NE(error_of([&] { load_split(dir, "empty", s, o); }).find("empty split"), std::string::npos);

  t2m::test::write_text(dir / "ghost.txt", "999999\n");
  const std::string ghost = error_of([&] { load_split(dir, "ghost", s, o); });
  EXPECT_NE(ghost.find("999999.npy"), std::string::npos) << ghost;
  EXPECT_NE(ghost.find("missing"), std::string::npos) << ghost;

  // Wrong width.
  std::vector<float> narrow(50 * 10, 0.0f);
  t2m::write_npy(dir / "new_joint_vecs" / "narrow.npy", narrow.data(), {50, 10});
  t2m::test::write_text(dir / "texts" / "narrow.txt", "a person walks#a/DET person/NOUN walk/VERB#0.0#0.0\n");
  t2m::test::write_text(dir / "narrow.txt", "narrow\n");
  const std::string wide = error_of([&] { load_split(dir, "narrow", s, o); });
  EXPECT_NE(wide.find("narrow.npy"), std::string::npos) << wide;
  EXPECT_NE(wide.find("10 features"), std::string::npos) << wide;

  // NaN values.
  std::vector<float> nan(50 * 263, 0.0f);
  nan[100] = std::nanf("");
  t2m::write_npy(dir / "new_joint_vecs" / "nan.npy", nan.data(), {50, 263});
  t2m::test::write_text(dir / "texts" / "nan.txt", "a person walks#a/DET person/NOUN walk/VERB#0.0#0.0\n");
  t2m::test::write_text(dir / "nan.txt", "nan\n");
  EXPECT_NE(error_of([&] { load_split(dir, "nan", s, o); }).find("nan.npy"), std::string::npos);

  // Caption lines that do not parse: too few fields, a token without a tag, a time that is no number.
  std::vector<float> ok(50 * 263, 0.0f);
  t2m::write_npy(dir / "new_joint_vecs" / "cap.npy", ok.data(), {50, 263});
  t2m::test::write_text(dir / "cap.txt", "cap\n");
  for (const std::string line : {"a person walks#a/DET person/NOUN", "a person#a/DET person#0.0#0.0",
                                 "a person#a/DET person/NOUN#zero#0.0"}) {
    t2m::test::write_text(dir / "texts" / "cap.txt", "fine#fine/ADJ#0.0#0.0\n" + line + "\n");
    const std::string e = error_of([&] { load_split(dir, "cap", s, o); });
    EXPECT_NE(e.find("cap.txt"), std::string::npos) << line << " -> " << e;
    EXPECT_NE(e.find("line 2"), std::string::npos) << line << " -> " << e;
  }
  // A missing text file.
  fs::remove(dir / "texts" / "cap.txt");
  EXPECT_NE(error_of([&] { load_split(dir, "cap", s, o); }).find("cap.txt"), std::string::npos);
  // Every clip outside the length filter.
  std::vector<float> shorty(30 * 263, 0.0f);
  t2m::write_npy(dir / "new_joint_vecs" / "short.npy", shorty.data(), {30, 263});
  t2m::test::write_text(dir / "texts" / "short.txt", "a person walks#a/DET person/NOUN walk/VERB#0.0#0.0\n");
  t2m::test::write_text(dir / "short.txt", "short\n");
  EXPECT_NE(error_of([&] { load_split(dir, "short", s, o); }).find("no text-motion item"), std::string::npos);
  // Statistics of the wrong size, and a non-positive std.
  EXPECT_NE(error_of([&] { read_dataset_stats(dir, 251); }).find("Mean.npy"), std::string::npos);
  std::vector<float> zero(263, 0.0f);
  t2m::write_npy(dir / "Std.npy", zero.data(), {263});
  EXPECT_NE(error_of([&] { read_dataset_stats(dir, 263); }).find("not positive"), std::string::npos);
  EXPECT_NE(error_of([] { joints_of_dim(100); }).find("dim_pose"), std::string::npos);
  fs::remove_all(dir);
}

TEST(TrainData, CropsRefuseTooShortClips) {
  Rng rng(1);
  EXPECT_THROW(train_crop(39, 40, rng), t2m::Error);
  EXPECT_THROW(eval_crop(3, rng), t2m::Error);
}

// ---- statistics: the double feature scaling ---------------------------------------------------

TEST(TrainData, FeatureScaledStdIsDividedBy25OnRootAndContacts) {
  T2M_REQUIRE_SHARED("data/humanml3d/Std.npy");
  const Stats raw = read_dataset_stats(t2m::test::shared_path("data/humanml3d"), 263);
  const Stats meta = feature_scaled(raw);
  for (int d = 0; d < 263; ++d) {
    const bool scaled = d < 4 || d >= 259;
    EXPECT_NEAR(raw.std[d] / meta.std[d], scaled ? 25.0 : 1.0, 1e-4) << d;
    EXPECT_EQ(raw.mean[d], meta.mean[d]);
  }
  // The values of docs/official_t2m.md §5.6: 0.000513, 0.000677, 0.006151, feet 0.014237.
  EXPECT_NEAR(meta.std[0], 0.000513, 1e-6);
  EXPECT_NEAR(meta.std[1], 0.000677, 1e-6);
  EXPECT_NEAR(meta.std[3], 0.006151, 1e-6);
  EXPECT_NEAR(meta.std[262], 0.014237, 1e-6);
  // One application (a single dataset) would be /5.
  EXPECT_NEAR(raw.std[0] / feature_scaled(raw, 5.0, 1).std[0], 5.0, 1e-4);
}

// ---- crops against the official rules (docs/official_t2m.md §4.3, §5.7) -------------------------

TEST(TrainData, TrainCropEdges) {
  struct Case {
    int length, max_length;
    std::set<int> m_lens;  // possible m_len
    bool start_zero;       // the crop always starts at frame 0
  };
  const Case cases[] = {
      {40, 40, {40}, true},       // L == ML: as is
      {43, 40, {40}, true},       // gap 0: m_len = ML, start 0 (randint(0, 0))
      {44, 40, {40, 44}, false},  // gap 1: double -> (0, ML); single -> ML + 4
      {47, 40, {40, 44}, false},
      {52, 40, {48, 52}, false},  // gap 3: ML + 12 single, ML + 8 double
      {199, 40, {196, 192}, false},
  };
  for (const Case& c : cases) {
    Rng rng(7);
    std::map<int, int> seen;
    for (int i = 0; i < 3000; ++i) {
      const Crop k = train_crop(c.length, c.max_length, rng);
      ASSERT_TRUE(c.m_lens.count(k.m_len)) << c.length << " gave " << k.m_len;
      ASSERT_GE(k.start, 0);
      ASSERT_LE(k.start, c.length - k.m_len);
      if (c.start_zero || k.m_len == c.max_length) {
        ASSERT_EQ(k.start, 0) << c.length;
      }
      ++seen[k.m_len];
    }
    if (c.m_lens.size() == 2) {
      // single, single, double: the longer virtual length with P 2/3.
      const int longer = *c.m_lens.rbegin();
      EXPECT_NEAR(seen[longer] / 3000.0, 2.0 / 3.0, 0.04) << c.length;
    }
  }
}

TEST(TrainData, LengthLabelsAreFloorOrFloorMinusOne) {
  // The length estimator's crop with ML = 20: label m_len / 4 = floor(L/4) w.p. 2/3, floor(L/4) - 1 w.p. 1/3.
  for (int length : {40, 41, 43, 57, 120, 199}) {
    Rng rng(3);
    std::map<int, int> labels;
    for (int i = 0; i < 3000; ++i) ++labels[train_crop(length, 20, rng).m_len / 4];
    ASSERT_EQ(labels.size(), 2u) << length;
    EXPECT_NEAR(labels[length / 4] / 3000.0, 2.0 / 3.0, 0.04) << length;
    EXPECT_GT(labels[length / 4 - 1], 0) << length;
  }
}

TEST(TrainData, EvalCropEdges) {
  for (int length : {40, 43, 44, 101, 196, 199}) {
    Rng rng(5);
    std::set<int> m_lens;
    for (int i = 0; i < 600; ++i) {
      const Crop c = eval_crop(length, rng);
      ASSERT_LE(c.m_len, kMaxMotionLength);
      ASSERT_LE(c.start + c.m_len, length);
      ASSERT_EQ(c.m_len % 4, 0);
      m_lens.insert(c.m_len);
    }
    EXPECT_EQ(m_lens, (std::set<int>{4 * (length / 4), 4 * (length / 4 - 1)})) << length;
  }
}

TEST(TrainData, WindowIndexFollowsTheOfficialMapping) {
  DataSplit split;
  split.dim = 1;
  for (int frames : {30, 20, 24, 28}) split.clips.push_back({"c", frames, std::vector<float>(frames)});
  const WindowIndex w(split, 24);
  // Clips >= 24 frames: 30 (6 starts), 24 (0), 28 (4): cumsum 0, 6, 6, 10.
  ASSERT_EQ(w.size(), 10);
  auto at = [&](std::int64_t i) { return std::make_pair(w.at(i).clip, w.at(i).start); };
  EXPECT_EQ(at(0), std::make_pair(0, 0));  // item 0: the first clip, start 0 ...
  EXPECT_EQ(at(1), std::make_pair(0, 0));  // ... and again for item 1
  EXPECT_EQ(at(6), std::make_pair(0, 5));
  EXPECT_EQ(at(7), std::make_pair(3, 0));  // the 24-frame clip contributes nothing
  EXPECT_EQ(at(9), std::make_pair(3, 2));  // the last start (3) is never used
  EXPECT_THROW(w.at(10), t2m::Error);
}

// ---- loading ---------------------------------------------------------------------------------

TEST(TrainData, LoadsItemsWithSubSegmentsAndFilters) {
  const fs::path dir = temp_dir("items");
  t2m::test::make_tiny_dataset(dir, 2, 1);
  // Clip 000000 gets a timed caption [1.0 s, 3.5 s) = frames [20, 70) (kept only if within the clip's
  // length) and a NaN-timed one, which counts as whole-clip.
  std::vector<float> m(120 * 263, 0.5f);
  t2m::write_npy(dir / "new_joint_vecs" / "000000.npy", m.data(), {120, 263});
  t2m::test::write_text(dir / "texts" / "000000.txt",
                        "a person walks#a/DET person/NOUN walk/VERB#0.0#0.0\n"
                        "a person jumps#a/DET person/NOUN jump/VERB#1.0#3.5\n"
                        "a person waves#a/DET person/NOUN wave/VERB#nan#nan\n"
                        "too short#too/ADV short/ADJ#1.0#2.0\n");
  DataOptions o;
  const DataSplit s = load_split(dir, "train", unit_stats(), o);
  ASSERT_EQ(s.clips.size(), 2u);
  int subs = 0, whole_000000 = 0;
  for (const TextItem& item : s.items) {
    if (item.key.size() == 8 && item.key[1] == '_') {
      ++subs;
      EXPECT_EQ(item.key.substr(2), "000000");
      EXPECT_GE(item.key[0], 'A');
      EXPECT_LE(item.key[0], 'W');
      EXPECT_EQ(item.begin, 20);
      EXPECT_EQ(item.length, 50);
      ASSERT_EQ(item.captions.size(), 1u);
      EXPECT_EQ(item.captions[0].text, "a person jumps");
    }
    if (item.key == "000000") {
      ++whole_000000;
      EXPECT_EQ(item.captions.size(), 2u);  // 0/0 and NaN/NaN
      EXPECT_EQ(item.length, 120);
    }
  }
  EXPECT_EQ(subs, 1);
  EXPECT_EQ(whole_000000, 1);
  for (std::size_t i = 1; i < s.items.size(); ++i) EXPECT_LE(s.items[i - 1].length, s.items[i].length);
  // Normalisation: (x - mean) / std.
  Stats st = unit_stats();
  st.mean.assign(263, 0.25f);
  st.std.assign(263, 0.5f);
  const DataSplit n = load_split(dir, "train", st, o);
  EXPECT_FLOAT_EQ(n.clips[0].features[0], 0.5f);
  // The autoencoder's view: no texts needed.
  const DataSplit motions = load_split(dir, "train", unit_stats(), o, false);
  EXPECT_TRUE(motions.items.empty());
  EXPECT_EQ(motions.clips.size(), 2u);
  fs::remove_all(dir);
}

TEST(TrainData, BatchesAreSortedPaddedAndReproducible) {
  const fs::path dir = temp_dir("batch");
  const auto tiny = t2m::test::make_tiny_dataset(dir, 12, 2);
  const DataSplit s = load_split(dir, "train", unit_stats(), DataOptions{});
  const auto vectors = tiny_vectors(tiny.vectors);
  const t2m::text::WordVectorizer vec(vectors);
  std::vector<int> chosen{0, 3, 5, 7, 9, 11};
  Rng a(42), b(42);
  const Batch x = text_batch(s, chosen, CropKind::Evaluator, 0, vec, a);
  const Batch y = text_batch(s, chosen, CropKind::Evaluator, 0, vec, b);
  EXPECT_EQ(x.motion, y.motion);
  EXPECT_EQ(x.cap_lens, y.cap_lens);
  EXPECT_EQ(x.frames, kMaxMotionLength);
  for (int i = 1; i < x.size; ++i) EXPECT_GE(x.cap_lens[i - 1], x.cap_lens[i]);
  for (int i = 0; i < x.size; ++i) {
    // Zero rows beyond m_len (zero in normalised space).
    for (int f = static_cast<int>(x.m_lens[i]); f < x.frames; ++f)
      ASSERT_EQ(x.motion[(static_cast<std::size_t>(i) * x.frames + f) * x.dim + 7], 0.0f);
  }
  Rng g(1);
  const Batch gen = text_batch(s, chosen, CropKind::Generator, 40, vec, g);
  EXPECT_EQ(gen.frames, 40);
  for (auto m : gen.m_lens) EXPECT_GE(m, 40);
  Rng l(1);
  const Batch len = text_batch(s, chosen, CropKind::Length, 20, vec, l);
  EXPECT_EQ(len.frames, 0);
  EXPECT_TRUE(len.motion.empty());
  EXPECT_EQ(len.word_emb.size(), chosen.size() * 22 * t2m::test::kFixtureWordDim);

  // Epoch plans: a permutation cut into full batches, or with the rest.
  const auto plan = epoch_batches(10, 3, 9);
  ASSERT_EQ(plan.size(), 3u);
  EXPECT_EQ(epoch_batches(10, 3, 9, false).size(), 4u);
  EXPECT_EQ(epoch_batches(10, 3, 9), plan);
  EXPECT_NE(epoch_batches(10, 3, 10), plan);
  fs::remove_all(dir);
}

// ---- length batches (the generator's bucketed epochs) ---------------------------------------

namespace {

DataSplit split_of_lengths(const std::vector<int>& lengths) {
  DataSplit s;
  for (int length : lengths) {
    TextItem item;
    item.length = length;
    s.items.push_back(item);
  }
  return s;
}

}  // namespace

TEST(TrainData, LengthBatchesRefuseBadArguments) {
  const DataSplit s = split_of_lengths({40, 44, 48});
  EXPECT_NE(error_of([&] { length_batches(s, 0, 196, 1); }).find("batch_size"), std::string::npos);
  EXPECT_NE(error_of([&] { length_batches(s, 2, 3, 1); }).find("max_frames"), std::string::npos);
  // Fewer items than a batch: no full batch, or one partial one.
  EXPECT_TRUE(length_batches(s, 4, 196, 1).empty());
  ASSERT_EQ(length_batches(s, 4, 196, 1, false).size(), 1u);
  EXPECT_EQ(length_batches(s, 4, 196, 1, false)[0].max_length, 40);
  EXPECT_TRUE(length_batches(DataSplit{}, 4, 196, 1, false).empty());
}

TEST(TrainData, LengthBatchesGroupSimilarLengthsAndCropAtTheShortest) {
  // Short and long clips mixed, as in a dataset of runs (about 60 frames) and walks (about 150).
  std::vector<int> lengths;
  for (int i = 0; i < 97; ++i) lengths.push_back(i % 3 == 0 ? 41 + i % 23 : 120 + (i * 7) % 77);
  const DataSplit s = split_of_lengths(lengths);
  struct Case {
    int batch_size, max_frames;
    bool drop_last;
  };
  for (const Case c : {Case{8, 196, true}, Case{8, 196, false}, Case{5, 100, true}, Case{97, 196, true},
                       Case{1, 196, true}}) {
    const std::string label = "batch " + std::to_string(c.batch_size) + " max " + std::to_string(c.max_frames) +
                              (c.drop_last ? " drop" : " keep");
    const auto plan = length_batches(s, c.batch_size, c.max_frames, 7, c.drop_last);
    const std::size_t full = lengths.size() / c.batch_size;
    const bool partial = !c.drop_last && lengths.size() % c.batch_size != 0;
    ASSERT_EQ(plan.size(), full + (partial ? 1 : 0)) << label;
    std::multiset<int> seen;
    std::vector<std::pair<int, int>> ranges;  // (shortest, longest) per batch
    for (const LengthBatch& b : plan) {
      ASSERT_FALSE(b.items.empty()) << label;
      EXPECT_TRUE(b.items.size() == static_cast<std::size_t>(c.batch_size) || partial) << label;
      int shortest = 1 << 30, longest = 0;
      for (int i : b.items) {
        seen.insert(i);
        shortest = std::min(shortest, lengths[i]);
        longest = std::max(longest, lengths[i]);
      }
      // ML: the shortest item floored to whole units, capped; every item is long enough for it.
      EXPECT_EQ(b.max_length, std::min(shortest, c.max_frames) / 4 * 4) << label;
      ranges.emplace_back(shortest, longest);
    }
    // Each item at most once; with drop_last only count % batch_size items sit out, else none.
    EXPECT_EQ(seen.size(), plan.size() == full ? full * c.batch_size : lengths.size()) << label;
    EXPECT_EQ(std::set<int>(seen.begin(), seen.end()).size(), seen.size()) << label;
    // Sorted by length up to the jitter: of any two batches, one's longest item outlasts the other's
    // shortest by less than the jitter.
    for (std::size_t a = 0; a < ranges.size(); ++a)
      for (std::size_t b = a + 1; b < ranges.size(); ++b)
        EXPECT_LT(std::min(ranges[a].second - ranges[b].first, ranges[b].second - ranges[a].first), kLengthJitter)
            << label;
  }
  // Short clips make short batches of their own (a curriculum at 30 codes would leave them out).
  const auto plan = length_batches(s, 8, 196, 7);
  EXPECT_TRUE(std::any_of(plan.begin(), plan.end(), [](const LengthBatch& b) { return b.max_length <= 48; }));
  // Seeded: the same seed, the same plan; another seed, another order and other batches.
  auto items_of = [](const std::vector<LengthBatch>& p) {
    std::vector<std::vector<int>> out;
    for (const LengthBatch& b : p) out.push_back(b.items);
    return out;
  };
  EXPECT_EQ(items_of(length_batches(s, 8, 196, 7)), items_of(plan));
  EXPECT_NE(items_of(length_batches(s, 8, 196, 8)), items_of(plan));
}

namespace {

// A split of clips with ids (mirrors "M...") and one item each, and its index.csv.
DataSplit split_of_ids(const std::vector<std::string>& ids) {
  DataSplit s;
  s.name = "train";
  for (std::size_t k = 0; k < ids.size(); ++k) {
    Clip c;
    c.id = ids[k];
    s.clips.push_back(c);
    TextItem item;
    item.clip = static_cast<int>(k);
    item.length = 40 + static_cast<int>(k);
    s.items.push_back(item);
  }
  return s;
}

}  // namespace

TEST(TrainData, ContentBalanceRefusesBadInput) {
  const fs::path dir = temp_dir("balance_bad");
  fs::create_directories(dir);
  const DataSplit s = split_of_ids({"000000", "M000000"});
  EXPECT_NE(error_of([&] { content_balance_repeats(s, dir, 0.5); }).find("index.csv"), std::string::npos);
  std::ofstream(dir / "index.csv") << "id,content\n000000,walk\n";
  EXPECT_NE(error_of([&] { content_balance_repeats(s, dir, 0.5); }).find("described_as"), std::string::npos);
  std::ofstream(dir / "index.csv") << "id,described_as\n000001,walk\n";
  EXPECT_NE(error_of([&] { content_balance_repeats(s, dir, 0.5); }).find("000000"), std::string::npos);
  EXPECT_NE(error_of([&] { content_balance_repeats(s, dir, -1.0); }).find("bucket_balance"), std::string::npos);
  EXPECT_NE(error_of([&] { content_balance_repeats(s, dir, 0.5, 0); }).find("max_repeat"), std::string::npos);
  // Repeats of the wrong size or negative.
  const std::vector<int> short_list = {1}, negative = {1, -1};
  EXPECT_NE(error_of([&] { length_batches(s, 1, 196, 1, true, &short_list); }).find("repeats"), std::string::npos);
  EXPECT_NE(error_of([&] { length_batches(s, 1, 196, 1, true, &negative); }).find("repeats"), std::string::npos);
  // Power 0 needs no index.
  fs::remove_all(dir);
  EXPECT_EQ(content_balance_repeats(s, dir, 0.0), (std::vector<int>{1, 1}));
}

TEST(TrainData, ContentBalanceRepeatsRareActionsOnTheirShownSide) {
  const fs::path dir = temp_dir("balance");
  fs::create_directories(dir);
  // 16 walks, 4 left-hand waves (2 takes + their mirrors, which show right-hand waves), 1 walk-back
  // (its mirror is a walk-back too).
  std::ofstream csv(dir / "index.csv");
  csv << "id,source,start_frame,end_frame,content,style,described_as,split\n";
  std::vector<std::string> ids;
  for (int k = 0; k < 8; ++k) {
    const std::string id = "0000" + std::to_string(10 + k);
    csv << id << ",x,0,1,walk,normal,walk,train\n";
    ids.push_back(id);
    ids.push_back("M" + id);
  }
  csv << "000030,x,0,1,wave-left-hand,normal,wave-left-hand,train\n000031,x,0,1,wave-left-hand,normal,wave-left-hand,train\n";
  csv << "000040,x,0,1,walk-back,sad,walk-back,train\n";
  csv.close();
  ids.insert(ids.end(), {"000030", "M000030", "000031", "M000031", "000040", "M000040"});
  const DataSplit s = split_of_ids(ids);
  const struct {
    double power;
    int walk, wave, walk_back;  // repeats
  } cases[] = {{0.0, 1, 1, 1}, {0.5, 1, 3, 3}, {1.0, 1, 4, 4}, {2.0, 1, 4, 4}};
  for (const auto& c : cases) {
    const std::vector<int> r = content_balance_repeats(s, dir, c.power);
    ASSERT_EQ(r.size(), ids.size());
    for (std::size_t k = 0; k < ids.size(); ++k) {
      // walks 16, waves 2 per side (sqrt(8) = 2.83 -> 3), walk-back 2 (3)
      const int expected = k < 16 ? c.walk : k < 20 ? c.wave : c.walk_back;
      EXPECT_EQ(r[k], expected) << "power " << c.power << " " << ids[k];
    }
  }
  EXPECT_EQ(content_balance_repeats(s, dir, 1.0, 8)[16], 8);  // 16 / 2, under the cap 8
  // The epoch holds every item its repeat count of times; repeats of nullptr and of ones agree.
  const std::vector<int> r = content_balance_repeats(s, dir, 0.5);
  std::map<int, int> seen;
  for (const LengthBatch& b : length_batches(s, 1, 196, 5, true, &r))
    for (int i : b.items) ++seen[i];
  for (std::size_t k = 0; k < ids.size(); ++k) EXPECT_EQ(seen[static_cast<int>(k)], r[k]) << ids[k];
  const std::vector<int> ones(ids.size(), 1);
  const auto a = length_batches(s, 4, 196, 5, true), b = length_batches(s, 4, 196, 5, true, &ones);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) EXPECT_EQ(a[k].items, b[k].items);
  fs::remove_all(dir);
}

TEST(TrainData, BatchQueueKeepsOrderAndRethrows) {
  std::vector<int> sizes;
  {
    BatchQueue q(2, 9, [](int i) {
      Batch b;
      b.size = i;
      return b;
    });
    while (auto b = q.next()) sizes.push_back(b->size);
  }
  EXPECT_EQ(sizes, (std::vector<int>{2, 3, 4, 5, 6, 7, 8}));
  BatchQueue bad(0, 5, [](int i) -> Batch {
    if (i == 2) t2m::fail("x.npy", "", "broken");
    return Batch{};
  });
  EXPECT_TRUE(bad.next().has_value());
  EXPECT_TRUE(bad.next().has_value());
  EXPECT_THROW(bad.next(), t2m::Error);
  // Destroying a queue whose consumer stopped early must not hang.
  BatchQueue early(0, 100, [](int) { return Batch{}; }, 2);
  EXPECT_TRUE(early.next().has_value());
}
