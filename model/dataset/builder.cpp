#include "model/dataset/builder.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

#include "model/dataset/directions.h"
#include "model/dataset/layout_writer.h"
#include "skeleton/progress.h"
#include "model/dataset/sources.h"
#include "model/dataset/statistics.h"
#include "model/dataset/text_lines.h"
#include "model/dataset/tokens.h"
#include "skeleton/bvh.h"
#include "skeleton/error.h"
#include "skeleton/features.h"
#include "skeleton/rig_map.h"
#include "skeleton/skeleton_def.h"

namespace t2m::dataset {
namespace fs = std::filesystem;
namespace {

constexpr double kFps = 20.0;  // HumanML3D's rate; texts' times are in seconds at this rate

// Why a take was not used, as the summary counts it.
constexpr const char* kDropUnreadable = "unreadable BVH or unknown rig";
constexpr const char* kDropShort = "shorter than 40 frames at 20 fps";
constexpr const char* kDropNonFinite = "non-finite features";
constexpr const char* kDropLabel = "missing or bad label";
constexpr const char* kDropFailed = "processing failed";

struct Item {
  std::string provisional;   // file name until the ids are given
  int begin = 0, end = 0;    // joint frames at 20 fps within the source file, [begin, end)
  std::string described_as;  // the content the captions describe (after the direction check)
  int frames = 0;            // feature frames
  int captions = 0;
};

struct TakeResult {
  bool done = false;
  std::string drop_class, drop_reason;
  std::vector<Item> items;
  FeatureMoments moments{t2m_skeleton().feature_dim()};
  std::set<std::string> words;
};

// Raised for output failures: they stop the build instead of skipping a take.
struct OutputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

JointMotion slice(const JointMotion& m, int begin, int end) {
  JointMotion out(end - begin, m.num_joints, m.fps);
  std::copy(m.positions.begin() + static_cast<std::ptrdiff_t>(begin) * m.num_joints,
            m.positions.begin() + static_cast<std::ptrdiff_t>(end) * m.num_joints, out.positions.begin());
  return out;
}

bool finite(const FeatureMotion& f) {
  return std::all_of(f.values.begin(), f.values.end(), [](float v) { return std::isfinite(v); });
}

void add_words(const std::string& tokens, std::set<std::string>& words) {
  std::istringstream ss(tokens);
  std::string tok;
  while (ss >> tok) words.insert(tok.substr(0, tok.find('/')));
}

std::vector<TextLine> tag(const std::vector<std::string>& captions, const Tokenize& tokenize, std::set<std::string>& words) {
  std::vector<TextLine> lines;
  for (const auto& c : captions) {
    TextLine l;
    l.caption = c;
    l.tokens = tokenize(c);
    add_words(l.tokens, words);
    lines.push_back(std::move(l));
  }
  return lines;
}

void process_take(const Take& take, std::size_t take_index, const BuildConfig& cfg, const Tokenize& tokenize,
                  const LayoutWriter& writer, TakeResult& result) {
  const SkeletonDef& skel = t2m_skeleton();
  JointMotion joints;
  try {
    const BvhMotion bvh = read_bvh(take.file);
    RigMapOptions rig;
    rig.fps = kFps;
    joints = bvh_to_t2m_joints(bvh, rig);
  } catch (const Error& e) {
    result.drop_class = kDropUnreadable;
    result.drop_reason = e.what();
    return;
  }
  int offset = 0;
  if (take.start_s != 0.0 || take.end_s != 0.0) {
    offset = std::min(joints.num_frames, static_cast<int>(std::lround(take.start_s * kFps)));
    const int end = std::min(joints.num_frames, static_cast<int>(std::lround(take.end_s * kFps)));
    joints = slice(joints, offset, std::max(offset, end));
  }
  const std::vector<Window> windows = plan_windows(joints.num_frames, cfg.windows);
  if (windows.empty()) {
    result.drop_class = kDropShort;
    result.drop_reason = take.file.string() + ": " + std::to_string(joints.num_frames) + " frames at 20 fps";
    return;
  }
  for (std::size_t w = 0; w < windows.size(); ++w) {
    const JointMotion part = slice(joints, windows[w].begin, windows[w].end);
    ProcessFileJob process;
    process.joints = &part;
    process.skeleton = &skel;
    process.source = take.file.string();
    const FeatureMotion features = process.run();
    RecoverFromRicJob recover;
    recover.features = &features;
    recover.skeleton = &skel;
    const JointMotion new_joints = recover.run();

    FeatureMotion mirror_features;
    JointMotion mirror_joints;
    if (cfg.mirror) {
      MirrorJointsJob mirror;
      mirror.joints = &part;
      mirror.skeleton = &skel;
      const JointMotion mirrored = mirror.run();
      ProcessFileJob mprocess = process;
      mprocess.joints = &mirrored;
      mirror_features = mprocess.run();
      RecoverFromRicJob mrecover;
      mrecover.features = &mirror_features;
      mrecover.skeleton = &skel;
      mirror_joints = mrecover.run();
    }
    if (!finite(features) || (cfg.mirror && !finite(mirror_features))) {
      result.items.clear();
      result.drop_class = kDropNonFinite;
      result.drop_reason = take.file.string() + ": window " + std::to_string(w);
      return;
    }

    Item item;
    item.begin = offset + windows[w].begin;
    item.end = offset + windows[w].end;
    item.frames = features.num_frames;
    std::vector<std::string> captions = take.captions;
    if (captions.empty()) {
      item.described_as = content_from_motion(take.content, probe_directions(new_joints));
      captions = generate_captions(item.described_as, take.style,
                                   clip_seed(cfg.seed, take.key + "#" + std::to_string(w)), cfg.captions);
    } else {
      item.described_as = take.content;
    }
    item.captions = static_cast<int>(captions.size());
    const std::vector<TextLine> lines = tag(captions, tokenize, result.words);
    char name[48];
    std::snprintf(name, sizeof name, "tmp%06zu_%03zu", take_index, w);
    item.provisional = name;
    try {
      writer.write_motion(item.provisional, new_joints, features);
      writer.write_texts(item.provisional, lines);
      if (cfg.mirror) {
        std::vector<std::string> swapped;
        for (const auto& c : captions) swapped.push_back(swap_left_right(c));
        writer.write_motion("M" + item.provisional, mirror_joints, mirror_features);
        writer.write_texts("M" + item.provisional, tag(swapped, tokenize, result.words));
      }
    } catch (const Error& e) {
      throw OutputError(e.what());
    }
    result.moments.add(features);
    if (cfg.mirror) result.moments.add(mirror_features);
    result.items.push_back(std::move(item));
  }
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

std::string config_text(const BuildConfig& c, int threads) {
  std::ostringstream s;
  s << "t2m dataset build";
  for (const auto& src : c.sources) s << " --source " << src.string();
  if (!c.labels.empty()) s << " --labels " << c.labels.string();
  s << " --out " << c.out.string() << " --seed " << c.seed << " --threads " << threads << (c.mirror ? "" : " --no-mirror");
  if (c.captions.plain_captions > 0) s << " --plain-captions " << c.captions.plain_captions;
  if (c.captions.varied_captions) s << " --varied-captions";
  s << "\n";
  s << "windows: " << c.windows.min_feature_frames << " <= feature frames <= " << c.windows.max_feature_frames
    << " (longer takes cut into near-equal windows, separate ids)\n";
  s << "captions per motion: " << c.captions.min_captions << "-" << c.captions.max_captions;
  if (c.captions.plain_captions > 0) s << ", " << c.captions.plain_captions << " of a styled motion's without the style";
  if (c.captions.varied_captions) s << ", varied phrasing";
  s << "\n";
  s << "splits by take, stratified by content: val " << c.splits.val_fraction << ", test " << c.splits.test_fraction
    << ", rest train; mirrors with their originals\n";
  return s.str();
}

}  // namespace

BuildSummary build_dataset(const BuildConfig& cfg) {
  const auto t0 = std::chrono::steady_clock::now();
  if (cfg.out.empty()) fail("", "--out", "no output folder given");
  if (cfg.sources.empty() && cfg.labels.empty()) fail("", "--source", "give --source DIR or --labels FILE.csv");

  TakeList list;
  if (!cfg.sources.empty()) list = scan_bandai_sources(cfg.sources);
  if (!cfg.labels.empty()) {
    TakeList table = scan_label_table(cfg.labels);
    list.takes.insert(list.takes.end(), table.takes.begin(), table.takes.end());
    list.skipped.insert(list.skipped.end(), table.skipped.begin(), table.skipped.end());
  }
  BuildSummary summary;
  for (const auto& s : list.skipped) {
    summary.dropped[kDropLabel]++;
    summary.warnings.push_back(s.reason);
  }
  summary.takes_found = static_cast<int>(list.takes.size() + list.skipped.size());
  if (list.takes.empty()) fail(cfg.sources.empty() ? cfg.labels.string() : cfg.sources.front().string(), "", "no usable takes");
  for (const auto& t : list.takes)
    if (t.captions.empty()) {  // fail early, before hours of work, on labels without phrases
      if (!known_content(t.content)) fail(t.file.string(), "content", "no captions for '" + t.content + "'");
      if (!known_style(t.style)) fail(t.file.string(), "style", "no captions for '" + t.style + "'");
    }

  LayoutWriter writer(cfg.out, cfg.replace);
  const Tokenize tokenize = cfg.tokenize ? cfg.tokenize : default_tokenizer();
  const int threads = std::max(1, cfg.threads > 0 ? cfg.threads : static_cast<int>(std::thread::hardware_concurrency()));
  summary.threads = threads;

  std::vector<TakeResult> results(list.takes.size());
  std::atomic<std::size_t> next{0};
  std::atomic<int> finished{0};
  std::atomic<bool> stop{false};
  std::mutex fatal_mutex;
  std::exception_ptr fatal;
  const auto worker = [&] {
    for (std::size_t i = next++; i < list.takes.size() && !stop; i = next++) {
      try {
        process_take(list.takes[i], i, cfg, tokenize, writer, results[i]);
      } catch (const OutputError&) {
        std::lock_guard<std::mutex> lock(fatal_mutex);
        if (!fatal) fatal = std::current_exception();
        stop = true;
      } catch (const Error& e) {
        // Anything else that goes wrong with one take (a degenerate pose, a caption without
        // words) skips the take.
        results[i].items.clear();
        results[i].drop_class = kDropFailed;
        results[i].drop_reason = e.what();
      } catch (...) {
        std::lock_guard<std::mutex> lock(fatal_mutex);
        if (!fatal) fatal = std::current_exception();
        stop = true;
      }
      results[i].done = true;
      ++finished;
    }
  };
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) pool.emplace_back(worker);
  {
    ProgressBar bar(static_cast<int>(list.takes.size()), "clips");
    while (finished < static_cast<int>(list.takes.size()) && !stop) {
      if (cfg.progress) bar.update(finished);
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
    for (auto& th : pool) th.join();
    if (cfg.progress && !stop) bar.finish();
  }
  if (fatal) std::rethrow_exception(fatal);

  // Ids in take order; splits per take; statistics merged in the same fixed order.
  std::vector<std::string> strata;
  std::vector<std::size_t> kept;
  for (std::size_t i = 0; i < results.size(); ++i) {
    if (!results[i].drop_class.empty()) {
      summary.dropped[results[i].drop_class]++;
      summary.warnings.push_back(results[i].drop_reason);
      continue;
    }
    kept.push_back(i);
    strata.push_back(list.takes[i].content);
  }
  if (kept.empty()) fail(cfg.out.string(), "", "no take gave a usable motion (see the warnings)");
  const std::vector<Split> splits = assign_splits(strata, cfg.seed, cfg.splits);

  FeatureMoments moments(t2m_skeleton().feature_dim());
  std::set<std::string> words;
  std::map<Split, std::vector<std::string>> split_ids;
  std::string index = "id,source,start_frame,end_frame,content,style,described_as,split\n";
  int next_id = 0;
  for (std::size_t k = 0; k < kept.size(); ++k) {
    const Take& take = list.takes[kept[k]];
    TakeResult& r = results[kept[k]];
    moments.merge(r.moments);
    words.insert(r.words.begin(), r.words.end());
    for (const Item& item : r.items) {
      char id[16];
      std::snprintf(id, sizeof id, "%06d", next_id++);
      writer.rename_item(item.provisional, id);
      if (cfg.mirror) writer.rename_item("M" + item.provisional, std::string("M") + id);
      split_ids[splits[k]].push_back(id);
      if (cfg.mirror) split_ids[splits[k]].push_back(std::string("M") + id);
      index += std::string(id) + "," + csv_field(take.file.string()) + "," + std::to_string(item.begin) + "," +
               std::to_string(item.end) + "," + csv_field(take.content) + "," + csv_field(take.style) + "," +
               csv_field(item.described_as) + "," + split_name(splits[k]) + "\n";
      const int copies = cfg.mirror ? 2 : 1;
      summary.motions++;
      summary.motions_total += copies;
      summary.captions += copies * item.captions;
      summary.frames += static_cast<long long>(copies) * item.frames;
      summary.per_content[take.content]++;
      if (!take.style.empty()) summary.per_style[take.style]++;
      if (item.described_as != take.content) summary.corrected[take.content + " -> " + item.described_as]++;
    }
    summary.takes_kept++;
  }
  for (const Split s : {Split::Train, Split::Val, Split::Test}) {
    auto& ids = split_ids[s];
    std::sort(ids.begin(), ids.end());
    writer.write_list(std::string(split_name(s)) + ".txt", ids);
    summary.split_ids[split_name(s)] = static_cast<int>(ids.size());
  }
  std::vector<std::string> train_val = split_ids[Split::Train];
  train_val.insert(train_val.end(), split_ids[Split::Val].begin(), split_ids[Split::Val].end());
  std::sort(train_val.begin(), train_val.end());
  writer.write_list("train_val.txt", train_val);
  std::vector<std::string> all = train_val;
  all.insert(all.end(), split_ids[Split::Test].begin(), split_ids[Split::Test].end());
  std::sort(all.begin(), all.end());
  writer.write_list("all.txt", all);

  const FeatureStatistics stats = official_statistics(moments, t2m_skeleton().num_joints);
  writer.write_vector_npy("Mean.npy", stats.mean);
  writer.write_vector_npy("Std.npy", stats.std);
  writer.write_file("index.csv", index);

  summary.vocabulary = static_cast<int>(words.size());
  summary.hours = summary.frames / kFps / 3600.0;
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  writer.write_file("summary.txt", config_text(cfg, threads) + "\n" + format_summary(summary));
  writer.commit();
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (cfg.log)
    for (const auto& w : summary.warnings) std::fprintf(cfg.log, "t2m: warning: skipped %s\n", w.c_str());
  return summary;
}

std::string format_summary(const BuildSummary& s) {
  std::ostringstream o;
  char buf[160];
  o << "takes: " << s.takes_found << " found, " << s.takes_kept << " kept";
  int dropped = 0;
  for (const auto& [why, n] : s.dropped) dropped += n;
  o << ", " << dropped << " dropped\n";
  for (const auto& [why, n] : s.dropped) o << "  dropped, " << why << ": " << n << "\n";
  std::snprintf(buf, sizeof buf, "motions: %d (%d with mirrors), %lld frames, %.2f h at 20 fps, %d captions\n",
                s.motions, s.motions_total, s.frames, s.hours, s.captions);
  o << buf;
  o << "splits:";
  for (const auto& [name, n] : s.split_ids) o << " " << name << " " << n;
  o << " (ids with mirrors)\n";
  o << "vocabulary: " << s.vocabulary << " words\n";
  o << "per content:";
  for (const auto& [c, n] : s.per_content) o << " " << c << " " << n;
  o << "\nper style:";
  for (const auto& [c, n] : s.per_style) o << " " << c << " " << n;
  o << "\n";
  if (!s.corrected.empty()) {
    o << "described from the motion instead of the label:";
    for (const auto& [c, n] : s.corrected) o << " [" << c << "] " << n;
    o << "\n";
  }
  std::snprintf(buf, sizeof buf, "time: %.1f s on %d threads\n", s.seconds, s.threads);
  o << buf;
  return o.str();
}

}  // namespace t2m::dataset
