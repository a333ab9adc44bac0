#include "scenebot/rl/trainer.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <filesystem>
#include <fstream>
#include <map>
#include <numeric>
#include <set>
#include <sstream>
#include <thread>

#include <unistd.h>

#include "ppo.hpp"
#include "scenebot/control/observation.hpp"
#include "scenebot/core/image.hpp"
#include "scenebot/core/progress.hpp"
#include "scenebot/rl/play.hpp"
#include "scenebot/rl/rollout.hpp"
#include "scenebot/rl/wire.hpp"
#include "scenebot/transport/topics.hpp"
#include "scenebot/transport/transport.hpp"

namespace scenebot::rl {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
constexpr std::int64_t kCheckpointFormat = 1;

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

torch::Tensor doubles(const std::vector<double>& v) {
  return torch::from_blob(const_cast<double*>(v.data()), {static_cast<std::int64_t>(v.size())}, torch::kFloat64)
      .clone();
}
std::vector<double> doubles(const torch::Tensor& t) {
  const torch::Tensor c = t.contiguous();
  return {c.data_ptr<double>(), c.data_ptr<double>() + c.numel()};
}

/// The observation layout of a checkpoint's network, told by its input count (each version and
/// ablation has its own).
control::Layout checkpoint_layout(std::int64_t dim) {
  for (int version = control::Layout::kVersion; version >= control::Layout::kOldestVersion; --version) {
    for (const bool local : {false, true}) {
      const control::Layout layout({.local = local}, version);
      if (static_cast<std::int64_t>(layout.dim()) == dim) return layout;
    }
  }
  throw std::runtime_error("its network takes " + std::to_string(dim) + " inputs, which is no observation layout");
}

std::string hidden_text(const std::vector<int>& hidden) {
  std::string s;
  for (std::size_t i = 0; i < hidden.size(); ++i) s += (i ? "," : "") + std::to_string(hidden[i]);
  return s;
}

/// Batches from several sources side by side: [steps, envs of the first, envs of the second, ...].
Batch merge(std::vector<Batch>& parts) {
  if (parts.size() == 1) return std::move(parts.front());
  Batch out = parts.front();
  const int steps = out.num_steps;
  out.num_envs = 0;
  for (const Batch& p : parts) {
    if (p.num_steps != steps || p.obs_dim != out.obs_dim || p.priv_dim != out.priv_dim || p.act_dim != out.act_dim) {
      throw std::runtime_error("rollout batches of different shapes (workers started with different configs?)");
    }
    out.num_envs += p.num_envs;
  }
  const auto copy_rows = [&](auto member, int width) {
    using V = std::decay_t<decltype(out.*member)>;
    V merged;
    merged.reserve(static_cast<std::size_t>(steps) * static_cast<std::size_t>(out.num_envs) *
                   static_cast<std::size_t>(width));
    for (int s = 0; s < steps; ++s) {
      for (const Batch& p : parts) {
        const auto& v = p.*member;
        const std::size_t row = static_cast<std::size_t>(p.num_envs) * static_cast<std::size_t>(width);
        merged.insert(merged.end(), v.begin() + static_cast<std::ptrdiff_t>(s * row),
                      v.begin() + static_cast<std::ptrdiff_t>((s + 1) * row));
      }
    }
    out.*member = std::move(merged);
  };
  copy_rows(&Batch::obs, out.obs_dim);
  copy_rows(&Batch::priv, out.priv_dim);
  copy_rows(&Batch::actions, out.act_dim);
  copy_rows(&Batch::log_probs, 1);
  copy_rows(&Batch::rewards, 1);
  copy_rows(&Batch::dones, 1);
  out.last_obs.clear();
  out.last_priv.clear();
  out.term_sums = {};
  out.episodes = out.clip_ends = 0;
  out.episode_length_sum = 0;
  for (const Batch& p : parts) {
    out.last_obs.insert(out.last_obs.end(), p.last_obs.begin(), p.last_obs.end());
    out.last_priv.insert(out.last_priv.end(), p.last_priv.begin(), p.last_priv.end());
    for (std::size_t t = 0; t < out.term_sums.size(); ++t) out.term_sums[t] += p.term_sums[t];
    out.episodes += p.episodes;
    out.clip_ends += p.clip_ends;
    out.episode_length_sum += p.episode_length_sum;
  }
  return out;
}

/// Rollouts by scenebot-worker processes over DDS.
class RemoteRollouts final {
 public:
  explicit RemoteRollouts(const TrainConfig& c)
      : config_(c),
        participant_(transport::Participant::create(c.transport)),
        weights_(*participant_, topics::kRolloutWeights, transport::Qos::latched()),
        requests_(*participant_, topics::kRolloutRequest, transport::Qos::latched()),
        batches_(*participant_, topics::kRolloutBatch, transport::Qos::batch()),
        expected_(c.workers) {}

  std::vector<Batch> collect(const control::Policy& policy, std::uint32_t version, std::uint64_t iteration,
                             double root_assist, int& stale) {
    weights_.publish(weights_message(policy, version));
    msg::RolloutRequest request;
    request.iteration = iteration;
    request.root_assist = static_cast<float>(root_assist);
    request.policy_version = version;
    request.steps_per_env = static_cast<std::uint32_t>(config_.steps_per_env);
    requests_.publish(request);
    std::vector<Batch> out;
    std::set<std::string> answered;
    auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                       std::chrono::duration<double>(config_.worker_timeout_s));
    while (true) {
      for (const msg::TrajectoryBatch& m : batches_.take_all()) {
        if (m.iteration != iteration || m.policy_version != version) {
          ++stale;  // rolled out with older weights: dropped
          continue;
        }
        try {
          out.push_back(from_message(m));
          answered.insert(m.worker);
        } catch (const std::exception& e) {
          spdlog::warn("{}: dropped", e.what());
        }
      }
      if (static_cast<int>(out.size()) >= expected_) break;
      if (Clock::now() > deadline) {
        if (!out.empty()) break;  // a worker was lost: go on with the others
        if (++request.attempt > 20)
          throw std::runtime_error(
              "no rollout worker answered in 20 timeouts (is scenebot-worker running on this domain?)");
        spdlog::warn("iteration {}: no rollout batch in {:.0f} s, asking again", iteration, config_.worker_timeout_s);
        requests_.publish(request);
        deadline = Clock::now() +
                   std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(config_.worker_timeout_s));
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    // the workers that answered are the ones to wait for next time (a dead one stops counting,
    // a new one counts from its first answer)
    expected_ = std::max<int>(1, static_cast<int>(answered.size()));
    return out;
  }

 private:
  const TrainConfig& config_;
  std::unique_ptr<transport::Participant> participant_;
  transport::Publisher<msg::PolicyWeights> weights_;
  transport::Publisher<msg::RolloutRequest> requests_;
  transport::Subscriber<msg::TrajectoryBatch> batches_;
  int expected_;
};

struct Learner {
  const TrainConfig& config;
  MotionLibrary library;
  std::vector<Clip> validation;  ///< held-out clips that judge the run (config `validation`); may be empty
  int obs_dim, priv_dim, act_dim;
  Ppo ppo;
  RunningNormalizer obs_norm, priv_norm;
  std::unique_ptr<RolloutEngine> engine;
  std::map<std::string, control::Policy> teachers;      ///< by file (distillation): one load per expert
  std::vector<const control::Policy*> teacher_of_clip;  ///< by library clip; empty without distillation

  explicit Learner(const TrainConfig& c)
      : config(c),
        library(load_clips(c, (fs::path(c.output) / "scenes").string()), c.seed),
        validation(load_clips(c, c.validation, "validation", (fs::path(c.output) / "scenes").string())),
        obs_dim(static_cast<int>(control::Layout(c.env.ablation, c.env.layout_version).dim())),
        priv_dim(RolloutEngine::priv_dim()),
        act_dim(static_cast<int>(robot::g1::kNumJoints)),
        ppo(c.ppo, obs_dim, priv_dim, act_dim, c.seed),
        obs_norm(static_cast<std::size_t>(obs_dim)),
        priv_norm(static_cast<std::size_t>(priv_dim)) {
    if (c.workers == 0) engine = std::make_unique<RolloutEngine>(c, library, c.envs, c.threads, c.seed);
    if (c.distill_iterations > 0) load_teachers();
  }

  /// Every clip's expert, checked against what the student is trained on.
  void load_teachers() {
    for (int i = 0; i < library.size(); ++i) {
      const Clip& clip = library.clip(i);
      auto it = teachers.find(clip.teacher);
      if (it == teachers.end()) {
        control::Policy t = control::Policy::load(clip.teacher);
        if (t.action_rule() != config.env.action_rule || t.layout().version() != config.env.layout_version) {
          throw std::invalid_argument(clip.teacher + " (teacher of clip '" + clip.name +
                                      "'): trained with another action rule or layout version than env's");
        }
        it = teachers.emplace(clip.teacher, std::move(t)).first;
        spdlog::info("teacher {} (iteration {}) for clip '{}'", clip.teacher,
                     it->second.metadata().count("iteration") ? it->second.metadata().at("iteration") : "?", clip.name);
      }
      teacher_of_clip.push_back(&it->second);
    }
    engine->set_teachers(teacher_of_clip);  // checks every clip's expert against the environments now
  }

  control::Policy policy(int iteration) const {
    control::Policy p =
        ppo.export_policy(obs_norm, config.env.ablation, config.env.action_rule, config.env.layout_version);
    p.metadata()["iteration"] = std::to_string(iteration);
    p.metadata()["policy_version"] = std::to_string(iteration + 1);
    std::string clips;
    for (int i = 0; i < library.size(); ++i) clips += (i ? "," : "") + library.clip(i).name;
    p.metadata()["clips"] = clips;
    p.metadata()["config"] = config.source;
    return p;
  }

  void save(const std::string& path, int iteration) const {
    torch::serialize::OutputArchive a;
    ppo.save(a);
    a.write("format", c10::IValue(kCheckpointFormat));
    a.write("iteration", c10::IValue(static_cast<std::int64_t>(iteration)));
    a.write("obs_dim", c10::IValue(static_cast<std::int64_t>(obs_dim)));
    a.write("hidden", c10::IValue(hidden_text(config.ppo.hidden)));
    a.write("obs_norm", doubles(obs_norm.state()));
    a.write("priv_norm", doubles(priv_norm.state()));
    a.write("library", c10::IValue(library.state()));
    a.write("engine", c10::IValue(engine ? engine->state() : std::string()));
    const std::string tmp = path + ".tmp";
    a.save_to(tmp);
    fs::rename(tmp, path);  // atomic: a reader sees the old checkpoint or the new one
  }

  /// Starts from another run's checkpoint (`init_from`): its networks, optimizer state and
  /// normalizers (carry_over); the iteration afresh.
  void init_from(const std::string& path) {
    torch::serialize::InputArchive a;
    try {
      a.load_from(path);
      c10::IValue format, dim;
      a.read("format", format);
      if (format.toInt() != kCheckpointFormat)
        throw std::runtime_error("checkpoint format " + std::to_string(format.toInt()));
      a.read("obs_dim", dim);
      carry_over(a, dim.toInt());
    } catch (const c10::Error& e) {
      throw std::runtime_error(config.source + ": field 'init_from': " + path + ": not a usable SceneBot checkpoint (" +
                               std::string(e.what_without_backtrace()) + ")");
    } catch (const std::exception& e) {
      throw std::runtime_error(config.source + ": field 'init_from': " + path + ": not a usable SceneBot checkpoint (" +
                               std::string(e.what()) + ")");
    }
  }

  /// The actor and observation normalizer of a policy file (`init_actor_from`), over the networks
  /// init_from gave: the normalizer keeps its sample count and takes the policy's means and spreads.
  void init_actor_from(const std::string& path) {
    const control::Policy p = control::Policy::load(path);
    const control::Layout run(config.env.ablation, config.env.layout_version);
    const auto fail = [&](const std::string& why) {
      return std::runtime_error(config.source + ": field 'init_actor_from': " + path + ": " + why);
    };
    if (p.layout().version() != run.version() || p.obs_dim() != obs_dim) {
      throw fail("its observation table is version " + std::to_string(p.layout().version()) + ", " +
                 std::to_string(p.obs_dim()) + " inputs; the run's is version " + std::to_string(run.version()) + ", " +
                 std::to_string(obs_dim));
    }
    try {
      ppo.import_actor(p);
    } catch (const std::invalid_argument& e) {
      throw fail(e.what());
    }
    std::vector<double> state = obs_norm.state();  // count, mean..., m2...
    const double count = std::max(state[0], 2.0);
    state[0] = count;
    for (std::size_t i = 0; i < static_cast<std::size_t>(obs_dim); ++i) {
      const double sd = p.stddev()[i];
      state[1 + i] = p.mean()[i];
      state[1 + static_cast<std::size_t>(obs_dim) + i] = std::max(0.0, sd * sd - 1e-8) * count;
    }
    obs_norm.set_state(state);
  }

  /// The privileged inputs a checkpoint's critic takes: its normalizer holds 1 + 2 n numbers.
  static int privileged_dim_of(const torch::Tensor& priv_norm_state) {
    return static_cast<int>((priv_norm_state.numel() - 1) / 2);
  }

  /// The networks, optimizer state and normalizers of a checkpoint whose network takes `dim` inputs,
  /// on another observation layout than this run's (another version, or a Local run's), or whose
  /// critic takes fewer privileged inputs (from before the object block): the observation
  /// columns are matched by segment (control::kSegments); a segment the source lacks gets zero
  /// weights, so the networks compute what the source's did until learning moves them
  /// (Ppo::warm_start). The normalizers keep their means, spreads and sample count: re-weighting a
  /// tuned policy's inputs by its first batches undid it within 20 iterations, on a resume across
  /// a layout bump and on init_from alike (the walking policy started on the sits survived 0.26 s
  /// of the held-out ones at iteration 49 that way, 4.41 s with the counts kept). A new input, and one the source saw
  /// constant (a pelvis or wrist label on a walking policy: its spread would be 1e-4, so a label turning on would read
  /// 10), starts at spread 1 (new: mean 0; constant: its value): O(1) inputs (radians, rad/s, 0/1 labels).
  void carry_over(torch::serialize::InputArchive& a, std::int64_t dim) {
    c10::IValue hidden;
    a.read("hidden", hidden);
    if (hidden.toStringRef() != hidden_text(config.ppo.hidden)) {
      throw std::runtime_error("its hidden layers are [" + hidden.toStringRef() + "], the config asks for [" +
                               hidden_text(config.ppo.hidden) + "]");
    }
    const control::Layout from = checkpoint_layout(dim), to(config.env.ablation, config.env.layout_version);
    torch::Tensor on, pn;
    a.read("obs_norm", on);
    a.read("priv_norm", pn);
    const int source_priv = privileged_dim_of(pn);
    Ppo source(config.ppo, static_cast<int>(from.dim()), source_priv, act_dim, config.seed);
    source.load(a);
    std::vector<std::int64_t> columns(to.dim(), -1);
    for (const control::SegmentSpec& seg : control::kSegments) {
      if (!from.has(seg.segment) || !to.has(seg.segment)) continue;
      for (std::size_t k = 0; k < seg.size; ++k)
        columns[to.offset(seg.segment) + k] = static_cast<std::int64_t>(from.offset(seg.segment) + k);
    }
    // the critic's privileged inputs one to one; those appended since (the object block) start at 0
    std::vector<std::int64_t> priv_map(static_cast<std::size_t>(priv_dim));
    for (int k = 0; k < priv_dim; ++k) priv_map[static_cast<std::size_t>(k)] = k < source_priv ? k : -1;
    ppo.warm_start(source, columns, priv_map);
    const auto rescaled = [&](const std::vector<double>& state, const std::vector<std::int64_t>& map) {
      const std::size_t n = map.size(), m = (state.size() - 1) / 2;
      const double count = state[0];
      std::vector<double> out(1 + 2 * n);
      out[0] = count;
      for (std::size_t j = 0; j < n; ++j) {
        const bool known = map[j] >= 0 && state[0] >= 2;
        const auto i = static_cast<std::size_t>(std::max<std::int64_t>(map[j], 0));
        const double variance = known ? state[1 + m + i] / state[0] : 0.0;
        out[1 + j] = known ? state[1 + i] : 0.0;
        out[1 + n + j] = (variance > 1e-6 ? variance : 1.0) * count;  // the same variance, or 1
      }
      return out;
    };
    obs_norm.set_state(rescaled(doubles(on), columns));
    priv_norm.set_state(rescaled(doubles(pn), priv_map));
  }

  int load(const std::string& path) {
    torch::serialize::InputArchive a;
    try {
      a.load_from(path);
      c10::IValue format, iteration, dim, hidden, lib, eng;
      a.read("format", format);
      if (format.toInt() != kCheckpointFormat)
        throw std::runtime_error("checkpoint format " + std::to_string(format.toInt()));
      a.read("obs_dim", dim);
      a.read("hidden", hidden);
      const control::Layout from = checkpoint_layout(dim.toInt());
      torch::Tensor priv_state;
      a.read("priv_norm", priv_state);
      const int source_priv = privileged_dim_of(priv_state);
      if ((from.version() != config.env.layout_version &&
           from.has(control::Segment::kRootState) != config.env.ablation.local) ||
          source_priv != priv_dim) {  // resumed across a layout bump or a longer privileged block
        carry_over(a, dim.toInt());
        std::string change;
        if (from.version() != config.env.layout_version)
          change = fmt::format("observation layout {} -> {}", from.version(), config.env.layout_version);
        if (source_priv != priv_dim)
          change += fmt::format("{}the critic's privileged inputs {} -> {}", change.empty() ? "" : ", ", source_priv,
                                priv_dim);
        spdlog::warn(
            "{}: {}: networks carried over by segment (the new inputs' weights 0), with their Adam state and "
            "normalizers",
            path, change);
      } else {
        if (dim.toInt() != obs_dim || hidden.toStringRef() != hidden_text(config.ppo.hidden)) {
          throw std::runtime_error("it holds a network of " + std::to_string(dim.toInt()) +
                                   " inputs and hidden layers [" + hidden.toStringRef() + "], the config asks for " +
                                   std::to_string(obs_dim) + " and [" + hidden_text(config.ppo.hidden) + "]");
        }
        ppo.load(a);
        torch::Tensor on, pn;
        a.read("obs_norm", on);
        a.read("priv_norm", pn);
        obs_norm.set_state(doubles(on));
        priv_norm.set_state(doubles(pn));
      }
      a.read("library", lib);
      if (const int restored = library.set_state(lib.toStringRef()); restored < library.size()) {
        spdlog::info("{} clip(s) added to 'motions' since the checkpoint start fresh", library.size() - restored);
      }
      a.read("engine", eng);
      if (engine && !eng.toStringRef().empty()) engine->set_state(eng.toStringRef());
      a.read("iteration", iteration);
      return static_cast<int>(iteration.toInt());
    } catch (const c10::Error& e) {
      throw std::runtime_error(path + ": not a usable SceneBot checkpoint (" + std::string(e.what_without_backtrace()) +
                               ")");
    } catch (const std::exception& e) {
      throw std::runtime_error(path + ": not a usable SceneBot checkpoint (" + std::string(e.what()) + ")");
    }
  }
};

const char* const kColumns[] = {"iteration", "samples", "steps_per_s", "mean_reward"};
const char* const kTail[] = {"episode_length_s",
                             "success",
                             "episodes",
                             "value_loss",
                             "surrogate",
                             "entropy",
                             "kl",
                             "learning_rate",
                             "noise_std",
                             "batches",
                             "stale_dropped",
                             "rollout_s",
                             "update_s",
                             "root_assist",
                             "eval_survived_s",
                             "eval_root_error_m",
                             "eval_survived_share",
                             "eval_judged_share",
                             "eval_set",
                             "demonstration_error"};
// eval_judged_share: the minimum survived share of the last kJudgedEvaluations evaluations, by
// which the run is judged and policy_best.safetensors chosen (one lucky checkpoint is not a policy);
// eval_set: which clips the evaluation played (kTrainingClips or kValidationClips)
constexpr std::size_t kJudgedEvaluations = 4;
constexpr std::size_t kEvalColumn = 4 + sim::kNumRewardTerms + 14;  // eval_survived_s, then the other four
constexpr int kTrainingClips = 0, kValidationClips = 1;
const char* eval_set_name(int set) { return set == kValidationClips ? "validation" : "training"; }

std::string csv_header() {
  std::string h;
  for (const char* c : kColumns) h += std::string(h.empty() ? "" : ",") + c;
  for (int t = 0; t < sim::kNumRewardTerms; ++t) h += "," + std::string(sim::reward_term_name(t));
  for (const char* c : kTail) h += std::string(",") + c;
  return h;
}

std::vector<std::string> split_csv_row(const std::string& row) {
  std::vector<std::string> cells;
  std::stringstream in(row);
  for (std::string cell; std::getline(in, cell, ',');) cells.push_back(cell);
  if (!row.empty() && row.back() == ',') cells.emplace_back();
  return cells;
}

/// The metrics file up to `iteration` (rows of a killed run beyond its checkpoint are dropped), in
/// today's columns: a file from before columns were added or inserted (a new reward term) keeps
/// its rows, matched by column name, with 0 for the columns it lacks.
std::vector<std::string> metrics_rows(const std::string& path, int iteration) {
  std::vector<std::string> rows;
  std::ifstream in(path);
  std::string line;
  if (!std::getline(in, line)) return rows;
  const std::vector<std::string> have = split_csv_row(line), want = split_csv_row(csv_header());
  std::vector<int> source(want.size(), -1);  // per column of today's header: its index in the file's
  for (std::size_t i = 0; i < want.size(); ++i) {
    const auto at = std::ranges::find(have, want[i]);
    if (at != have.end()) source[i] = static_cast<int>(at - have.begin());
  }
  if (source.front() != 0) return rows;  // no iteration column: not a metrics file
  while (std::getline(in, line)) {
    if (std::atoi(line.c_str()) >= iteration) continue;
    const std::vector<std::string> cells = split_csv_row(line);
    std::string row;
    for (std::size_t i = 0; i < want.size(); ++i) {
      const int k = source[i];
      row += (i ? "," : "") +
             (k >= 0 && static_cast<std::size_t>(k) < cells.size() ? cells[static_cast<std::size_t>(k)] : "0");
    }
    rows.push_back(row);
  }
  return rows;
}

void write_text_atomic(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::trunc);
    out << text;
    if (!out) throw std::runtime_error(tmp + ": write failed");
  }
  fs::rename(tmp, path);
}

/// Trailing mean over `window` values (per-iteration figures are noisy at small batches).
std::vector<double> smooth(const std::vector<double>& v, std::size_t window) {
  std::vector<double> out(v.size());
  double sum = 0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    sum += v[i];
    if (i >= window) sum -= v[i - window];
    out[i] = sum / static_cast<double>(std::min(i + 1, window));
  }
  return out;
}

void plot(const std::string& dir, const std::vector<std::string>& rows) {
  if (rows.size() < 2) return;
  std::vector<double> x, reward, length, success, evaluated;
  const int eval_col = static_cast<int>(kEvalColumn);
  const int n_cols = eval_col + 1;
  for (const std::string& row : rows) {
    std::vector<double> v;
    std::stringstream in(row);
    for (std::string cell; std::getline(in, cell, ',') && static_cast<int>(v.size()) < n_cols;)
      v.push_back(std::atof(cell.c_str()));
    if (static_cast<int>(v.size()) < n_cols) continue;
    x.push_back(v[0]);
    reward.push_back(v[3]);
    length.push_back(v[4 + sim::kNumRewardTerms]);
    success.push_back(10 * v[5 + sim::kNumRewardTerms]);
    evaluated.push_back(v[eval_col]);
  }
  const std::size_t w = 25;
  core::write_png(core::plot_curves(x, {{"mean reward per step", smooth(reward, w)}},
                                    "Training reward (mean of 25 iterations)", "iteration", "reward"),
                  (fs::path(dir) / "curves.png").string());
  core::write_png(core::plot_curves(x,
                                    {{"episode length (s)", smooth(length, w)},
                                     {"success (x10)", smooth(success, w)},
                                     {"deterministic play: survived (s)", evaluated}},
                                    "Episodes (mean of 25 iterations)", "iteration", ""),
                  (fs::path(dir) / "episodes.png").string());
}

/// The policy on every clip of the library, deterministically from the first frame.
struct Evaluation {
  double survived_share = -1;  ///< mean over clips of survived (with an object: kept) / duration; -1: none yet
  double survived_s = 0;       ///< mean over clips
  double root_error_m = 0;     ///< mean over clips
  bool better_than(const Evaluation& o) const {
    return survived_share > o.survived_share + 1e-9 ||
           (std::abs(survived_share - o.survived_share) <= 1e-9 && root_error_m < o.root_error_m);
  }
};

/// The worst of the last evaluations (share and seconds: the lowest; root error: the highest), or
/// none (share -1) until there are kJudgedEvaluations of them.
Evaluation judged(const std::deque<Evaluation>& recent) {
  if (recent.size() < kJudgedEvaluations) return {};
  Evaluation worst = recent.front();
  for (const Evaluation& e : recent) {
    worst.survived_share = std::min(worst.survived_share, e.survived_share);
    worst.survived_s = std::min(worst.survived_s, e.survived_s);
    worst.root_error_m = std::max(worst.root_error_m, e.root_error_m);
  }
  return worst;
}

/// `e` in the metadata of `p` (the judgement policy_best.safetensors is chosen by).
void record_judgement(control::Policy& p, const Evaluation& e, int set) {
  p.metadata()["eval_survived_share"] = fmt::format("{:.17g}", e.survived_share);
  p.metadata()["eval_survived_s"] = fmt::format("{:.17g}", e.survived_s);
  p.metadata()["eval_root_error_m"] = fmt::format("{:.17g}", e.root_error_m);
  p.metadata()["eval_judged_over"] = std::to_string(kJudgedEvaluations);
  p.metadata()["eval_set"] = eval_set_name(set);
}

Evaluation evaluate(const std::vector<Clip>& clips, const control::Policy& policy, const EnvConfig& env) {
  Evaluation e{.survived_share = 0};
  for (const Clip& clip : clips) {
    const PlayResult r = play(clip, policy, env);
    if (r.has_object) {
      spdlog::info("  {}: {:.2f} of {:.2f} s, the object {} ({:.2f} s), root error {:.3f} m", r.clip, r.survived_s,
                   r.duration_s, r.object_held ? "held" : "not held", r.object_kept_s, r.root_error_m);
    } else {
      spdlog::info("  {}: {:.2f} of {:.2f} s, root error {:.3f} m{}", r.clip, r.survived_s, r.duration_s,
                   r.root_error_m,
                   r.wants_seat ? (r.seat_touched ? ", the seat touched" : ", the seat not touched") : "");
    }
    e.survived_share += r.object_kept_s / std::max(r.duration_s, 1e-9);  // an object must be kept, not only survived
    e.survived_s += r.survived_s;
    e.root_error_m += r.root_error_m;
  }
  const double n = static_cast<double>(clips.size());
  e.survived_share /= n;
  e.survived_s /= n;
  e.root_error_m /= n;
  return e;
}

/// The best evaluation on record in `path` (a policy_best.safetensors) on `clips` (the clips of
/// `set`), or none (share -1). A policy judged on other clips is played on these, and its file
/// records that judgement: a run that starts judging on held-out clips keeps the policy it had
/// unless it finds a better one on those clips.
Evaluation best_on_record(const std::string& path, int set, const std::vector<Clip>& clips, const EnvConfig& env) {
  if (!fs::exists(path)) return {};
  try {
    control::Policy p = control::Policy::load(path);
    const auto judged_on = p.metadata().find("eval_set");
    const std::string on = judged_on == p.metadata().end() ? eval_set_name(kTrainingClips) : judged_on->second;
    if (on != eval_set_name(set)) {
      spdlog::info("{}: judged on the {} clips; playing it on the {} {} clip(s)", path, on, clips.size(),
                   eval_set_name(set));
      const Evaluation e = evaluate(clips, p, env);  // deterministic: the worst of repeated plays is this one
      spdlog::info("{}: on the {} clips: share {:.3f}, {:.2f} s, root error {:.3f} m", path, eval_set_name(set),
                   e.survived_share, e.survived_s, e.root_error_m);
      record_judgement(p, e, set);
      p.to_safetensors().write(path);
      return e;
    }
    Evaluation e;
    e.survived_share = std::stod(p.metadata().at("eval_survived_share"));
    e.survived_s = std::stod(p.metadata().at("eval_survived_s"));
    e.root_error_m = std::stod(p.metadata().at("eval_root_error_m"));
    return e;
  } catch (const std::exception& ex) {
    spdlog::warn("{}: no evaluation on record ({}); the next judgement replaces it", path, ex.what());
    return {};
  }
}

/// TrainConfig::demonstrations as one batch (one environment, the runs of every file one after
/// another, each ending with its done), checked against this run's observation layout.
Batch demonstration_batch(const Learner& learner, const TrainConfig& c) {
  Batch b;
  b.num_envs = 1;
  b.obs_dim = learner.obs_dim;
  b.priv_dim = learner.priv_dim;
  b.act_dim = learner.act_dim;
  std::size_t runs = 0;
  for (const std::string& file : c.demonstrations) {
    for (const Demonstration& d : read_demonstrations(file)) {
      if (d.obs_dim != learner.obs_dim || d.priv_dim != learner.priv_dim || d.layout_version != c.env.layout_version) {
        throw std::runtime_error(file + ": clip '" + d.clip + "' was recorded with " + std::to_string(d.obs_dim) +
                                 " observations (layout " + std::to_string(d.layout_version) + "), this run takes " +
                                 std::to_string(learner.obs_dim) + " (layout " + std::to_string(c.env.layout_version) +
                                 ")");
      }
      b.obs.insert(b.obs.end(), d.obs.begin(), d.obs.end());
      b.priv.insert(b.priv.end(), d.priv.begin(), d.priv.end());
      b.actions.insert(b.actions.end(), d.executed.begin(), d.executed.end());
      b.teacher_actions.insert(b.teacher_actions.end(), d.expert.begin(), d.expert.end());
      b.rewards.insert(b.rewards.end(), d.rewards.begin(), d.rewards.end());
      b.dones.insert(b.dones.end(), d.dones.begin(), d.dones.end());
      ++runs;
    }
  }
  std::string files;
  for (const std::string& file : c.demonstrations) files += (files.empty() ? "" : ", ") + file;
  const control::Ablation& ablation = c.env.ablation;
  if (ablation.no_labels || ablation.no_foot_labels) {  // recorded with labels: this run reads without them
    control::zero_ablated_labels(control::Layout(ablation, c.env.layout_version), ablation, b.obs);
    spdlog::info("demonstrations: {} zeroed, as this run's observations have them",
                 ablation.no_labels ? "every label" : "the feet's labels");
  }
  b.num_steps = static_cast<int>(b.rewards.size());
  if (b.num_steps < 2) throw std::runtime_error(files + ": fewer than 2 steps");
  b.log_probs.assign(b.rewards.size(), 0.0f);
  // the last step ends its run (done), so its bootstrap state is never used: any state will do
  b.last_obs.assign(b.obs.end() - learner.obs_dim, b.obs.end());
  b.last_priv.assign(b.priv.end() - learner.priv_dim, b.priv.end());
  spdlog::info("demonstrations: {} run(s), {} steps from {}", runs, b.num_steps, files);
  return b;
}

/// The behaviour-cloning warm start: the normalizers updated with the demonstrations, then the
/// distillation update on them demonstration_epochs times.
void clone_demonstrations(Learner& learner, const TrainConfig& c, const Batch& b) {
  learner.obs_norm.update(b.obs, b.samples());
  learner.priv_norm.update(b.priv, b.samples());
  core::ProgressBar bar("clone", c.demonstration_epochs);
  UpdateStats first, last;
  for (int e = 0; e < c.demonstration_epochs; ++e) {
    last = learner.ppo.update(b, learner.obs_norm, learner.priv_norm, true);
    if (e == 0) first = last;
    bar.update(e + 1);
  }
  bar.finish();
  spdlog::info("behaviour cloning: squared action error to the expert {:.4f} -> {:.4f}, value loss {:.4f} -> {:.4f}",
               first.surrogate, last.surrogate, first.value_loss, last.value_loss);
}

}  // namespace

TrainSummary train(const TrainConfig& c, const TrainOptions& options) {
  torch::set_num_threads(c.ppo.torch_threads);
  fs::create_directories(c.output);
  const std::string checkpoint = (fs::path(c.output) / "checkpoint.pt").string();
  const std::string policy_path = (fs::path(c.output) / "policy.safetensors").string();
  const std::string metrics_path = (fs::path(c.output) / "metrics.csv").string();
  const std::string best_path = (fs::path(c.output) / "policy_best.safetensors").string();
  Learner learner(c);
  TrainSummary summary;
  summary.checkpoint_path = checkpoint;
  summary.policy_path = policy_path;
  summary.metrics_path = metrics_path;
  int iteration = 0;
  if (options.resume && fs::exists(checkpoint)) {
    iteration = learner.load(checkpoint);
    spdlog::info("resumed from {} at iteration {}", checkpoint, iteration);
  } else if (!c.init_from.empty()) {
    learner.init_from(c.init_from);
    spdlog::info("starting from the networks of {}", c.init_from);
    if (!c.init_actor_from.empty()) {
      learner.init_actor_from(c.init_actor_from);
      spdlog::info("with the actor and observation normalizer of {}", c.init_actor_from);
    }
  }
  if (!c.demonstrations.empty()) {
    Batch demos = demonstration_batch(learner, c);
    if (iteration == 0) clone_demonstrations(learner, c, demos);
    if (c.demonstration_weight > 0) {
      spdlog::info("demonstrations kept in every update, weight {}", c.demonstration_weight);
      learner.ppo.keep_demonstrations(std::move(demos.obs), std::move(demos.teacher_actions), c.demonstration_weight);
    }
  }
  std::vector<std::string> rows = iteration > 0 ? metrics_rows(metrics_path, iteration) : std::vector<std::string>{};
  std::unique_ptr<RemoteRollouts> remote;
  if (c.workers > 0) {
    spdlog::info("rollouts by {} scenebot-worker(s); transport {}", c.workers, c.transport_summary);
    remote = std::make_unique<RemoteRollouts>(c);
  }
  summary.first_iteration = iteration;
  const int end =
      options.max_iterations > 0 ? std::min(c.iterations, iteration + options.max_iterations) : c.iterations;
  core::ProgressBar bar("train", end - iteration);
  const bool terminal = ::isatty(STDERR_FILENO) == 1;
  double last_length = 0, last_success = 0;
  const int eval_set = learner.validation.empty() ? kTrainingClips : kValidationClips;
  const std::vector<Clip>& eval_clips = eval_set == kValidationClips ? learner.validation : learner.library.clips();
  Evaluation best = iteration > 0 ? best_on_record(best_path, eval_set, eval_clips, c.env) : Evaluation{};
  Evaluation last_eval{.survived_share = 0};  // carried on from the last row on record
  std::deque<Evaluation> recent;              // the last kJudgedEvaluations, from the rows on record
  const auto remember = [&recent](const Evaluation& e) {
    recent.push_back(e);
    if (recent.size() > kJudgedEvaluations) recent.pop_front();
  };
  for (const std::string& row : rows) {
    const std::vector<std::string> cells = split_csv_row(row);
    if (cells.size() < kEvalColumn + 5) continue;
    last_length = std::atof(cells[4 + sim::kNumRewardTerms].c_str());  // episode_length_s, success: carried on
    last_success = std::atof(cells[5 + sim::kNumRewardTerms].c_str());
    last_eval.survived_s = std::atof(cells[kEvalColumn].c_str());
    last_eval.root_error_m = std::atof(cells[kEvalColumn + 1].c_str());
    last_eval.survived_share = std::atof(cells[kEvalColumn + 2].c_str());
    const bool same_set = std::atoi(cells[kEvalColumn + 4].c_str()) == eval_set;
    if (c.eval_every > 0 && (std::atoi(cells[0].c_str()) + 1) % c.eval_every == 0 && same_set) remember(last_eval);
  }
  const auto flush = [&](int done) {
    if (!learner.ppo.finite()) {
      throw std::runtime_error("iteration " + std::to_string(done) + ": the update diverged (non-finite weights); " +
                               checkpoint + " is left as it was");
    }
    // metrics first: a run killed between the two resumes from the older checkpoint and drops
    // the rows after it; the other order would lose the rows before it
    std::string text = csv_header() + "\n";
    for (const auto& r : rows) text += r + "\n";
    write_text_atomic(metrics_path, text);
    learner.save(checkpoint, done);
    learner.policy(done - 1).to_safetensors().write(policy_path);
    plot(c.output, rows);
  };
  for (int it = iteration; it < end; ++it) {
    if (options.stop && options.stop->load()) {
      spdlog::info("stopping at iteration {}", it);
      if (it > iteration) flush(it);
      break;
    }
    if (learner.engine && it > iteration && it % c.checkpoint_every == 0) learner.engine->restart_all();
    const auto version = static_cast<std::uint32_t>(it + 1);
    const control::Policy policy = learner.policy(it);
    const auto t0 = Clock::now();
    int stale = 0;
    std::vector<Batch> parts;
    const double root_assist = c.env.root_assist.at(it);
    const bool distilling = it < c.distill_iterations;  // DAgger: the experts label the student's states
    if (learner.engine) {
      learner.engine->set_root_assist(root_assist);
      if (c.distill_iterations > 0)
        learner.engine->set_teachers(distilling ? learner.teacher_of_clip : std::vector<const control::Policy*>{});
      parts.push_back(learner.engine->collect(policy, version, c.steps_per_env));
    } else {
      parts = remote->collect(policy, version, static_cast<std::uint64_t>(it), root_assist, stale);
    }
    const std::size_t batches = parts.size();
    Batch batch = merge(parts);
    const double rollout_s = seconds_since(t0);
    const auto t1 = Clock::now();
    if (it == c.distill_iterations && c.distill_iterations > 0)
      spdlog::info("iteration {}: distilled; PPO from here", it);
    const UpdateStats st = learner.ppo.update(batch, learner.obs_norm, learner.priv_norm, distilling);
    learner.obs_norm.update(batch.obs, batch.samples());
    learner.priv_norm.update(batch.priv, batch.samples());
    learner.library.update();
    const double update_s = seconds_since(t1);
    const double samples = static_cast<double>(batch.samples());
    double reward = 0;
    for (float r : batch.rewards) reward += r;
    reward /= samples;
    if (batch.episodes > 0) {
      last_length = batch.episode_length_sum / batch.episodes / control::kPolicyHz;
      last_success = static_cast<double>(batch.clip_ends) / batch.episodes;
    }
    if (c.eval_every > 0 && (it + 1) % c.eval_every == 0) {
      control::Policy p = learner.policy(it);
      last_eval = evaluate(eval_clips, p, c.env);
      remember(last_eval);
      const Evaluation worst = judged(recent);
      spdlog::info(
          "iteration {}: evaluation: {:.2f} s survived (mean over {} {} clip(s)), share {:.3f}, root error {:.3f} m; "
          "worst of the last {}: share {:.3f}{}",
          it, last_eval.survived_s, eval_clips.size(), eval_set_name(eval_set), last_eval.survived_share,
          last_eval.root_error_m, kJudgedEvaluations, worst.survived_share,
          worst.better_than(best) ? ", the best so far" : "");
      if (worst.better_than(best)) {  // judged by the worst of the last evaluations, kept: the newest
        best = worst;
        record_judgement(p, worst, eval_set);
        p.to_safetensors().write(best_path);
      }
    }
    std::ostringstream row;
    row.precision(6);
    row << it << ',' << batch.samples() << ',' << samples / (rollout_s + update_s) << ',' << reward;
    for (double t : batch.term_sums) row << ',' << t / samples;
    row << ',' << last_length << ',' << last_success << ',' << batch.episodes << ',' << st.value_loss << ','
        << st.surrogate << ',' << st.entropy << ',' << st.kl << ',' << st.learning_rate << ',' << st.noise_std << ','
        << batches << ',' << stale << ',' << rollout_s << ',' << update_s << ',' << root_assist << ','
        << last_eval.survived_s << ',' << last_eval.root_error_m << ',' << last_eval.survived_share << ','
        << judged(recent).survived_share << ',' << eval_set << ',' << st.demonstration_error;
    rows.push_back(row.str());
    if (it == iteration) summary.first_mean_reward = reward;
    summary.last_mean_reward = reward;
    summary.last_success = last_success;
    summary.iteration = it + 1;
    bar.update(it + 1 - iteration);
    if (!options.progress || !terminal) {  // a log line per iteration where no bar is drawn
      spdlog::info("iteration {}: reward {:.3f}/step, episode {:.2f} s, success {:.2f}, {:.0f} steps/s", it, reward,
                   last_length, last_success, samples / (rollout_s + update_s));
    }
    if ((it + 1) % c.checkpoint_every == 0 || it + 1 == end) flush(it + 1);
  }
  bar.finish();
  if (summary.iteration == 0) summary.iteration = iteration;
  if (end <= iteration) plot(c.output, rows);  // nothing to train: the pictures of what is there
  return summary;
}

}  // namespace scenebot::rl
