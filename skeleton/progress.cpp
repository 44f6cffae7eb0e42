#include "skeleton/progress.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>

namespace t2m {

std::string format_duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  const long s = std::lround(seconds);
  char buf[32];
  if (s >= 3600)
    std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", s / 3600, (s / 60) % 60, s % 60);
  else
    std::snprintf(buf, sizeof buf, "%ld:%02ld", s / 60, s % 60);
  return buf;
}

ProgressBar::ProgressBar(int total, std::string unit, std::FILE* out)
    : total_(std::max(total, 0)), unit_(std::move(unit)), out_(out), tty_(::isatty(::fileno(out)) != 0),
      start_(std::chrono::steady_clock::now()) {}

void ProgressBar::draw(int done, const std::string& status, bool newline) {
  constexpr int kWidth = 30;
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double rate = elapsed > 0 ? done / elapsed : 0.0;
  const double left = rate > 0 ? (total_ - done) / rate : NAN;
  const int filled = total_ > 0 ? static_cast<int>(static_cast<long long>(kWidth) * done / total_) : kWidth;
  std::string bar(filled, '#');
  bar.resize(kWidth, '-');
  const bool end = done >= total_;
  // "\033[K" clears what a longer previous line left behind.
  std::fprintf(out_, "%s[%s] %d/%d %s  %.1f %s/s  %s %s%s%s%s%s", tty_ ? "\r" : "", bar.c_str(), done, total_,
               unit_.c_str(), rate, unit_.c_str(), format_duration(end ? elapsed : left).c_str(),
               end ? "total" : "left", status.empty() ? "" : "  ", status.c_str(), tty_ ? "\033[K" : "",
               newline ? "\n" : "");
  std::fflush(out_);
}

void ProgressBar::update(int done, const std::string& status) {
  if (finished_) return;
  if (tty_) {
    draw(done, status, false);
    return;
  }
  const int decile = total_ > 0 ? 10 * done / total_ : 10;
  if (decile != last_decile_) {
    last_decile_ = decile;
    draw(done, status, true);
  }
}

void ProgressBar::finish(const std::string& status) {
  if (finished_) return;
  if (tty_ || last_decile_ != 10) draw(total_, status, true);
  finished_ = true;
}

}  // namespace t2m
