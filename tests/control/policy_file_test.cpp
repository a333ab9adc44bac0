// The exported policy file: safetensors read/write, validation with errors that name the file and
// the field, and the Eigen MLP against a hand computation.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>

#include "scenebot/control/policy.hpp"

namespace sc = scenebot::control;
namespace fs = std::filesystem;

namespace {

sc::Policy random_policy(std::uint64_t seed, std::vector<int> hidden = {32, 16}, int layout = sc::Layout::kVersion) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> n(0.0f, 0.3f);
  const sc::Ablation ablation{};
  const int obs = static_cast<int>(sc::Layout(ablation, layout).dim()), act = 29;
  std::vector<int> sizes{obs};
  sizes.insert(sizes.end(), hidden.begin(), hidden.end());
  sizes.push_back(act);
  std::vector<sc::Mlp::Layer> layers;
  for (std::size_t i = 0; i + 1 < sizes.size(); ++i) {
    sc::Mlp::Layer l;
    l.weight = sc::Mlp::Matrix::NullaryExpr(sizes[i + 1], sizes[i], [&] { return n(rng); });
    l.bias = Eigen::VectorXf::NullaryExpr(sizes[i + 1], [&] { return n(rng); });
    layers.push_back(l);
  }
  std::vector<float> mean(static_cast<std::size_t>(obs)), stddev(static_cast<std::size_t>(obs)), log_std(29, -0.7f);
  for (auto& v : mean) v = n(rng);
  for (auto& v : stddev) v = 0.5f + std::abs(n(rng));
  return sc::Policy(ablation, mean, stddev, sc::Mlp(layers), log_std, sc::ActionRule::kDefaultOffset, layout);
}

std::string temp_path(const std::string& name) {
  return (fs::temp_directory_path() / ("scenebot_policy_test_" + std::to_string(::getpid()) + "_" + name)).string();
}

std::vector<std::uint8_t> bytes_of(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_bytes(const std::string& path, const std::vector<std::uint8_t>& b) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

std::string load_error(const std::string& path) {
  try {
    sc::Policy::load(path);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(PolicyFile, RoundTripsBitExactly) {
  const sc::Policy p = random_policy(1);
  const std::string path = temp_path("roundtrip.safetensors");
  p.to_safetensors().write(path);
  const sc::Policy q = sc::Policy::load(path);
  ASSERT_EQ(q.obs_dim(), 200);
  ASSERT_EQ(q.act_dim(), 29);
  ASSERT_EQ(q.actor().layers().size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(q.actor().layers()[i].weight, p.actor().layers()[i].weight);
    EXPECT_EQ(q.actor().layers()[i].bias, p.actor().layers()[i].bias);
  }
  EXPECT_EQ(q.mean(), p.mean());
  EXPECT_EQ(q.stddev(), p.stddev());
  EXPECT_EQ(q.log_std(), p.log_std());
  EXPECT_EQ(q.metadata().at("layout_version"), "3");
  EXPECT_EQ(q.layout().version(), 3);
  EXPECT_EQ(q.action_rule(), p.action_rule());
  EXPECT_EQ(q.metadata().at("action_rule"), "default_offset");
  EXPECT_EQ(q.metadata().at("hidden"), "32,16");
  // the header is padded to 8 bytes and the data follows it exactly
  const auto b = bytes_of(path);
  std::uint64_t n = 0;
  std::memcpy(&n, b.data(), 8);
  EXPECT_EQ(n % 8, 0u);
  std::size_t floats = 0;
  for (const auto& [name, t] : q.to_safetensors().tensors) floats += t.numel();
  EXPECT_EQ(b.size(), 8 + n + 4 * floats);
  fs::remove(path);
}

// A committed policy of an older layout (2: no arm references) loads and keeps its own table.
TEST(PolicyFile, AnOlderLayoutLoadsWithItsOwnTable) {
  const sc::Policy p = random_policy(5, {32, 16}, 2);
  const std::string path = temp_path("layout2.safetensors");
  p.to_safetensors().write(path);
  const sc::Policy q = sc::Policy::load(path);
  EXPECT_EQ(q.metadata().at("layout_version"), "2");
  EXPECT_EQ(q.layout().version(), 2);
  EXPECT_EQ(q.obs_dim(), 172);
  EXPECT_EQ(q.layout().dim(), 172u);
  EXPECT_FALSE(q.layout().has(sc::Segment::kArmCommand));
  sc::SafeTensors f = p.to_safetensors();
  f.metadata["layout_version"] = "3";  // a layout-2 network claiming layout 3: its inputs do not fit
  f.write(path);
  EXPECT_NE(load_error(path).find("obs_dim 172 does not match layout 3 (200)"), std::string::npos) << load_error(path);
  fs::remove(path);
}

TEST(PolicyFile, MlpMatchesAHandComputation) {
  const sc::Policy p = random_policy(2, {8});
  const auto dim = static_cast<std::size_t>(p.obs_dim());
  std::mt19937_64 rng(3);
  std::normal_distribution<float> n(0.0f, 2.0f);
  std::vector<float> obs(dim), act(29);
  for (auto& v : obs) v = n(rng);
  p.act(obs, act);
  // by hand, in double
  std::vector<double> x(dim), h(8);
  for (std::size_t i = 0; i < dim; ++i) x[i] = std::clamp((obs[i] - p.mean()[i]) / p.stddev()[i], -10.0f, 10.0f);
  const auto& l0 = p.actor().layers()[0];
  const auto& l1 = p.actor().layers()[1];
  for (int r = 0; r < 8; ++r) {
    double s = l0.bias[r];
    for (int c = 0; c < static_cast<int>(dim); ++c)
      s += static_cast<double>(l0.weight(r, c)) * x[static_cast<std::size_t>(c)];
    h[static_cast<std::size_t>(r)] = s > 0 ? s : std::expm1(s);
  }
  for (int r = 0; r < 29; ++r) {
    double s = l1.bias[r];
    for (int c = 0; c < 8; ++c) s += static_cast<double>(l1.weight(r, c)) * h[static_cast<std::size_t>(c)];
    EXPECT_NEAR(act[static_cast<std::size_t>(r)], s, 1e-4) << "action " << r;
  }
}

TEST(PolicyFile, BadFilesAreNamedWithTheirFault) {
  const sc::Policy p = random_policy(4);
  const std::string path = temp_path("bad.safetensors");
  const std::vector<std::uint8_t> good = p.to_safetensors().serialize();

  write_bytes(path, {1, 2, 3});
  EXPECT_NE(load_error(path).find("no header length"), std::string::npos) << load_error(path);
  auto b = good;
  b.resize(b.size() - 100);  // truncated data
  write_bytes(path, b);
  EXPECT_NE(load_error(path).find("do not fit"), std::string::npos) << load_error(path);
  b = good;
  b[8] = 'x';  // the JSON header broken
  write_bytes(path, b);
  EXPECT_NE(load_error(path).find("not JSON"), std::string::npos) << load_error(path);
  b = good;
  std::memset(b.data(), 0xff, 8);  // absurd header length
  write_bytes(path, b);
  EXPECT_NE(load_error(path).find("header length"), std::string::npos) << load_error(path);

  sc::SafeTensors f = p.to_safetensors();
  f.metadata["layout_version"] = "7";
  f.write(path);
  EXPECT_NE(load_error(path).find("layout version 7"), std::string::npos) << load_error(path);
  f = p.to_safetensors();
  f.tensors["actor.1.weight"].data[5] = std::nanf("");
  f.write(path);
  EXPECT_NE(load_error(path).find("'actor.1.weight' holds a non-finite"), std::string::npos) << load_error(path);
  f = p.to_safetensors();
  f.tensors.erase("normalizer.std");
  f.write(path);
  EXPECT_NE(load_error(path).find("no tensor 'normalizer.std'"), std::string::npos) << load_error(path);
  f = p.to_safetensors();
  f.metadata["obs_dim"] = "160";
  f.write(path);
  EXPECT_NE(load_error(path).find("obs_dim 160"), std::string::npos) << load_error(path);
  f = p.to_safetensors();
  f.metadata["action_rule"] = "torque";
  f.write(path);
  EXPECT_NE(load_error(path).find("'action_rule' is 'torque'"), std::string::npos) << load_error(path);
  f = p.to_safetensors();  // trained with other gains than this build's G1 table: refused
  f.metadata["kp"] = "40" + f.metadata["kp"].substr(f.metadata["kp"].find(','));
  f.write(path);
  EXPECT_NE(load_error(path).find("metadata 'kp'"), std::string::npos) << load_error(path);
  f = p.to_safetensors();
  f.metadata["hidden"] = "32,17";
  f.write(path);
  EXPECT_NE(load_error(path).find("'actor.1.weight' has shape [16,32], expected [17,32]"), std::string::npos)
      << load_error(path);
  EXPECT_NE(load_error(path).find(path), std::string::npos);
  EXPECT_NE(load_error(temp_path("missing")).find("cannot open"), std::string::npos);
  fs::remove(path);
}

TEST(RunningNormalizer, MatchesTheTwoPassStatistics) {
  std::mt19937_64 rng(5);
  std::normal_distribution<float> n(3.0f, 2.0f);
  sc::RunningNormalizer norm(2);
  std::vector<float> all;
  for (int batch = 0; batch < 7; ++batch) {
    std::vector<float> x(2 * static_cast<std::size_t>(10 + batch));
    for (std::size_t i = 0; i < x.size(); ++i) x[i] = i % 2 ? n(rng) : 5.0f * n(rng);
    norm.update(x, x.size() / 2);
    all.insert(all.end(), x.begin(), x.end());
  }
  for (int d = 0; d < 2; ++d) {
    double mean = 0, var = 0;
    const std::size_t rows = all.size() / 2;
    for (std::size_t r = 0; r < rows; ++r) mean += all[2 * r + static_cast<std::size_t>(d)];
    mean /= static_cast<double>(rows);
    for (std::size_t r = 0; r < rows; ++r) var += std::pow(all[2 * r + static_cast<std::size_t>(d)] - mean, 2);
    var /= static_cast<double>(rows);
    EXPECT_NEAR(norm.mean()[static_cast<std::size_t>(d)], mean, 1e-4);
    EXPECT_NEAR(norm.stddev()[static_cast<std::size_t>(d)], std::sqrt(var), 1e-4);
  }
  sc::RunningNormalizer copy(2);
  copy.set_state(norm.state());
  EXPECT_EQ(copy.mean(), norm.mean());
  EXPECT_EQ(copy.stddev(), norm.stddev());
}

// Found through tests/fuzz/fuzz_policy.cpp's shape check: a shape whose element product wraps past
// 2^64 (here 4 x 2^62 = 0) parsed as a tensor whose shape says 2^64 elements and whose data holds none;
// a shape given as a number instead of a list parsed as a one-dimensional shape.
TEST(SafeTensors, RefusesAShapeWhoseProductWrapsOrIsNotAList) {
  auto file = [](const std::string& header, std::size_t data_bytes) {
    std::vector<std::uint8_t> b(8 + header.size() + data_bytes, 0);
    const std::uint64_t n = header.size();
    std::memcpy(b.data(), &n, 8);
    std::memcpy(b.data() + 8, header.data(), header.size());
    return b;
  };
  auto error = [](const std::vector<std::uint8_t>& b) {
    try {
      sc::SafeTensors::parse(b, "fuzz.safetensors");
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string wrap =
      error(file(R"({"t":{"dtype":"F32","shape":[4,4611686018427387904],"data_offsets":[0,0]}})", 4));
  EXPECT_NE(wrap.find("fuzz.safetensors: tensor 't' is larger than the file"), std::string::npos) << wrap;
  const std::string scalar = error(file(R"({"t":{"dtype":"F32","shape":7,"data_offsets":[0,28]}})", 28));
  EXPECT_NE(scalar.find("fuzz.safetensors: tensor 't' has a bad shape 7 (not a list)"), std::string::npos) << scalar;
  // a zero dimension anywhere is an empty tensor, whatever the others say
  const sc::SafeTensors empty = sc::SafeTensors::parse(
      file(R"({"t":{"dtype":"F32","shape":[0,4611686018427387904],"data_offsets":[0,0]}})", 0), "fuzz.safetensors");
  ASSERT_EQ(empty.tensors.count("t"), 1u);
  EXPECT_EQ(empty.tensors.at("t").numel(), 0u);
}
