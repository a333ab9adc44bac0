#pragma once
// The exported policy, readable without libtorch: a safetensors file (8-byte little-endian header
// length, a JSON header, raw little-endian float32 data) holding the observation normalizer and the
// actor MLP, with the observation/action layout in its metadata. The trainer writes it, rollout
// workers receive its bytes over DDS (PolicyWeights_.blob), and the deployed policy service runs
// it with Eigen.
//
//   tensors   normalizer.mean [obs], normalizer.std [obs], actor.<i>.weight [out, in] (torch's
//             row-major Linear layout), actor.<i>.bias [out], log_std [act]
//   metadata  format "scenebot-policy", layout_version, obs_dim, act_dim, hidden ("512,256,128"),
//             activation "elu", ablation flags (local, no_labels, no_foot_labels), action_rule
//             (control/action.hpp), the per-joint action_scale, kp and kd it was trained with
//             (checked at load against this build's G1 table), policy_version,
//             iteration, and whatever the trainer adds (clip names, config)
//
// Network: x' = clamp((x - mean) / std, -kNormClip, kNormClip); hidden layers Linear + ELU; the
// last layer is linear and gives the action mean.

#include <Eigen/Core>

#include <cstdint>
#include <map>
#include <span>
#include <string>
#include <vector>

#include "scenebot/control/action.hpp"
#include "scenebot/control/observation.hpp"

namespace scenebot::control {

inline constexpr float kNormClip = 10.0f;

struct Tensor {
  std::vector<std::int64_t> shape;
  std::vector<float> data;
  std::size_t numel() const { return data.size(); }
};

/// A safetensors container (float32 tensors only). Readers validate everything and throw
/// std::runtime_error naming `source` and the offending tensor or field.
struct SafeTensors {
  std::map<std::string, std::string> metadata;
  std::map<std::string, Tensor> tensors;

  static SafeTensors parse(std::span<const std::uint8_t> bytes, const std::string& source);
  static SafeTensors read(const std::string& path);
  std::vector<std::uint8_t> serialize() const;
  /// Atomic: a temporary file beside `path`, then rename.
  void write(const std::string& path) const;
  /// The tensor, checked against `shape`; throws naming the tensor.
  const Tensor& at(const std::string& name, const std::vector<std::int64_t>& shape, const std::string& source) const;
  const std::string& meta(const std::string& key, const std::string& source) const;
};

/// Running mean and variance of observations (Chan et al.'s parallel update), in double.
class RunningNormalizer final {
 public:
  explicit RunningNormalizer(std::size_t dim = 0) : mean_(dim, 0.0), m2_(dim, 0.0) {}
  /// Adds `rows` samples of dim() floats each (row-major).
  void update(std::span<const float> samples, std::size_t rows);
  std::size_t dim() const { return mean_.size(); }
  double count() const { return count_; }
  std::vector<float> mean() const;
  /// sqrt(var + 1e-8); 1 before any sample.
  std::vector<float> stddev() const;
  /// For checkpoints: count, mean..., m2...
  std::vector<double> state() const;
  void set_state(std::span<const double> state);

 private:
  double count_ = 0;
  std::vector<double> mean_, m2_;
};

/// A multilayer perceptron, Linear + ELU between layers, linear output.
class Mlp final {
 public:
  using Matrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  struct Layer {
    Matrix weight;  ///< [out, in]
    Eigen::VectorXf bias;
  };
  Mlp() = default;
  explicit Mlp(std::vector<Layer> layers);
  int input_dim() const;
  int output_dim() const;
  const std::vector<Layer>& layers() const { return layers_; }
  /// `x` is in x batch (one sample per column); returns out x batch.
  Eigen::MatrixXf forward(const Eigen::Ref<const Eigen::MatrixXf>& x) const;
  /// Two buffers as wide as the widest layer: one sample's forward pass runs in them.
  struct Workspace {
    Eigen::VectorXf a, b;
  };
  /// Sizes `w` for this network (allocates only when it is too small).
  void reserve(Workspace& w) const;
  /// One sample (`x`: input_dim() floats) to `out` (output_dim() floats) in a workspace sized by
  /// reserve(): no allocation, no exception.
  void forward(const float* x, float* out, Workspace& w) const noexcept;

 private:
  std::vector<Layer> layers_;
};

/// The actor with its normalizer, as exported.
class Policy final {
 public:
  /// Reads a policy file; throws naming the file and the field on any problem (not safetensors, a
  /// tensor missing or of the wrong shape, non-finite values, a layout version this build cannot
  /// build: older ones from Layout::kOldestVersion on load, and run on their own table).
  static Policy load(const std::string& path);
  static Policy from_safetensors(const SafeTensors& file, const std::string& source);
  SafeTensors to_safetensors() const;

  Policy() = default;
  /// Throws std::invalid_argument where the sizes do not fit each other (the layout's size is
  /// checked where a file is read and where an observation is built).
  Policy(Ablation ablation, std::vector<float> mean, std::vector<float> stddev, Mlp actor, std::vector<float> log_std,
         ActionRule action_rule = ActionRule::kDefaultOffset, int layout_version = Layout::kVersion);

  const Ablation& ablation() const { return ablation_; }
  /// The observation table it was trained on (its file's layout_version and ablation flags):
  /// whoever builds its inputs builds this one.
  Layout layout() const { return Layout(ablation_, layout_version_); }
  /// How its actions become PD targets (control/action.hpp), as it was trained.
  ActionRule action_rule() const { return action_rule_; }
  int obs_dim() const { return actor_.input_dim(); }
  int act_dim() const { return actor_.output_dim(); }
  const Mlp& actor() const { return actor_; }
  const std::vector<float>& log_std() const { return log_std_; }
  const std::vector<float>& mean() const { return mean_; }
  const std::vector<float>& stddev() const { return std_; }
  /// Extra metadata carried along (policy_version, iteration, clip names, ...).
  std::map<std::string, std::string>& metadata() { return metadata_; }
  const std::map<std::string, std::string>& metadata() const { return metadata_; }

  /// The normalized inputs of a batch of raw observations (obs x batch).
  Eigen::MatrixXf normalize(const Eigen::Ref<const Eigen::MatrixXf>& raw) const;
  /// Deterministic actions (the mean), act x batch, from raw observations (obs x batch).
  Eigen::MatrixXf act(const Eigen::Ref<const Eigen::MatrixXf>& raw) const;
  /// One observation to one action; throws when a size is wrong. Runs in a workspace of the
  /// calling thread's own, sized on its first call (rollout threads step many environments).
  void act(std::span<const float> observation, std::span<float> action) const;
  /// The deployment path: `observation` has obs_dim() floats, `action` act_dim(), `w` was sized by
  /// actor().reserve(). No allocation, no exception: for a 50 Hz loop.
  void act(const float* observation, float* action, Mlp::Workspace& w) const noexcept;

 private:
  Ablation ablation_{};
  std::vector<float> mean_, std_;
  Mlp actor_;
  std::vector<float> log_std_;
  ActionRule action_rule_ = ActionRule::kDefaultOffset;
  int layout_version_ = Layout::kVersion;
  std::map<std::string, std::string> metadata_;
};

/// log N(a; mu, exp(log_std)) summed over the action's components.
float gaussian_log_prob(std::span<const float> action, std::span<const float> mean, std::span<const float> log_std);

}  // namespace scenebot::control
