#pragma once
// A one-line progress bar on stderr for long work; silent when stderr is not a terminal
// (CI logs), apart from the final line.

#include <chrono>
#include <string>

namespace scenebot::core {

class ProgressBar final {
 public:
  ProgressBar(std::string label, long total);
  ~ProgressBar();
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;
  /// Sets the amount done; redraws at most every 100 ms.
  void update(long done);
  /// Draws the final state and ends the line.
  void finish();

 private:
  void draw(bool final);
  std::string label_;
  long total_;
  long done_ = 0;
  bool tty_;
  bool finished_ = false;
  std::chrono::steady_clock::time_point start_, last_draw_;
};

}  // namespace scenebot::core
