// A one-line progress bar on stderr: "[#####-----] 120/2775 clips  41.3 clips/s  1:04 left  <status>".
// Redrawn in place on a terminal; elsewhere (logs, CI) one line per 10% so logs stay short.
// Used by every long job: folder conversion, dataset building, training.
#pragma once

#include <chrono>
#include <cstdio>
#include <string>

namespace t2m {

class ProgressBar {
 public:
  ProgressBar(int total, std::string unit, std::FILE* out = stderr);
  // Draws the bar for `done` items with an optional status (e.g. "loss 0.153"). Not thread-safe:
  // call from one thread or under a lock.
  void update(int done, const std::string& status = "");
  void finish(const std::string& status = "");  // final redraw and newline

 private:
  int total_;
  std::string unit_;
  std::FILE* out_;
  bool tty_;
  int last_decile_ = -1;
  bool finished_ = false;
  std::chrono::steady_clock::time_point start_;
  void draw(int done, const std::string& status, bool newline);
};

// "1:04", "12:05:09"
std::string format_duration(double seconds);

}  // namespace t2m
