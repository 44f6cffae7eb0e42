// render/input_queue: the trickle rule that hands queued window events to the UI a frame at a time so
// that none is lost. Every case below is an event sequence xdotool or a fast typist produces between
// two frames, and what each frame must see.
#include "render/input_queue.h"

#include <string>
#include <vector>

#include <gtest/gtest.h>

using t2m::render::InputEvent;
using t2m::render::InputQueue;
using Kind = InputEvent::Kind;

namespace {

constexpr int kA = 65, kB = 66, kEnter = 257, kBackspace = 259;

// The frames a queue hands out until it is empty, each as a compact string.
std::vector<std::string> frames_of(InputQueue& q) {
  std::vector<std::string> out;
  while (!q.empty()) {
    std::string f;
    for (const InputEvent& e : q.take_frame()) {
      if (!f.empty()) f += " ";
      switch (e.kind) {
        case Kind::Key: f += "k" + std::to_string(e.code) + (e.down ? "v" : "^"); break;
        case Kind::Char: f += std::string("'") + static_cast<char>(e.codepoint); break;
        case Kind::MouseButton: f += "b" + std::to_string(e.code) + (e.down ? "v" : "^"); break;
        case Kind::MouseMove: f += "m"; break;
        case Kind::MouseLeave: f += "leave"; break;
        case Kind::Scroll: f += "s"; break;
        case Kind::Focus: f += e.down ? "focus" : "blur"; break;
      }
    }
    EXPECT_FALSE(f.empty()) << "a frame took nothing from a non-empty queue";
    if (f.empty()) break;
    out.push_back(f);
  }
  return out;
}

}  // namespace

TEST(InputQueue, EmptyQueueGivesEmptyFrames) {
  InputQueue q;
  EXPECT_TRUE(q.take_frame().empty());
  EXPECT_TRUE(q.empty());
  q.push(InputEvent::key(kA, true));
  q.clear();
  EXPECT_TRUE(q.take_frame().empty());
}

TEST(InputQueue, TapWithinOneFrameIsSeenDownThenUp) {
  // xdotool key --delay 1 Return: press and release before the next frame.
  InputQueue q;
  q.push(InputEvent::key(kEnter, true));
  q.push(InputEvent::key(kEnter, false));
  EXPECT_EQ(frames_of(q), (std::vector<std::string>{"k257v", "k257^"}));
}

TEST(InputQueue, TrickleCases) {
  struct Case {
    const char* what;
    std::vector<InputEvent> events;
    std::vector<std::string> frames;
  };
  const std::vector<Case> cases = {
      {"different keys pressed together share a frame",
       {InputEvent::key(kA, true), InputEvent::key(kB, true)},
       {"k65v k66v"}},
      {"typed text: the key, then its character, then the release",
       {InputEvent::key(kA, true), InputEvent::character('a'), InputEvent::key(kA, false)},
       {"k65v", "'a", "k65^"}},
      {"characters without keys (an input method) arrive together",
       {InputEvent::character('a'), InputEvent::character('b'), InputEvent::character('c')},
       {"'a 'b 'c"}},
      {"BackSpace after text waits for the text to be inserted",
       {InputEvent::character('a'), InputEvent::key(kBackspace, true), InputEvent::key(kBackspace, false)},
       {"'a", "k259v", "k259^"}},
      {"a click: pointer moves, the press where it stopped, the release a frame later",
       {InputEvent::move(1, 1), InputEvent::move(5, 5), InputEvent::button(0, true), InputEvent::button(0, false)},
       {"m m b0v", "b0^"}},
      {"a move after a press waits (the press happened where the pointer was)",
       {InputEvent::button(0, true), InputEvent::move(9, 9), InputEvent::button(0, false)},
       {"b0v", "m b0^"}},
      {"a double click is two clicks on four frames",
       {InputEvent::button(0, true), InputEvent::button(0, false), InputEvent::button(0, true), InputEvent::button(0, false)},
       {"b0v", "b0^", "b0v", "b0^"}},
      {"keys and buttons do not share a frame",
       {InputEvent::key(kA, true), InputEvent::button(1, true)},
       {"k65v", "b1v"}},
      {"scroll waits for a button change",
       {InputEvent::button(0, true), InputEvent::scroll(0, 1), InputEvent::scroll(0, 1)},
       {"b0v", "s s"}},
      {"a chord: the modifier alone, then the key, then the releases one at a time",
       {InputEvent::key(341, true, 0, true), InputEvent::key(kA, true), InputEvent::key(341, false, 0, true),
        InputEvent::key(kA, false)},
       {"k341v", "k65v", "k341^", "k65^"}},
      {"Ctrl released in the frame A is pressed would read as a plain A: it waits",
       {InputEvent::key(kA, true), InputEvent::key(341, false, 0, true)},
       {"k65v", "k341^"}},
      {"two modifiers together are one chord boundary each",
       {InputEvent::key(341, true, 0, true), InputEvent::key(340, true, 0, true)},
       {"k341v", "k340v"}},
      {"focus changes never wait",
       {InputEvent::key(kA, true), InputEvent::focus(false), InputEvent::key(kA, false)},
       {"k65v blur", "k65^"}},
      {"leaving is a move",
       {InputEvent::button(0, false), InputEvent::leave()},
       {"b0^", "leave"}},
  };
  for (const Case& c : cases) {
    InputQueue q;
    for (const InputEvent& e : c.events) q.push(e);
    EXPECT_EQ(frames_of(q), c.frames) << c.what;
  }
}

TEST(InputQueue, FastTypingLosesNothingAndKeepsOrder) {
  // "ab", BackSpace, "c" typed within one frame: every event comes out, in order.
  InputQueue q;
  const std::string typed = "ab\bc";
  for (char ch : typed) {
    const int key = ch == '\b' ? kBackspace : ch - 'a' + kA;
    q.push(InputEvent::key(key, true));
    if (ch != '\b') q.push(InputEvent::character(static_cast<unsigned>(ch)));
    q.push(InputEvent::key(key, false));
  }
  const std::size_t total = q.size();
  std::vector<InputEvent> all;
  int frames = 0;
  while (!q.empty()) {
    for (const InputEvent& e : q.take_frame()) all.push_back(e);
    ++frames;
  }
  ASSERT_EQ(all.size(), total);
  std::string chars;
  for (const InputEvent& e : all)
    if (e.kind == Kind::Char) chars += static_cast<char>(e.codepoint);
    else if (e.kind == Kind::Key && e.code == kBackspace && e.down) chars += '\b';
  EXPECT_EQ(chars, typed);
  EXPECT_LE(frames, static_cast<int>(total));
}
