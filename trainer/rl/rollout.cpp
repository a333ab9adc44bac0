#include "scenebot/rl/rollout.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "scenebot/robot/g1.hpp"

namespace scenebot::rl {
namespace {

std::uint64_t mix(std::uint64_t a, std::uint64_t b) {  // splitmix64 of a combined seed
  std::uint64_t z = a * 0x9E3779B97F4A7C15ull + b + 0x632BE59BD9B4E019ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

template <class T>
std::string text_of(const T& rng) {
  std::ostringstream out;
  out << rng;
  return out.str();
}

}  // namespace

// --- motion library ------------------------------------------------------------------------------

MotionLibrary::MotionLibrary(std::vector<Clip> clips, std::uint64_t seed)
    : clips_(std::move(clips)), rng_(mix(seed, 0x11b)) {
  for (std::size_t i = 0; i < clips_.size(); ++i) samplers_.emplace_back(clips_[i].motion.num_frames(), mix(seed, i));
  fail_ema_.assign(clips_.size(), 0.5);
  episodes_.assign(clips_.size(), 0.0);
  failures_.assign(clips_.size(), 0.0);
}

std::pair<int, int> MotionLibrary::sample() {
  // a clip by weight x (floor + recent failure rate): hard clips get more episodes, none starve
  std::vector<double> p(clips_.size());
  for (std::size_t i = 0; i < p.size(); ++i) p[i] = clips_[i].weight * (0.2 + fail_ema_[i]);
  const int clip = std::discrete_distribution<int>(p.begin(), p.end())(rng_);
  return {clip, samplers_[static_cast<std::size_t>(clip)].sample()};
}

void MotionLibrary::report(int clip, int start, int end, bool failed) {
  const auto c = static_cast<std::size_t>(clip);
  samplers_[c].report(start, end, failed);
  episodes_[c] += 1;
  failures_[c] += failed;
}

void MotionLibrary::update() {
  for (std::size_t i = 0; i < clips_.size(); ++i) {
    samplers_[i].update();
    if (episodes_[i] > 0) fail_ema_[i] = 0.9 * fail_ema_[i] + 0.1 * failures_[i] / episodes_[i];
    episodes_[i] = failures_[i] = 0;
  }
}

std::string MotionLibrary::state() const {
  std::ostringstream out;
  out.precision(17);
  out << "clips";
  for (const Clip& c : clips_) out << ' ' << c.name;
  out << '\n' << text_of(rng_) << '\n';
  for (std::size_t i = 0; i < clips_.size(); ++i) {
    out << fail_ema_[i] << ' ' << episodes_[i] << ' ' << failures_[i] << '\n' << samplers_[i].state() << '\n';
  }
  return out.str();
}

int MotionLibrary::set_state(const std::string& state) {
  std::istringstream in(state);
  std::string line;
  std::getline(in, line);
  if (line.rfind("clips", 0) == 0) {  // the saved clips' names (older states: none, taken as the first ones)
    std::istringstream names(line.substr(5));
    std::size_t i = 0;
    for (std::string name; names >> name; ++i) {
      if (i >= clips_.size() || clips_[i].name != name) {
        throw std::invalid_argument("motion library state: clip " + std::to_string(i + 1) + " was '" + name +
                                    "', the config has " +
                                    (i < clips_.size() ? "'" + clips_[i].name + "'" : "no clip there") +
                                    " (clips may only be added at the end of 'motions')");
      }
    }
    std::getline(in, line);
  }
  std::istringstream(line) >> rng_;
  std::size_t restored = 0;
  for (; restored < clips_.size(); ++restored) {
    std::string stats, sampler;
    if (!std::getline(in, stats)) break;  // clips added since: their fresh state stays
    if (!std::getline(in, sampler))
      throw std::invalid_argument("motion library state: cut off at clip " + std::to_string(restored + 1));
    std::istringstream(stats) >> fail_ema_[restored] >> episodes_[restored] >> failures_[restored];
    samplers_[restored].set_state(sampler);
  }
  if (std::getline(in, line) && !line.empty())
    throw std::invalid_argument("motion library state: more clips than the config has");
  return static_cast<int>(restored);
}

// --- rollout engine --------------------------------------------------------------------------------

struct RolloutEngine::Slot {
  std::vector<std::unique_ptr<sim::TrackingEnv>> envs;  // one per clip, built on first use
  int index = 0, clip = 0, start = 0, steps = 0;
  std::mt19937_64 noise;
  // one step's outputs, written by the slot's thread
  sim::StepResult result;
  std::array<double, sim::kNumRewardTerms> terms{};
  sim::TrackingEnv& env() { return *envs[static_cast<std::size_t>(clip)]; }
};

RolloutEngine::RolloutEngine(const TrainConfig& config, MotionLibrary& library, int envs, int threads,
                             std::uint64_t seed)
    : config_(config), library_(library), seed_(seed), pool_(threads) {
  if (envs < 1) throw std::invalid_argument("rollout: at least one environment");
  references_.resize(static_cast<std::size_t>(library.size()));
  for (int i = 0; i < envs; ++i) {
    auto slot = std::make_unique<Slot>();
    slot->index = i;
    slot->envs.resize(static_cast<std::size_t>(library.size()));
    slot->noise.seed(mix(seed, 1000 + static_cast<std::uint64_t>(i)));
    slots_.push_back(std::move(slot));
  }
  restart_all();
}

RolloutEngine::~RolloutEngine() = default;

int RolloutEngine::obs_dim() const {
  return static_cast<int>(control::Layout(config_.env.ablation, config_.env.layout_version).dim());
}
int RolloutEngine::num_envs() const { return static_cast<int>(slots_.size()); }

sim::TrackingEnv& RolloutEngine::env_for(Slot& slot, int clip) {
  auto& env = slot.envs[static_cast<std::size_t>(clip)];
  if (!env) {
    const Clip& c = library_.clip(clip);
    sim::EnvOptions o = config_.env.options();
    o.randomization.seed =
        mix(seed_, 7919 * static_cast<std::uint64_t>(clip) + 104729 * static_cast<std::uint64_t>(slot.index) + 1);
    o.root_assist = root_assist_;
    auto& reference = references_[static_cast<std::size_t>(clip)];
    env = reference ? std::make_unique<sim::TrackingEnv>(c.scene, reference, o)
                    : std::make_unique<sim::TrackingEnv>(c.scene, c.motion, c.labels, o);
    reference = env->reference();
  }
  return *env;
}

void RolloutEngine::start(int i) {
  Slot& slot = *slots_[static_cast<std::size_t>(i)];
  const auto [clip, frame] = library_.sample();
  slot.clip = clip;
  slot.start = frame;
  slot.steps = 0;
  env_for(slot, clip).reset(frame);
}

void RolloutEngine::restart_all() {
  for (int i = 0; i < num_envs(); ++i) start(i);
}

void RolloutEngine::set_teachers(std::vector<const control::Policy*> teachers) {
  if (!teachers.empty() && teachers.size() != library_.clips().size()) {
    throw std::invalid_argument("rollout: " + std::to_string(teachers.size()) + " teachers for " +
                                std::to_string(library_.clips().size()) + " clips");
  }
  // a teacher reads the student's observation, or, trained without the ablation the student has,
  // the environment's unablated one (the labels an ablated student does not see)
  const control::Ablation& ea = config_.env.ablation;
  const auto unablated_dim = static_cast<int>(control::Layout(control::Ablation{}, config_.env.layout_version).dim());
  teacher_unablated_.assign(teachers.size(), false);
  for (std::size_t c = 0; c < teachers.size(); ++c) {
    const control::Policy* t = teachers[c];
    const std::string clip = "clip '" + library_.clip(static_cast<int>(c)).name + "'";
    if (t && t->ablation() != ea && t->ablation() != control::Ablation{}) {
      throw std::invalid_argument(clip +
                                  ": its teacher has ablation switches of its own (local, no_labels, "
                                  "no_foot_labels) other than the student's");
    }
    teacher_unablated_[c] = t && t->ablation() != ea;
    const int want = teacher_unablated_[c] ? unablated_dim : obs_dim();
    if (!t || t->obs_dim() != want || t->act_dim() != static_cast<int>(robot::g1::kNumJoints)) {
      throw std::invalid_argument(clip + ": its teacher takes " +
                                  (t ? std::to_string(t->obs_dim()) : std::string("no")) +
                                  " inputs, the environments give " + std::to_string(want) +
                                  " (the same env.layout_version as the teacher's run)");
    }
  }
  teachers_ = std::move(teachers);
}

Batch RolloutEngine::collect(const control::Policy& policy, std::uint32_t policy_version, int steps) {
  const int n = num_envs(), od = obs_dim(), pd = priv_dim(), ad = static_cast<int>(robot::g1::kNumJoints);
  if (policy.obs_dim() != od || policy.act_dim() != ad) {
    throw std::invalid_argument("rollout: the policy takes " + std::to_string(policy.obs_dim()) +
                                " inputs, the environments give " + std::to_string(od));
  }
  if (policy.ablation() != config_.env.ablation) {
    throw std::invalid_argument(
        "rollout: the policy's ablation switches (local, no_labels, no_foot_labels) differ from the "
        "environments' (give the worker the learner's --ablation)");
  }
  Batch b;
  b.num_envs = n;
  b.num_steps = steps;
  b.obs_dim = od;
  b.priv_dim = pd;
  b.act_dim = ad;
  b.policy_version = policy_version;
  const std::size_t total = b.samples();
  b.obs.resize(total * static_cast<std::size_t>(od));
  b.priv.resize(total * static_cast<std::size_t>(pd));
  b.actions.resize(total * static_cast<std::size_t>(ad));
  b.log_probs.resize(total);
  b.rewards.resize(total);
  b.dones.resize(total);
  if (!teachers_.empty()) b.teacher_actions.resize(total * static_cast<std::size_t>(ad));
  const std::vector<float>& log_std = policy.log_std();
  for (auto& slot : slots_) {
    for (auto& env : slot->envs) {
      if (env) env->set_root_assist(root_assist_);
    }
  }
  for (int s = 0; s < steps; ++s) {
    pool_.parallel_for(n, [&](int i) {
      Slot& slot = *slots_[static_cast<std::size_t>(i)];
      sim::TrackingEnv& env = slot.env();
      const std::size_t k = static_cast<std::size_t>(s) * static_cast<std::size_t>(n) + static_cast<std::size_t>(i);
      const std::span<const float> obs = env.observation();
      std::copy(obs.begin(), obs.end(), b.obs.begin() + static_cast<std::ptrdiff_t>(k * static_cast<std::size_t>(od)));
      const std::span<const float> priv = env.privileged();
      std::copy(priv.begin(), priv.end(),
                b.priv.begin() + static_cast<std::ptrdiff_t>(k * static_cast<std::size_t>(pd)));
      float mean[robot::g1::kNumJoints];
      policy.act(obs, mean);
      if (!teachers_.empty()) {  // what the clip's expert would do here (DAgger's label)
        const auto c = static_cast<std::size_t>(slot.clip);
        teachers_[c]->act(teacher_unablated_[c] ? env.unablated_observation() : obs,
                          std::span<float>(b.teacher_actions.data() + k * static_cast<std::size_t>(ad),
                                           static_cast<std::size_t>(ad)));
      }
      const std::span<float> action(b.actions.data() + k * static_cast<std::size_t>(ad), static_cast<std::size_t>(ad));
      std::normal_distribution<float> normal;  // fresh each step: its state is the generator's alone
      for (int j = 0; j < ad; ++j)
        action[static_cast<std::size_t>(j)] =
            mean[j] + std::exp(log_std[static_cast<std::size_t>(j)]) * normal(slot.noise);
      b.log_probs[k] = control::gaussian_log_prob(action, mean, log_std);
      slot.result = env.step(action);
      b.rewards[k] = static_cast<float>(slot.result.reward);
      const sim::Termination t = slot.result.termination;
      b.dones[k] = t == sim::Termination::kNone ? 0 : t == sim::Termination::kTimeOut ? 2 : 1;
      for (std::size_t term = 0; term < slot.terms.size(); ++term) slot.terms[term] += slot.result.terms[term];
      ++slot.steps;
    });
    // episode ends, in environment order (the library's sampler is shared)
    for (int i = 0; i < n; ++i) {
      Slot& slot = *slots_[static_cast<std::size_t>(i)];
      const std::uint8_t done =
          b.dones[static_cast<std::size_t>(s) * static_cast<std::size_t>(n) + static_cast<std::size_t>(i)];
      if (!done) continue;
      library_.report(slot.clip, slot.start, slot.env().frame(), done == 1);
      ++b.episodes;
      b.clip_ends += done == 2;
      b.episode_length_sum += slot.steps;
      start(i);
    }
  }
  for (auto& slot : slots_) {
    for (std::size_t term = 0; term < slot->terms.size(); ++term) b.term_sums[term] += slot->terms[term];
    slot->terms = {};
  }
  b.last_obs.reserve(static_cast<std::size_t>(n * od));
  b.last_priv.reserve(static_cast<std::size_t>(n * pd));
  for (auto& slot : slots_) {
    const auto obs = slot->env().observation();
    const auto priv = slot->env().privileged();
    b.last_obs.insert(b.last_obs.end(), obs.begin(), obs.end());
    b.last_priv.insert(b.last_priv.end(), priv.begin(), priv.end());
  }
  return b;
}

std::string RolloutEngine::state() const {
  std::ostringstream out;
  for (const auto& slot : slots_) {
    out << text_of(slot->noise) << '\n';
    for (std::size_t c = 0; c < slot->envs.size(); ++c) {
      if (slot->envs[c]) out << c << ' ' << slot->envs[c]->rng_state() << '\n';
    }
    out << "end\n";
  }
  return out.str();
}

void RolloutEngine::set_state(const std::string& state) {
  std::istringstream in(state);
  std::string line;
  for (auto& slot : slots_) {
    if (!std::getline(in, line)) throw std::invalid_argument("rollout state: too few environments");
    std::istringstream(line) >> slot->noise;
    std::vector<bool> listed(slot->envs.size(), false);
    while (std::getline(in, line) && line != "end") {
      std::istringstream row(line);
      std::size_t clip = 0;
      row >> clip;
      if (!row || clip >= slot->envs.size()) throw std::invalid_argument("rollout state: a bad clip index");
      std::string rest;
      std::getline(row, rest);
      env_for(*slot, static_cast<int>(clip)).set_rng_state(rest);
      listed[clip] = true;
    }
    // environments the saved run had not built yet are built afresh when first needed, as there
    for (std::size_t c = 0; c < listed.size(); ++c) {
      if (!listed[c]) slot->envs[c].reset();
    }
  }
  restart_all();
}

}  // namespace scenebot::rl
