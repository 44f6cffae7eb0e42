#include "render/input_queue.h"

#include <set>

namespace t2m::render {

std::vector<InputEvent> InputQueue::take_frame() {
  using Kind = InputEvent::Kind;
  std::vector<InputEvent> out;
  std::set<int> keys_changed, buttons_changed;
  bool text = false, moved = false, scrolled = false, modifier_changed = false;
  while (!pending_.empty()) {
    const InputEvent& e = pending_.front();
    bool defer = false;
    switch (e.kind) {
      case Kind::Key:
        // Same key twice (press + release), or a key after typed text: the text field must see the
        // characters before the key that acts on them (BackSpace, Enter), one frame apart.
        defer = keys_changed.count(e.code) > 0 || text || !buttons_changed.empty() ||
                ((e.modifier || modifier_changed) && !keys_changed.empty());
        break;
      case Kind::Char: defer = !keys_changed.empty() || !buttons_changed.empty() || moved || scrolled; break;
      case Kind::MouseButton:
        defer = buttons_changed.count(e.code) > 0 || scrolled || !keys_changed.empty() || text;
        break;
      case Kind::MouseMove:
      case Kind::MouseLeave:
        // A click is where the pointer was when it happened: no move after a button change this frame.
        defer = !buttons_changed.empty() || scrolled || !keys_changed.empty() || text;
        break;
      case Kind::Scroll: defer = !buttons_changed.empty() || !keys_changed.empty() || text; break;
      case Kind::Focus: break;
    }
    if (defer && !out.empty()) break;
    switch (e.kind) {
      case Kind::Key:
        keys_changed.insert(e.code);
        modifier_changed |= e.modifier;
        break;
      case Kind::Char: text = true; break;
      case Kind::MouseButton: buttons_changed.insert(e.code); break;
      case Kind::MouseMove:
      case Kind::MouseLeave: moved = true; break;
      case Kind::Scroll: scrolled = true; break;
      case Kind::Focus: break;
    }
    out.push_back(e);
    pending_.pop_front();
  }
  return out;
}

}  // namespace t2m::render
