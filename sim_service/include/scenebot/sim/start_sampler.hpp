#pragma once
// Adaptive start sampling (BeyondMimic): a clip is cut into bins; episodes start in bins where the
// policy fails more often. P(bin) = (1 - uniform) * smoothed failure share + uniform / bins, where a
// failure in a bin also counts, discounted, against the bins just before it (the cause of a fall
// usually precedes it). Deterministic for its seed.

#include <cstdint>
#include <random>
#include <string>
#include <vector>

namespace scenebot::sim {

struct StartSamplerOptions {
  int bins = 20;
  double uniform = 0.1;        ///< share of starts drawn uniformly (exploration floor)
  double decay = 0.9;          ///< exponential forgetting of old counts per update
  int lookback_bins = 3;       ///< a failure also weighs on this many earlier bins ...
  double lookback_gain = 0.5;  ///< ... each step back this much less
};

class StartSampler final {
 public:
  StartSampler(int frames, std::uint64_t seed, StartSamplerOptions options = {});

  /// A start frame, drawn from the bins' probabilities (uniform within the bin).
  int sample();
  /// Reports an episode that started at `start` and ended at `end`; `failed` when it fell or
  /// mismatched contacts (not a time-out).
  void report(int start, int end, bool failed);
  /// Folds the reports since the last update into the bin probabilities.
  void update();
  const std::vector<double>& probabilities() const { return prob_; }
  int bin_of(int frame) const;
  /// Counts, probabilities and the generator as text, for checkpoints that resume exactly.
  std::string state() const;
  /// Throws std::invalid_argument on text that state() did not write for this many bins.
  void set_state(const std::string& state);

 private:
  int frames_;
  StartSamplerOptions o_;
  std::mt19937_64 rng_;
  std::vector<double> failures_, episodes_, new_failures_, new_episodes_, prob_;
};

}  // namespace scenebot::sim
