#pragma once
// A fixed-size latency histogram for loops that run for days: log-spaced bins (8 per octave,
// from 1 us to about 16 s), so memory stays constant however many samples it takes and any
// percentile comes back within half a bin (about 4.5 %) of the true sample. Adding a sample
// allocates nothing and cannot throw.

#include <array>
#include <cmath>
#include <cstdint>

namespace scenebot::core {

class LatencyHistogram final {
 public:
  static constexpr int kBinsPerOctave = 8;
  static constexpr int kOctaves = 24;  ///< 1 us .. 2^24 us (16.8 s); longer samples land in the last bin
  static constexpr int kBins = kBinsPerOctave * kOctaves;

  void add(double us) noexcept {
    int bin = 0;
    if (us > 1.0) bin = static_cast<int>(std::floor(std::log2(us) * kBinsPerOctave));  // NaN: bin 0
    bin = bin < 0 ? 0 : bin >= kBins ? kBins - 1 : bin;
    ++counts_[static_cast<std::size_t>(bin)];
    ++count_;
    if (us > max_us_) max_us_ = us;
  }
  std::uint64_t count() const noexcept { return count_; }
  double max_us() const noexcept { return max_us_; }
  /// The p-quantile (0..1) as its bin's geometric centre; 0 when empty.
  double percentile(double p) const noexcept {
    if (count_ == 0) return 0;
    const auto rank = static_cast<std::uint64_t>(p * static_cast<double>(count_ - 1));  // as the sorted-vector rule
    std::uint64_t seen = 0;
    for (int bin = 0; bin < kBins; ++bin) {
      seen += counts_[static_cast<std::size_t>(bin)];
      if (seen > rank) return bin == 0 ? 1.0 : std::exp2((bin + 0.5) / kBinsPerOctave);
    }
    return max_us_;
  }
  void clear() noexcept { *this = LatencyHistogram{}; }

 private:
  std::array<std::uint64_t, kBins> counts_{};
  std::uint64_t count_ = 0;
  double max_us_ = 0;
};

}  // namespace scenebot::core
