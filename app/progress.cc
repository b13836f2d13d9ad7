#include "app/progress.h"

#include <unistd.h>

#include <cstdio>

namespace omnimerge::app {

bool Progress::StderrIsTerminal() { return ::isatty(STDERR_FILENO) == 1; }

Progress::Progress(std::string label, int64_t total)
    : label_(std::move(label)),
      total_(total),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_),
      enabled_(StderrIsTerminal()) {}

Progress::~Progress() { Finish(); }

void Progress::Update(int64_t done) {
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  if (elapsed < 1.0 || now - last_draw_ < std::chrono::milliseconds(100)) return;
  last_draw_ = now;
  drawn_ = true;
  if (total_ > 0) {
    const double f = std::min(1.0, static_cast<double>(done) / static_cast<double>(total_));
    const int width = 30, filled = static_cast<int>(f * width);
    const double eta = f > 0 ? elapsed * (1 - f) / f : 0;
    std::fprintf(stderr, "\r%s [%.*s%*s] %3.0f%% %lld/%lld  %.0fs left ", label_.c_str(), filled,
                 "##############################", width - filled, "", f * 100,
                 static_cast<long long>(done), static_cast<long long>(total_), eta);
  } else {
    std::fprintf(stderr, "\r%s %lld  %.0fs ", label_.c_str(), static_cast<long long>(done),
                 elapsed);
  }
  std::fflush(stderr);
}

void Progress::Finish() {
  if (drawn_) std::fputc('\n', stderr);
  drawn_ = false;
  enabled_ = false;
}

}  // namespace omnimerge::app
