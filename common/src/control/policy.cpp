#include "scenebot/control/policy.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace scenebot::control {
namespace {

static_assert(std::endian::native == std::endian::little, "safetensors data is little-endian");

constexpr std::uint64_t kMaxHeaderBytes = 100u << 20;  // the format's own limit

[[noreturn]] void fail(const std::string& source, const std::string& what) {
  throw std::runtime_error(source + ": " + what);
}

std::string shape_text(const std::vector<std::int64_t>& shape) {
  std::string s = "[";
  for (std::size_t i = 0; i < shape.size(); ++i) s += (i ? "," : "") + std::to_string(shape[i]);
  return s + "]";
}

int parse_int(const std::string& text, const std::string& key, const std::string& source) {
  try {
    std::size_t used = 0;
    const int v = std::stoi(text, &used);
    if (used == text.size()) return v;
  } catch (const std::exception&) {
  }
  fail(source, "metadata '" + key + "' = '" + text + "' is not an integer");
}

std::vector<int> parse_hidden(const std::string& text, const std::string& source) {
  std::vector<int> out;
  std::stringstream in(text);
  for (std::string item; std::getline(in, item, ',');) {
    const int v = parse_int(item, "hidden", source);
    if (v <= 0) fail(source, "metadata 'hidden' has a layer of " + item + " units");
    out.push_back(v);
  }
  return out;
}

}  // namespace

// --- safetensors -------------------------------------------------------------------------------

SafeTensors SafeTensors::parse(std::span<const std::uint8_t> bytes, const std::string& source) {
  if (bytes.size() < 8)
    fail(source, "not a safetensors file (" + std::to_string(bytes.size()) + " bytes, no header length)");
  std::uint64_t n = 0;
  std::memcpy(&n, bytes.data(), 8);
  if (n == 0 || n > kMaxHeaderBytes || n > bytes.size() - 8) {
    fail(source, "not a safetensors file (header length " + std::to_string(n) + " for a file of " +
                     std::to_string(bytes.size()) + " bytes)");
  }
  nlohmann::json header;
  try {
    header = nlohmann::json::parse(bytes.begin() + 8, bytes.begin() + 8 + static_cast<std::ptrdiff_t>(n));
  } catch (const nlohmann::json::exception& e) {
    fail(source, std::string("header is not JSON: ") + e.what());
  }
  if (!header.is_object()) fail(source, "header is not a JSON object");
  const std::span<const std::uint8_t> data = bytes.subspan(8 + n);
  SafeTensors out;
  std::vector<std::pair<std::uint64_t, std::uint64_t>> ranges;
  for (const auto& [name, entry] : header.items()) {
    if (name == "__metadata__") {
      if (!entry.is_object()) fail(source, "__metadata__ is not an object");
      for (const auto& [k, v] : entry.items()) {
        if (!v.is_string()) fail(source, "metadata '" + k + "' is not a string");
        out.metadata[k] = v.get<std::string>();
      }
      continue;
    }
    const std::string where = "tensor '" + name + "'";
    if (!entry.is_object() || !entry.contains("dtype") || !entry.contains("shape") || !entry.contains("data_offsets")) {
      fail(source, where + " lacks dtype, shape or data_offsets");
    }
    if (entry["dtype"] != "F32") fail(source, where + " has dtype " + entry["dtype"].dump() + " (only F32 is read)");
    Tensor t;
    std::uint64_t numel = 1;
    const auto& shape = entry["shape"];
    if (!shape.is_array()) fail(source, where + " has a bad shape " + shape.dump() + " (not a list)");
    for (const auto& d : shape) {
      if (!d.is_number_integer() || d.get<std::int64_t>() < 0) fail(source, where + " has a bad shape " + shape.dump());
      t.shape.push_back(d.get<std::int64_t>());
      // numel * dim > the data bytes, tested without forming a product that could wrap past 2^64
      const auto dim = static_cast<std::uint64_t>(t.shape.back());
      if (dim != 0 && numel > data.size() / dim) fail(source, where + " is larger than the file");
      numel *= dim;
    }
    const auto& off = entry["data_offsets"];
    if (!off.is_array() || off.size() != 2 || !off[0].is_number_unsigned() || !off[1].is_number_unsigned()) {
      fail(source, where + " has bad data_offsets " + off.dump());
    }
    const auto begin = off[0].get<std::uint64_t>(), end = off[1].get<std::uint64_t>();
    if (begin > end || end > data.size() || end - begin != numel * 4) {
      fail(source, where + ": data_offsets " + off.dump() + " do not fit shape " + shape_text(t.shape) + " in " +
                       std::to_string(data.size()) + " data bytes");
    }
    ranges.emplace_back(begin, end);
    t.data.resize(numel);
    if (numel) std::memcpy(t.data.data(), data.data() + begin, numel * 4);
    out.tensors.emplace(name, std::move(t));
  }
  std::sort(ranges.begin(), ranges.end());
  for (std::size_t i = 1; i < ranges.size(); ++i) {
    if (ranges[i].first < ranges[i - 1].second) fail(source, "tensors overlap in the data section");
  }
  return out;
}

SafeTensors SafeTensors::read(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, "cannot open");
  std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return parse(bytes, path);
}

std::vector<std::uint8_t> SafeTensors::serialize() const {
  nlohmann::json header = nlohmann::json::object();
  if (!metadata.empty()) header["__metadata__"] = metadata;
  std::uint64_t offset = 0;
  for (const auto& [name, t] : tensors) {  // std::map: sorted names, a stable file
    const std::uint64_t bytes = t.numel() * 4;
    header[name] = {{"dtype", "F32"}, {"shape", t.shape}, {"data_offsets", {offset, offset + bytes}}};
    offset += bytes;
  }
  std::string text = header.dump();
  text.append((8 - text.size() % 8) % 8, ' ');  // the format pads the header with spaces to 8 bytes
  std::vector<std::uint8_t> out(8 + text.size() + offset);
  const std::uint64_t n = text.size();
  std::memcpy(out.data(), &n, 8);
  std::memcpy(out.data() + 8, text.data(), text.size());
  std::size_t at = 8 + text.size();
  for (const auto& [name, t] : tensors) {
    if (t.numel()) std::memcpy(out.data() + at, t.data.data(), t.numel() * 4);
    at += t.numel() * 4;
  }
  return out;
}

void SafeTensors::write(const std::string& path) const {
  const std::vector<std::uint8_t> bytes = serialize();
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) fail(tmp, "cannot write");
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    out.flush();
    if (!out) fail(tmp, "write failed");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) fail(path, "cannot replace (" + ec.message() + ")");
}

const Tensor& SafeTensors::at(const std::string& name, const std::vector<std::int64_t>& shape,
                              const std::string& source) const {
  const auto it = tensors.find(name);
  if (it == tensors.end()) fail(source, "no tensor '" + name + "'");
  if (it->second.shape != shape) {
    fail(source, "tensor '" + name + "' has shape " + shape_text(it->second.shape) + ", expected " + shape_text(shape));
  }
  for (float v : it->second.data) {
    if (!std::isfinite(v)) fail(source, "tensor '" + name + "' holds a non-finite value");
  }
  return it->second;
}

const std::string& SafeTensors::meta(const std::string& key, const std::string& source) const {
  const auto it = metadata.find(key);
  if (it == metadata.end()) fail(source, "metadata lacks '" + key + "'");
  return it->second;
}

// --- normalizer ---------------------------------------------------------------------------------

void RunningNormalizer::update(std::span<const float> samples, std::size_t rows) {
  const std::size_t dim = mean_.size();
  if (rows == 0 || dim == 0) return;
  if (samples.size() != rows * dim)
    throw std::invalid_argument("normalizer update: sample count does not match the dimension");
  std::vector<double> bm(dim, 0.0), bm2(dim, 0.0);
  for (std::size_t r = 0; r < rows; ++r) {
    for (std::size_t i = 0; i < dim; ++i) bm[i] += samples[r * dim + i];
  }
  for (auto& v : bm) v /= static_cast<double>(rows);
  for (std::size_t r = 0; r < rows; ++r) {
    for (std::size_t i = 0; i < dim; ++i) {
      const double d = samples[r * dim + i] - bm[i];
      bm2[i] += d * d;
    }
  }
  const double nb = static_cast<double>(rows), total = count_ + nb;
  for (std::size_t i = 0; i < dim; ++i) {
    const double delta = bm[i] - mean_[i];
    mean_[i] += delta * nb / total;
    m2_[i] += bm2[i] + delta * delta * count_ * nb / total;
  }
  count_ = total;
}

std::vector<float> RunningNormalizer::mean() const { return {mean_.begin(), mean_.end()}; }

std::vector<float> RunningNormalizer::stddev() const {
  std::vector<float> out(mean_.size(), 1.0f);
  if (count_ < 2) return out;
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = static_cast<float>(std::sqrt(m2_[i] / count_ + 1e-8));
  return out;
}

std::vector<double> RunningNormalizer::state() const {
  std::vector<double> s{count_};
  s.insert(s.end(), mean_.begin(), mean_.end());
  s.insert(s.end(), m2_.begin(), m2_.end());
  return s;
}

void RunningNormalizer::set_state(std::span<const double> state) {
  if (state.size() != 1 + 2 * mean_.size()) throw std::invalid_argument("normalizer state: wrong size");
  count_ = state[0];
  std::copy(state.begin() + 1, state.begin() + 1 + static_cast<std::ptrdiff_t>(mean_.size()), mean_.begin());
  std::copy(state.begin() + 1 + static_cast<std::ptrdiff_t>(mean_.size()), state.end(), m2_.begin());
}

// --- MLP -------------------------------------------------------------------------------------------

Mlp::Mlp(std::vector<Layer> layers) : layers_(std::move(layers)) {
  if (layers_.empty()) throw std::invalid_argument("mlp: no layers");
  for (std::size_t i = 0; i < layers_.size(); ++i) {
    if (layers_[i].bias.size() != layers_[i].weight.rows() ||
        (i && layers_[i].weight.cols() != layers_[i - 1].weight.rows())) {
      throw std::invalid_argument("mlp: layer " + std::to_string(i) + " does not fit its neighbours");
    }
  }
}

int Mlp::input_dim() const { return layers_.empty() ? 0 : static_cast<int>(layers_.front().weight.cols()); }
int Mlp::output_dim() const { return layers_.empty() ? 0 : static_cast<int>(layers_.back().weight.rows()); }

Eigen::MatrixXf Mlp::forward(const Eigen::Ref<const Eigen::MatrixXf>& x) const {
  Eigen::MatrixXf h = x;
  for (std::size_t i = 0; i < layers_.size(); ++i) {
    Eigen::MatrixXf next = layers_[i].weight * h;
    next.colwise() += layers_[i].bias;
    if (i + 1 < layers_.size()) next = next.unaryExpr([](float v) { return v > 0.0f ? v : std::expm1(v); });
    h = std::move(next);
  }
  return h;
}

void Mlp::reserve(Workspace& w) const {
  Eigen::Index widest = input_dim();
  for (const Layer& l : layers_) widest = std::max(widest, l.weight.rows());
  if (w.a.size() < widest) w.a.resize(widest);
  if (w.b.size() < widest) w.b.resize(widest);
}

void Mlp::forward(const float* x, float* out, Workspace& w) const noexcept {
  Eigen::Index n = input_dim();
  w.a.head(n) = Eigen::Map<const Eigen::VectorXf>(x, n);
  for (std::size_t i = 0; i < layers_.size(); ++i) {
    const Layer& l = layers_[i];
    const Eigen::Index m = l.weight.rows();
    w.b.head(m).noalias() = l.weight * w.a.head(n);
    w.b.head(m) += l.bias;
    if (i + 1 < layers_.size())
      w.b.head(m) = w.b.head(m).unaryExpr([](float v) { return v > 0.0f ? v : std::expm1(v); });
    w.a.swap(w.b);
    n = m;
  }
  Eigen::Map<Eigen::VectorXf>(out, n) = w.a.head(n);
}

// --- policy ----------------------------------------------------------------------------------------

namespace {
// "v0,v1,...,v28" of a per-joint figure, 9 significant digits
std::string joint_list(double (*of)(std::size_t)) {
  std::string out;
  char buf[32];
  for (std::size_t j = 0; j < robot::g1::kNumJoints; ++j) {
    std::snprintf(buf, sizeof buf, "%s%.9g", j ? "," : "", of(j));
    out += buf;
  }
  return out;
}
}  // namespace

Policy::Policy(Ablation ablation, std::vector<float> mean, std::vector<float> stddev, Mlp actor,
               std::vector<float> log_std, ActionRule action_rule, int layout_version)
    : ablation_(ablation),
      mean_(std::move(mean)),
      std_(std::move(stddev)),
      actor_(std::move(actor)),
      log_std_(std::move(log_std)),
      action_rule_(action_rule),
      layout_version_(layout_version) {
  const auto obs = static_cast<std::size_t>(actor_.input_dim());
  if (mean_.size() != obs || std_.size() != obs || log_std_.size() != static_cast<std::size_t>(actor_.output_dim())) {
    throw std::invalid_argument("policy: normalizer or log_std does not fit the actor");
  }
}

Policy Policy::load(const std::string& path) { return from_safetensors(SafeTensors::read(path), path); }

Policy Policy::from_safetensors(const SafeTensors& f, const std::string& source) {
  if (f.meta("format", source) != "scenebot-policy")
    fail(source, "metadata 'format' is '" + f.meta("format", source) + "', not 'scenebot-policy'");
  const int layout = parse_int(f.meta("layout_version", source), "layout_version", source);
  if (layout < Layout::kOldestVersion || layout > Layout::kVersion) {
    fail(source, "observation layout version " + std::to_string(layout) + ", this build runs " +
                     std::to_string(Layout::kOldestVersion) + " to " + std::to_string(Layout::kVersion));
  }
  Ablation ablation;
  ablation.local = f.meta("local", source) == "1";
  ablation.no_labels = f.meta("no_labels", source) == "1";
  ablation.no_foot_labels = f.meta("no_foot_labels", source) == "1";
  const int obs = parse_int(f.meta("obs_dim", source), "obs_dim", source);
  const int act = parse_int(f.meta("act_dim", source), "act_dim", source);
  if (const Layout table(ablation, layout); obs != static_cast<int>(table.dim())) {
    fail(source, "obs_dim " + std::to_string(obs) + " does not match layout " + std::to_string(layout) + " (" +
                     std::to_string(table.dim()) + ")");
  }
  if (act != static_cast<int>(robot::g1::kNumJoints))
    fail(source, "act_dim " + std::to_string(act) + ", the G1 has 29 joints");
  if (f.meta("activation", source) != "elu")
    fail(source, "metadata 'activation' is '" + f.meta("activation", source) + "', only 'elu' is supported");
  std::vector<int> sizes = parse_hidden(f.meta("hidden", source), source);
  sizes.insert(sizes.begin(), obs);
  sizes.push_back(act);
  std::vector<Mlp::Layer> layers;
  for (std::size_t i = 0; i + 1 < sizes.size(); ++i) {
    const std::string prefix = "actor." + std::to_string(i);
    const Tensor& w = f.at(prefix + ".weight", {sizes[i + 1], sizes[i]}, source);
    const Tensor& b = f.at(prefix + ".bias", {sizes[i + 1]}, source);
    Mlp::Layer layer;
    layer.weight = Eigen::Map<const Mlp::Matrix>(w.data.data(), sizes[i + 1], sizes[i]);
    layer.bias = Eigen::Map<const Eigen::VectorXf>(b.data.data(), sizes[i + 1]);
    layers.push_back(std::move(layer));
  }
  const Tensor& mean = f.at("normalizer.mean", {obs}, source);
  const Tensor& std_t = f.at("normalizer.std", {obs}, source);
  for (float v : std_t.data) {
    if (!(v > 0.0f)) fail(source, "tensor 'normalizer.std' holds a value <= 0");
  }
  const Tensor& log_std = f.at("log_std", {act}, source);
  const auto rule = parse_action_rule(f.meta("action_rule", source));
  if (!rule)
    fail(source, "metadata 'action_rule' is '" + f.meta("action_rule", source) +
                     "', not 'default_offset' or 'reference_offset'");
  // the PD targets' scale and gains it was trained with must be this build's (g1.hpp)
  for (const auto& [key, value] :
       {std::pair{"action_scale", &robot::g1::action_scale}, std::pair{"kp", &robot::g1::training_kp},
        std::pair{"kd", &robot::g1::training_kd}}) {
    if (f.meta(key, source) != joint_list(value)) {
      fail(source, std::string("metadata '") + key + "' (the " + key +
                       " it was trained with) differs from this build's G1 table");
    }
  }
  Policy p(ablation, mean.data, std_t.data, Mlp(std::move(layers)), log_std.data, *rule, layout);
  p.metadata_ = f.metadata;
  return p;
}

SafeTensors Policy::to_safetensors() const {
  SafeTensors f;
  f.metadata = metadata_;
  f.metadata["format"] = "scenebot-policy";
  f.metadata["layout_version"] = std::to_string(layout_version_);
  f.metadata["obs_dim"] = std::to_string(obs_dim());
  f.metadata["act_dim"] = std::to_string(act_dim());
  f.metadata["activation"] = "elu";
  f.metadata["local"] = ablation_.local ? "1" : "0";
  f.metadata["no_labels"] = ablation_.no_labels ? "1" : "0";
  f.metadata["no_foot_labels"] = ablation_.no_foot_labels ? "1" : "0";
  f.metadata["action_rule"] = std::string(action_rule_name(action_rule_));
  f.metadata["action_scale"] = joint_list(&robot::g1::action_scale);
  f.metadata["kp"] = joint_list(&robot::g1::training_kp);
  f.metadata["kd"] = joint_list(&robot::g1::training_kd);
  std::string hidden;
  for (std::size_t i = 0; i + 1 < actor_.layers().size(); ++i)
    hidden += (i ? "," : "") + std::to_string(actor_.layers()[i].weight.rows());
  f.metadata["hidden"] = hidden;
  const auto dim = [](Eigen::Index n) { return static_cast<std::int64_t>(n); };
  for (std::size_t i = 0; i < actor_.layers().size(); ++i) {
    const auto& l = actor_.layers()[i];
    const std::string prefix = "actor." + std::to_string(i);
    f.tensors[prefix + ".weight"] = {{dim(l.weight.rows()), dim(l.weight.cols())},
                                     {l.weight.data(), l.weight.data() + l.weight.size()}};
    f.tensors[prefix + ".bias"] = {{dim(l.bias.size())}, {l.bias.data(), l.bias.data() + l.bias.size()}};
  }
  f.tensors["normalizer.mean"] = {{dim(static_cast<Eigen::Index>(mean_.size()))}, mean_};
  f.tensors["normalizer.std"] = {{dim(static_cast<Eigen::Index>(std_.size()))}, std_};
  f.tensors["log_std"] = {{dim(static_cast<Eigen::Index>(log_std_.size()))}, log_std_};
  return f;
}

Eigen::MatrixXf Policy::normalize(const Eigen::Ref<const Eigen::MatrixXf>& raw) const {
  const Eigen::Map<const Eigen::VectorXf> mean(mean_.data(), static_cast<Eigen::Index>(mean_.size()));
  const Eigen::Map<const Eigen::VectorXf> stddev(std_.data(), static_cast<Eigen::Index>(std_.size()));
  Eigen::MatrixXf x = (raw.colwise() - mean).array().colwise() / stddev.array();
  return x.cwiseMax(-kNormClip).cwiseMin(kNormClip);
}

Eigen::MatrixXf Policy::act(const Eigen::Ref<const Eigen::MatrixXf>& raw) const {
  if (raw.rows() != obs_dim())
    throw std::invalid_argument("policy: observation of " + std::to_string(raw.rows()) + " values, expected " +
                                std::to_string(obs_dim()));
  return actor_.forward(normalize(raw));
}

void Policy::act(std::span<const float> observation, std::span<float> action) const {
  if (static_cast<int>(observation.size()) != obs_dim()) {
    throw std::invalid_argument("policy: observation of " + std::to_string(observation.size()) + " values, expected " +
                                std::to_string(obs_dim()));
  }
  if (static_cast<int>(action.size()) != act_dim()) throw std::invalid_argument("policy: action buffer of wrong size");
  thread_local Mlp::Workspace workspace;
  actor_.reserve(workspace);
  act(observation.data(), action.data(), workspace);
}

void Policy::act(const float* observation, float* action, Mlp::Workspace& w) const noexcept {
  // the normalized input goes straight into the first buffer, then the layers run in place
  const auto n = static_cast<std::size_t>(obs_dim());
  for (std::size_t i = 0; i < n; ++i) {
    w.b[static_cast<Eigen::Index>(i)] = std::clamp((observation[i] - mean_[i]) / std_[i], -kNormClip, kNormClip);
  }
  actor_.forward(w.b.data(), action, w);
}

float gaussian_log_prob(std::span<const float> action, std::span<const float> mean, std::span<const float> log_std) {
  constexpr double kHalfLog2Pi = 0.91893853320467274178;
  double sum = 0;
  for (std::size_t i = 0; i < action.size(); ++i) {
    const double z = (action[i] - mean[i]) / std::exp(static_cast<double>(log_std[i]));
    sum += -0.5 * z * z - log_std[i] - kHalfLog2Pi;
  }
  return static_cast<float>(sum);
}

}  // namespace scenebot::control
