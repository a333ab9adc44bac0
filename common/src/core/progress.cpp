#include "scenebot/core/progress.hpp"

#include <unistd.h>

#include <algorithm>
#include <cstdio>

namespace scenebot::core {

ProgressBar::ProgressBar(std::string label, long total)
    : label_(std::move(label)), total_(std::max(1L, total)), tty_(isatty(STDERR_FILENO) == 1),
      start_(std::chrono::steady_clock::now()), last_draw_(start_) {}

ProgressBar::~ProgressBar() {
  if (!finished_) finish();
}

void ProgressBar::update(long done) {
  done_ = std::min(done, total_);
  const auto now = std::chrono::steady_clock::now();
  if (tty_ && now - last_draw_ > std::chrono::milliseconds(100)) {
    last_draw_ = now;
    draw(false);
  }
}

void ProgressBar::finish() {
  finished_ = true;
  draw(true);
}

void ProgressBar::draw(bool final) {
  const double frac = static_cast<double>(done_) / static_cast<double>(total_);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  constexpr int kWidth = 30;
  const int filled = static_cast<int>(frac * kWidth);
  std::string bar(static_cast<std::size_t>(filled), '#');
  bar.resize(kWidth, '.');
  if (!tty_ && !final) return;
  std::fprintf(stderr, "%s%s [%s] %3d%% %ld/%ld %.1fs%s", tty_ ? "\r" : "", label_.c_str(), bar.c_str(),
               static_cast<int>(frac * 100), done_, total_, secs, final ? "\n" : "");
  std::fflush(stderr);
}

}  // namespace scenebot::core
