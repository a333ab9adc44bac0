#pragma once
// When an input-driven loop steps: on a fixed grid of `period`, not `period` after the last step.
// Steps driven by a faster input stream (the policy steps on the bridge's 500 Hz joint states) land
// on the first input after each grid point; a late input delays one step but not the ones after it,
// so the mean rate stays the nominal one under scheduling jitter (measured: stepping `period` after
// the last step fell to 42 Hz of 50 on a loaded machine, and the standing policy drifted 17 cm).
// Behind by more than a whole period (a stall), the grid restarts at the late step: missed steps
// are never replayed in a burst.

#include <chrono>

namespace scenebot::core {

template <class Clock = std::chrono::steady_clock>
class RateGrid final {
 public:
  explicit RateGrid(typename Clock::duration period) noexcept : period_(period) {}

  /// Whether an input at `now` is due a step (the caller then steps and calls `stepped(now)`).
  bool due(typename Clock::time_point now) const noexcept { return !started_ || now >= next_; }
  /// Records a step at `now` and sets the next grid point.
  void stepped(typename Clock::time_point now) noexcept {
    next_ = started_ && now - next_ < period_ ? next_ + period_ : now + period_;
    started_ = true;
  }

 private:
  typename Clock::duration period_;
  typename Clock::time_point next_{};
  bool started_ = false;
};

}  // namespace scenebot::core
