// t2m view driven as a user drives it: a private Xvfb, xdotool for the mouse and the keyboard (1 ms
// key taps), ImageMagick's `import` for screenshots, and the viewer's state file (--state-file, the
// UI's state as JSON after every change) to know where the widgets are and what each key and click
// did. Every step polls for its effect; no step sleeps for a fixed time and hopes.
//
// The script: launch -> first frame; type a description -> its tokens and length histogram appear
// before anything is generated; a typo fixed with a BackSpace tap; click a histogram bar -> that
// length is fixed; Enter -> samples play; the sample count to 8 and Generate -> 8 samples; Pause;
// the Export panel -> BVH and key-frame PNG files. Measured on the way (printed, not asserted):
// launch -> first frame, Enter -> first sample playing, and the viewer's CPU time over 10 s idle,
// playing 8 skeletons and paused (/proc/PID/stat utime + stime).
//
// The timeline script: the Timeline tab -> one empty row, Generate off with the row's problem; two
// rows typed -> a histogram each; moved down and back up, a third added and removed; a bar clicked on each -> its length given; Generate -> 3 samples
// of the timeline play, the playing segment goes from 1 to 2; Export -> the joints, features, BVH,
// JSON (segments, texts, start frames) and timeline.txt (the rows as `text#1.2s` lines).
//
// Skips, saying which, without Xvfb, xdotool, import, WordNet or the bundled model.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <set>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "bundle_fixture.h"  // TempDir
#include "render/image.h"
#include "skeleton/npy.h"

namespace fs = std::filesystem;
using json = nlohmann::json;
using Clock = std::chrono::steady_clock;
using namespace t2m;

namespace {

const char* kDescription = "a person walks forward and waves the right hand";
constexpr double kStepTimeout = 120.0;  // seconds for any one step (a shared machine may be slow)

std::string find_tool(const char* name) {
  for (const char* dir : {"/usr/bin/", "/usr/local/bin/", "/bin/"}) {
    const std::string p = std::string(dir) + name;
    if (::access(p.c_str(), X_OK) == 0) return p;
  }
  return "";
}

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// utime + stime of a process, in seconds.
double cpu_seconds(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string stat((std::istreambuf_iterator<char>(in)), {});
  const auto close = stat.rfind(')');
  if (close == std::string::npos) return -1.0;
  std::istringstream rest(stat.substr(close + 2));
  std::string field;
  long long utime = 0, stime = 0;
  for (int i = 3; i <= 15 && rest >> field; ++i) {
    if (i == 14) utime = std::stoll(field);
    if (i == 15) stime = std::stoll(field);
  }
  return static_cast<double>(utime + stime) / static_cast<double>(::sysconf(_SC_CLK_TCK));
}

pid_t spawn(const std::vector<std::string>& argv, const std::vector<std::string>& env = {}, const fs::path& cwd = {}) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    for (const auto& e : env) ::putenv(const_cast<char*>(e.c_str()));
    if (!cwd.empty() && ::chdir(cwd.c_str()) != 0) ::_exit(126);
    std::vector<char*> args;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    ::execv(args[0], args.data());
    ::_exit(127);
  }
  return pid;
}

void stop(pid_t& pid) {
  if (pid <= 0) return;
  ::kill(pid, SIGTERM);
  ::waitpid(pid, nullptr, 0);
  pid = -1;
}

class ScriptedViewer : public ::testing::Test {
 protected:
  void SetUp() override {
    xvfb_ = find_tool("Xvfb");
    xdotool_ = find_tool("xdotool");
    import_ = find_tool("import");
    if (xvfb_.empty()) GTEST_SKIP() << "Xvfb is not installed (apt-get install xvfb)";
    if (xdotool_.empty()) GTEST_SKIP() << "xdotool is not installed (apt-get install xdotool)";
    if (import_.empty()) GTEST_SKIP() << "ImageMagick's import is not installed (apt-get install imagemagick)";
    if (!fs::exists("/usr/share/wordnet")) GTEST_SKIP() << "WordNet (wordnet-base) is not installed";
    if (!fs::exists(fs::path(T2M_SOURCE_DIR) / "assets/default/bundle.json"))
      GTEST_SKIP() << "the bundled model assets/default is missing";
    if (::access(T2M_BINARY, X_OK) != 0) GTEST_SKIP() << "t2m is not built at " << T2M_BINARY;
    // A display of our own: the keys and the pointer go nowhere else.
    for (int d = 150 + static_cast<int>(::getpid() % 50); d < 250 && display_.empty(); ++d)
      if (!fs::exists("/tmp/.X11-unix/X" + std::to_string(d)) && !fs::exists("/tmp/.X" + std::to_string(d) + "-lock"))
        display_ = ":" + std::to_string(d);
    ASSERT_FALSE(display_.empty());
    xvfb_pid_ = spawn({xvfb_, display_, "-screen", "0", "1280x720x24", "-nolisten", "tcp"});
    const std::string socket = "/tmp/.X11-unix/X" + display_.substr(1);
    ASSERT_TRUE(poll([&] { return fs::exists(socket); }, 20.0)) << "Xvfb did not start on " << display_;
  }
  void TearDown() override {
    stop(viewer_pid_);
    stop(xvfb_pid_);
  }

  // Polls `done` every 20 ms for up to `timeout` seconds.
  bool poll(const std::function<bool()>& done, double timeout = kStepTimeout) {
    const auto t0 = Clock::now();
    while (seconds_since(t0) < timeout) {
      if (done()) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return done();
  }
  // The viewer's latest state (null before its first frame).
  json state() const {
    std::ifstream in(state_file_);
    if (!in) return nullptr;
    try {
      return json::parse(in);
    } catch (const json::exception&) {
      return nullptr;  // never half-written (atomic), but be safe
    }
  }
  bool until(const std::function<bool(const json&)>& cond, double timeout = kStepTimeout) {
    return poll([&] {
      const json s = state();
      return !s.is_null() && cond(s);
    }, timeout);
  }
  void xdo(const std::vector<std::string>& args) {
    std::string cmd = "DISPLAY=" + display_ + " " + xdotool_;
    for (const auto& a : args) cmd += " '" + a + "'";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  }
  // A left click at the centre of the widget `name` (or at fraction fx, fy of it).
  void click(const std::string& name, float fx = 0.5f, float fy = 0.5f) {
    // Where the widget is once the UI has settled (while playing it never sleeps, but holds still).
    until([](const json& st) { return st["idle"] == true || st["playing"] == true; }, 30.0);
    const json s = state();
    ASSERT_TRUE(s["rects"].contains(name)) << "no widget '" << name << "' on screen";
    const auto r = s["rects"][name];
    const int x = static_cast<int>(r[0].get<float>() + fx * r[2].get<float>());
    const int y = static_cast<int>(r[1].get<float>() + fy * r[3].get<float>());
    xdo({"mousemove", "--sync", std::to_string(x), std::to_string(y), "click", "1"});
  }
  render::Image screenshot(const std::string& name) {
    const fs::path p = tmp_.path / (name + ".png");
    const std::string cmd = "DISPLAY=" + display_ + " " + import_ + " -window root " + p.string();
    EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
    if (const char* keep = std::getenv("T2M_RENDER_KEEP")) fs::copy_file(p, fs::path(keep) / ("viewer_" + name + ".png"), fs::copy_options::overwrite_existing);
    return render::read_png(p);
  }
  // The share (%) of a rectangle's pixels that differ clearly from its most common colour: a blank
  // region has none; the histogram's bars, a figure, text have some.
  double drawn_in(const render::Image& img, const json& r) {
    std::map<std::uint32_t, int> count;
    std::vector<std::uint32_t> px;
    for (int y = static_cast<int>(r[1].get<float>()); y < static_cast<int>(r[1].get<float>() + r[3].get<float>()); ++y)
      for (int x = static_cast<int>(r[0].get<float>()); x < static_cast<int>(r[0].get<float>() + r[2].get<float>()); ++x) {
        const auto c = img.at(x, y);
        px.push_back((c.r << 16) | (c.g << 8) | c.b);
        ++count[px.back()];
      }
    if (px.empty()) return 0.0;
    std::uint32_t bg = 0;
    int most = 0;
    for (const auto& [v, n] : count)
      if (n > most) most = n, bg = v;
    auto channel = [](std::uint32_t v, int k) { return static_cast<int>((v >> (8 * k)) & 255); };
    int differ = 0;
    for (std::uint32_t v : px) {
      int d = 0;
      for (int k = 0; k < 3; ++k) d += std::abs(channel(v, k) - channel(bg, k));
      differ += d > 60;
    }
    return 100.0 * differ / static_cast<double>(px.size());
  }
  // True when the widget's rectangle lies inside the Generate panel (not scrolled out of sight).
  static bool visible(const json& st, const std::string& name) {
    if (!st["rects"].contains(name) || !st["rects"].contains("generate_panel")) return false;
    const auto r = st["rects"][name], p = st["rects"]["generate_panel"];
    return r[1].get<float>() >= p[1].get<float>() && r[1].get<float>() + r[3].get<float>() <= p[1].get<float>() + p[3].get<float>();
  }
  double cpu_over(double seconds) {
    const double c0 = cpu_seconds(viewer_pid_);
    std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
    return (cpu_seconds(viewer_pid_) - c0) / seconds * 100.0;  // % of one core
  }

  test::TempDir tmp_;
  std::string xvfb_, xdotool_, import_, display_;
  fs::path state_file_;
  pid_t xvfb_pid_ = -1, viewer_pid_ = -1;
};

}  // namespace

TEST_F(ScriptedViewer, EveryKeyAndClickHasItsEffect) {
  state_file_ = tmp_.path / "state.json";
  const fs::path out = tmp_.path / "export";
  const auto launched = Clock::now();
  viewer_pid_ = spawn({T2M_BINARY, "view", "--size", "1280x720", "--threads", "2", "--state-file", state_file_.string()},
                      {"DISPLAY=" + display_, "OMP_WAIT_POLICY=PASSIVE"});
  ASSERT_TRUE(until([](const json&) { return true; })) << "no first frame";
  const double first_frame = seconds_since(launched);
  ASSERT_TRUE(until([](const json& s) { return s["phase"] == "ready"; })) << state().dump();
  const double idle = cpu_over(10.0);

  // Type with 1 ms key taps (and a typo corrected with one BackSpace tap).
  click("text");
  xdo({"key", "--delay", "1", "ctrl+a"});  // replaces the starting description
  xdo({"type", "--delay", "1", std::string(kDescription) + "x"});
  ASSERT_TRUE(until([](const json& s) { return s["text"] == std::string(kDescription) + "x"; }, 30.0))
      << "typed keys were lost: " << state()["text"];
  xdo({"key", "--delay", "1", "BackSpace"});
  ASSERT_TRUE(until([](const json& s) { return s["text"] == kDescription; }, 30.0)) << "the BackSpace tap was lost";
  // The tokens and the histogram follow, before any generation.
  ASSERT_TRUE(until([](const json& s) {
    return !s["estimate"].is_null() && s["estimate"]["text"] == kDescription && !s["histogram"].is_null();
  })) << state().dump();
  json s = state();
  EXPECT_TRUE(s["samples"].empty());
  EXPECT_EQ(s["history"], 0);
  EXPECT_EQ(s["estimate"]["tokens"][0], "a/DET");
  EXPECT_GT(drawn_in(screenshot("typed"), s["rects"]["histogram"]), 5.0) << "the histogram region is blank";

  // A click on bar 30 fixes 30 codes (120 frames).
  const int bars = s["histogram"]["bars"], unit = s["histogram"]["unit_length"];
  click("histogram", (30 + 0.5f) / bars, 0.6f);
  ASSERT_TRUE(until([&](const json& st) { return st["fixed_length"] == 30 * unit; }, 30.0))
      << "the bar click did not fix its length: " << state()["fixed_length"];

  // Enter in the description generates; the samples play.
  click("text");
  const auto enter = Clock::now();
  xdo({"key", "--delay", "1", "Return"});
  ASSERT_TRUE(until([](const json& st) { return !st["samples"].empty() && st["playing"] == true; }))
      << "Enter did not generate: " << state()["message"];
  const double enter_to_play = seconds_since(enter);
  s = state();
  EXPECT_EQ(s["samples"].size(), 3u);
  for (const auto& smp : s["samples"]) EXPECT_EQ(smp["frames"], 30 * unit);
  EXPECT_GT(drawn_in(screenshot("generated"), json::array({20, 40, 400, 260})), 1.0) << "the scene shows no figure";

  // 8 samples: the slider's right end, then Generate.
  click("samples", 0.99f);
  ASSERT_TRUE(until([](const json& st) { return st["num_samples"] == 8; }, 30.0)) << state()["num_samples"];
  click("generate");
  ASSERT_TRUE(until([](const json& st) { return st["samples"].size() == 8u && st["playing"] == true; }))
      << state()["message"];
  const double playing = cpu_over(10.0);
  click("play");  // Pause
  ASSERT_TRUE(until([](const json& st) { return st["playing"] == false; }, 30.0));
  const double paused = cpu_over(10.0);

  // Export: the panel opens, the folder typed, BVH and PNG (on by default) written.
  click("export_header");
  ASSERT_TRUE(until([](const json& st) {
    return st["idle"] == true && visible(st, "export_button") && visible(st, "export_folder");
  }, 30.0))
      << "the Export panel did not open in sight";
  click("export_folder");
  xdo({"key", "--delay", "1", "ctrl+a"});
  xdo({"type", "--delay", "1", out.string()});
  ASSERT_TRUE(until([&](const json& st) { return st["export_dir"] == out.string() && visible(st, "export_button"); }, 30.0))
      << "the typed folder did not arrive: " << state()["export_dir"];
  click("export_button");
  ASSERT_TRUE(until([](const json& st) {
    return st["export_message"].get<std::string>().find("files written") != std::string::npos;
  })) << state()["export_message"];
  EXPECT_TRUE(fs::exists(out / "sample_00.bvh")) << state()["export_message"];
  ASSERT_TRUE(fs::exists(out / "sample_00_keyframes.png"));
  EXPECT_GT(render::read_png(out / "sample_00_keyframes.png").width, 100);
  std::ifstream bvh(out / "sample_00.bvh");
  std::string first;
  std::getline(bvh, first);
  EXPECT_EQ(first.rfind("HIERARCHY", 0), 0u);

  std::printf("[ measured ] launch -> first frame %.2f s; Enter -> first sample playing %.2f s (3 samples, 120 frames)\n",
              first_frame, enter_to_play);
  std::printf("[ measured ] CPU over 10 s (%% of one core): idle %.1f, playing 8 skeletons %.1f, paused %.1f\n", idle,
              playing, paused);
  RecordProperty("first_frame_s", std::to_string(first_frame));
  RecordProperty("enter_to_play_s", std::to_string(enter_to_play));
  RecordProperty("cpu_idle_pct", std::to_string(idle));
  RecordProperty("cpu_playing8_pct", std::to_string(playing));
  RecordProperty("cpu_paused_pct", std::to_string(paused));
}

TEST_F(ScriptedViewer, TimelineRowsGeneratePlaySegmentsAndExport) {
  state_file_ = tmp_.path / "state.json";
  // The viewer runs in the temporary folder, so the export folder typed is one character ("e").
  const fs::path out = tmp_.path / "e";
  const auto t0 = Clock::now();
  viewer_pid_ = spawn({T2M_BINARY, "view", "--size", "1280x720", "--threads", "2", "--state-file", state_file_.string()},
                      {"DISPLAY=" + display_, "OMP_WAIT_POLICY=PASSIVE"}, tmp_.path);
  ASSERT_TRUE(until([](const json& s) { return s["phase"] == "ready"; })) << state().dump();
  const double ready = seconds_since(t0);
  click("tab_timeline");
  ASSERT_TRUE(until([](const json& s) { return s["mode"] == "timeline" && s["rects"].contains("tl_text_0"); }, 30.0));
  json s = state();
  ASSERT_EQ(s["timeline"]["rows"].size(), 1u);
  EXPECT_FALSE(s["timeline"]["ok"].get<bool>()) << "an empty row must keep Generate off";
  EXPECT_EQ(s["timeline"]["rows"][0]["problem"], "row 1: the text is empty");

  const std::vector<std::string> texts = {"a man walks forward", "a man waves his right hand"};
  click("tl_text_0");
  xdo({"type", "--delay", "1", texts[0]});
  // Its histogram and the row's problem gone (the panel settled) before the next click.
  ASSERT_TRUE(until([&](const json& st) {
    const auto& r = st["timeline"]["rows"][0];
    return r["text"] == texts[0] && !r["histogram"].is_null() && r["problem"] == "" && st["idle"] == true;
  })) << state()["timeline"].dump();
  click("tl_add");
  ASSERT_TRUE(until([](const json& st) { return st["timeline"]["rows"].size() == 2u && st["rects"].contains("tl_text_1"); }, 30.0));
  click("tl_text_1");
  xdo({"type", "--delay", "1", texts[1]});
  // Each row's histogram follows its text (estimated on the worker).
  ASSERT_TRUE(until([&](const json& st) {
    const auto& r = st["timeline"]["rows"];
    return r[0]["text"] == texts[0] && r[1]["text"] == texts[1] && !r[0]["histogram"].is_null() &&
           !r[1]["histogram"].is_null() && st["rects"].contains("tl_histogram_1");
  })) << state()["timeline"].dump();
  // Reordered (row 1 down, then back up) and a third row added and removed.
  auto order = [](const json& st) {
    std::vector<std::string> t;
    for (const auto& r : st["timeline"]["rows"]) t.push_back(r["text"]);
    return t;
  };
  click("tl_down_0");
  ASSERT_TRUE(until([&](const json& st) { return order(st) == std::vector<std::string>{texts[1], texts[0]}; }, 30.0));
  click("tl_up_1");
  ASSERT_TRUE(until([&](const json& st) { return order(st) == texts && st["idle"] == true; }, 30.0));
  click("tl_add");
  ASSERT_TRUE(until([](const json& st) { return st["timeline"]["rows"].size() == 3u && st["rects"].contains("tl_remove_2"); }, 30.0));
  EXPECT_FALSE(state()["timeline"]["ok"].get<bool>()) << "the new empty row keeps Generate off";
  click("tl_remove_2");
  ASSERT_TRUE(until([&](const json& st) { return order(st) == texts && st["timeline"]["ok"] == true && st["idle"] == true; }, 30.0));
  // A bar clicked on each row gives it that length: 6 codes (1.2 s) and 8 codes (1.6 s).
  const int bars = state()["timeline"]["rows"][0]["histogram"];
  click("tl_histogram_0", (6 + 0.5f) / bars, 0.6f);
  click("tl_histogram_1", (8 + 0.5f) / bars, 0.6f);
  ASSERT_TRUE(until([](const json& st) {
    const auto& r = st["timeline"]["rows"];
    return r[0]["length"] == "seconds" && r[1]["length"] == "seconds" && st["timeline"]["ok"] == true;
  }, 30.0)) << state()["timeline"].dump();
  s = state();
  EXPECT_DOUBLE_EQ(s["timeline"]["rows"][0]["seconds"].get<double>(), 1.2);
  EXPECT_DOUBLE_EQ(s["timeline"]["rows"][1]["seconds"].get<double>(), 1.6);

  // Generate: 3 samples of the whole timeline play, each 24 + 32 frames.
  const double typed = seconds_since(t0);
  click("generate");
  ASSERT_TRUE(until([](const json& st) { return !st["timeline_result"].is_null() && st["playing"] == true; }))
      << state()["message"];
  const double generated = seconds_since(t0);
  s = state();
  ASSERT_EQ(s["timeline_result"]["samples"].size(), 3u);
  for (const auto& smp : s["timeline_result"]["samples"]) {
    EXPECT_EQ(smp["frames"], 56);
    EXPECT_EQ(smp["starts"], json::array({0, 24}));
  }
  EXPECT_EQ(s["timeline_result"]["texts"], json(texts));
  // The playing segment: the first, then the second (frame 24 is 1.2 s in).
  std::set<int> seen;
  ASSERT_TRUE(until([&](const json& st) {
    seen.insert(st["timeline_result"]["samples"][0]["playing_segment"].get<int>());
    return st["timeline_result"]["samples"][0]["playing_segment"] == 1;
  }, 30.0)) << state().dump();
  EXPECT_TRUE(seen.count(0)) << "segment 1 was never seen playing";
  EXPECT_TRUE(state()["rects"].contains("playing_segment"));
  EXPECT_GT(drawn_in(screenshot("timeline"), json::array({20, 40, 400, 260})), 1.0) << "the scene shows no figure";

  // Export, as the single-prompt test does.
  click("play");  // Pause
  click("export_header");
  ASSERT_TRUE(until([](const json& st) {
    return st["idle"] == true && visible(st, "export_button") && visible(st, "export_folder");
  }, 30.0)) << "the Export panel did not open in sight";
  click("export_folder");
  xdo({"key", "--delay", "1", "ctrl+a"});
  xdo({"type", "--delay", "1", "e"});
  ASSERT_TRUE(until([&](const json& st) { return st["export_dir"] == "e" && visible(st, "export_button"); }, 30.0));
  click("export_button");
  ASSERT_TRUE(until([](const json& st) {
    return st["export_message"].get<std::string>().find("files written") != std::string::npos;
  })) << state()["export_message"];
  for (const char* f : {"timeline_00_joints.npy", "timeline_00_features.npy", "timeline_00.bvh", "timeline_00.json",
                        "timeline.txt", "timeline_00_keyframes.png"})
    EXPECT_TRUE(fs::exists(out / f)) << f << ": " << state()["export_message"];
  std::ifstream jf(out / "timeline_00.json");
  const json meta = json::parse(jf);
  EXPECT_EQ(meta["frames"], 56);
  EXPECT_EQ(meta["boundaries"], json::array({24}));
  ASSERT_EQ(meta["segments"].size(), 2u);
  EXPECT_EQ(meta["segments"][1]["text"], texts[1]);
  EXPECT_EQ(meta["segments"][1]["start_frame"], 24);
  EXPECT_EQ(meta["segments"][1]["given_length"]["unit"], "s");
  EXPECT_EQ(read_npy(out / "timeline_00_joints.npy").shape, (std::vector<std::size_t>{56, 22, 3}));
  const double exported = seconds_since(t0);
  // The rows as a timeline file, for `t2m sample --timeline` (which gives the same motions bit for bit:
  // generation_worker_test ViewerTimelineIsTheCliTimelineBitForBit).
  std::ifstream tf(out / "timeline.txt");
  const std::string file((std::istreambuf_iterator<char>(tf)), {});
  EXPECT_EQ(file, texts[0] + "#1.2s\n" + texts[1] + "#1.6s\n");
  std::printf("[ measured ] timeline script (s from launch): ready %.2f, rows typed, reordered and given lengths %.2f, "
              "3 samples playing %.2f, exported and checked %.2f\n",
              ready, typed, generated, exported);
}
