// A progress display for long commands: a single self-rewriting line on
// stderr, only when stderr is a terminal and only once the work has run for
// more than a second (so quick runs and CI logs stay clean).
#pragma once

#include <chrono>
#include <cstdint>
#include <string>

namespace omnimerge::app {

class Progress {
 public:
  // total <= 0 means unknown (shows a count instead of a bar).
  Progress(std::string label, int64_t total);
  ~Progress();  // ends the line if anything was drawn
  void Update(int64_t done);
  void Finish();

  static bool StderrIsTerminal();

 private:
  std::string label_;
  int64_t total_;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_draw_;
  bool enabled_;
  bool drawn_ = false;
};

}  // namespace omnimerge::app
