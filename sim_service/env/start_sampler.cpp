#include "scenebot/sim/start_sampler.hpp"

#include <algorithm>
#include <numeric>
#include <sstream>
#include <stdexcept>

namespace scenebot::sim {

StartSampler::StartSampler(int frames, std::uint64_t seed, StartSamplerOptions options)
    : frames_(frames), o_(options), rng_(seed) {
  if (frames < 1) throw std::invalid_argument("StartSampler: the clip has no frames");
  if (o_.bins < 1 || o_.uniform < 0 || o_.uniform > 1) throw std::invalid_argument("StartSampler: bad options");
  o_.bins = std::min(o_.bins, frames);
  const auto n = static_cast<std::size_t>(o_.bins);
  failures_.assign(n, 0.0);
  episodes_.assign(n, 0.0);
  new_failures_.assign(n, 0.0);
  new_episodes_.assign(n, 0.0);
  prob_.assign(n, 1.0 / o_.bins);
}

int StartSampler::bin_of(int frame) const {
  return std::clamp(static_cast<int>(static_cast<long long>(frame) * o_.bins / frames_), 0, o_.bins - 1);
}

int StartSampler::sample() {
  std::discrete_distribution<int> pick(prob_.begin(), prob_.end());
  const int bin = pick(rng_);
  const int lo = bin * frames_ / o_.bins, hi = std::max(lo, (bin + 1) * frames_ / o_.bins - 1);
  std::uniform_int_distribution<int> within(lo, hi);
  return within(rng_);
}

void StartSampler::report(int start, int end, bool failed) {
  new_episodes_[static_cast<std::size_t>(bin_of(start))] += 1.0;
  if (!failed) return;
  const int b = bin_of(end);
  double w = 1.0;
  for (int k = 0; k <= o_.lookback_bins && b - k >= 0; ++k, w *= o_.lookback_gain) {
    new_failures_[static_cast<std::size_t>(b - k)] += w;
  }
}

void StartSampler::update() {
  for (std::size_t i = 0; i < prob_.size(); ++i) {
    failures_[i] = o_.decay * failures_[i] + new_failures_[i];
    episodes_[i] = o_.decay * episodes_[i] + new_episodes_[i];
    new_failures_[i] = new_episodes_[i] = 0.0;
  }
  const double total = std::accumulate(failures_.begin(), failures_.end(), 0.0);
  for (std::size_t i = 0; i < prob_.size(); ++i) {
    const double share = total > 0 ? failures_[i] / total : 1.0 / static_cast<double>(prob_.size());
    prob_[i] = (1.0 - o_.uniform) * share + o_.uniform / static_cast<double>(prob_.size());
  }
}

std::string StartSampler::state() const {
  std::ostringstream out;
  out.precision(17);
  for (const auto* v : {&failures_, &episodes_, &new_failures_, &new_episodes_, &prob_}) {
    for (double x : *v) out << x << ' ';
  }
  out << rng_;
  return out.str();
}

void StartSampler::set_state(const std::string& state) {
  std::istringstream in(state);
  for (auto* v : {&failures_, &episodes_, &new_failures_, &new_episodes_, &prob_}) {
    for (double& x : *v) in >> x;
  }
  in >> rng_;
  if (!in) throw std::invalid_argument("start sampler: a malformed state");
}

}  // namespace scenebot::sim
