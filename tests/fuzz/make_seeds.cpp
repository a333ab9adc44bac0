// Writes the binary seed inputs of tests/fuzz/corpus with the project's own writers, so every seed is
// a file SceneBot itself produces (or receives): npy arrays of each supported dtype and holosoma's
// joint positions, npz motions in both layouts and an object track, a small policy file, and wire
// samples of every type (LowCmd_ as scenebot-robot seals it, LowState_ sealed, the rest filled).
//   build/bin/tests/scenebot-fuzz-seeds tests/fuzz/corpus
// (built on request: cmake --build build --target scenebot-fuzz-seeds). Text seeds (BVH, CSV, YAML,
// scene folders) and the OMOMO .pt seeds are made by hand from the repository's examples
// (tests/fuzz/corpus/README.md).
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <tuple>
#include <vector>

#include "scenebot/control/policy.hpp"
#include "scenebot/motion/formats.hpp"
#include "scenebot/msg/all_types.hpp"
#include "scenebot/robot/crc.hpp"
#include "scenebot/robot_service/wire.hpp"
#include "wire_codecs.hpp"

namespace {

namespace fs = std::filesystem;
namespace sm = scenebot::motion;
namespace sc = scenebot::control;

void write_bytes(const fs::path& path, const std::vector<std::uint8_t>& bytes) {
  fs::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  if (!out) throw std::runtime_error(path.string() + ": write failed");
}

sm::NpyArray array(std::string dtype, std::vector<std::size_t> shape, std::vector<double> data) {
  sm::NpyArray a;
  a.dtype = std::move(dtype);
  a.shape = std::move(shape);
  a.data = std::move(data);
  if (a.dtype == "<f4") {
    for (double& v : a.data) v = static_cast<float>(v);  // float32 holds only what a float holds
  }
  return a;
}

void npy_seeds(const fs::path& dir) {
  write_bytes(dir / "f4_2x3.npy", sm::encode_npy(array("<f4", {2, 3}, {0, 0.5, -1, 2, 1e-3, 3})));
  write_bytes(dir / "f8_scalar.npy", sm::encode_npy(array("<f8", {}, {50.0})));
  write_bytes(dir / "i4_i8_u1.npy", sm::encode_npy(array("<i4", {3}, {-7, 0, 2147483647})));
  write_bytes(dir / "i8_empty.npy", sm::encode_npy(array("<i8", {0, 4}, {})));
  write_bytes(dir / "u1_b1.npy", sm::encode_npy(array("|b1", {2, 2}, {0, 1, 1, 0})));
  sm::NpyArray names;
  names.dtype = "<U12";
  names.shape = {2};
  names.strings = {"pelvis", "torso_link"};
  write_bytes(dir / "unicode_names.npy", sm::encode_npy(names));
  // holosoma joint positions: 2 frames x 53 joints x 3, float32
  std::vector<double> xyz;
  for (int f = 0; f < 2; ++f) {
    for (int j = 0; j < 53; ++j) {
      for (int k = 0; k < 3; ++k) xyz.push_back(0.01 * j + 0.1 * k + 0.02 * f);
    }
  }
  write_bytes(dir / "holosoma_2x53x3.npy", sm::encode_npy(array("<f4", {2, 53, 3}, xyz)));
}

sm::RobotMotion two_frames() {
  sm::RobotMotion m;
  m.fps = 50;
  for (int f = 0; f < 2; ++f) {
    m.root_pos_w.emplace_back(0.01 * f, 0, 0.79);
    m.root_quat_w.push_back(Eigen::Quaterniond::Identity());
    m.joint_pos.push_back(sm::JointVector::Constant(0.1 * f));
  }
  return m;
}

void npz_seeds(const fs::path& dir) {
  fs::create_directories(dir);
  const sm::RobotMotion m = two_frames();
  sm::BodyTrajectories b;
  b.body_names = {"pelvis", "torso_link"};
  for (int f = 0; f < m.num_frames(); ++f) {
    b.pos_w.push_back({m.root_pos_w[static_cast<std::size_t>(f)], Eigen::Vector3d(0, 0, 1.0)});
    b.quat_w.push_back({Eigen::Quaterniond::Identity(), Eigen::Quaterniond::Identity()});
    b.lin_vel_w.push_back({Eigen::Vector3d(0.5, 0, 0), Eigen::Vector3d(0.5, 0, 0)});
    b.ang_vel_w.push_back({Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()});
    b.joint_vel.push_back(sm::JointVector::Constant(5.0));
  }
  sm::write_motion_npz(m, b, (dir / "beyondmimic_2_frames.npz").string());

  std::vector<double> jp;  // holosoma: root xyz, quat wxyz, 29 joints
  for (int f = 0; f < 2; ++f) {
    for (double v : {0.01 * f, 0.0, 0.79, 1.0, 0.0, 0.0, 0.0}) jp.push_back(v);
    for (int j = 0; j < 29; ++j) jp.push_back(0.1 * f);
  }
  sm::write_npz({{"fps", array("<f8", {}, {50})}, {"joint_pos", array("<f4", {2, 36}, jp)}},
                (dir / "holosoma_2_frames.npz").string());
  sm::write_npz({{"fps", array("<i8", {1}, {30})},
                 {"object_pos_w", array("<f4", {2, 3}, {0.5, 0, 0.3, 0.5, 0, 0.5})},
                 {"object_quat_w", array("<f4", {2, 4}, {1, 0, 0, 0, 1, 0, 0, 0})}},
                (dir / "object_2_frames.npz").string());
}

void policy_seeds(const fs::path& dir) {
  for (const bool local : {false, true}) {
    sc::Ablation ablation;
    ablation.local = local;
    const auto obs = static_cast<Eigen::Index>(sc::Layout(ablation).dim());
    constexpr Eigen::Index kHidden = 2, kAct = 29;
    std::vector<sc::Mlp::Layer> layers(2);
    layers[0].weight = sc::Mlp::Matrix::Constant(kHidden, obs, 0.01f);
    layers[0].bias = Eigen::VectorXf::Constant(kHidden, 0.1f);
    layers[1].weight = sc::Mlp::Matrix::Constant(kAct, kHidden, -0.02f);
    layers[1].bias = Eigen::VectorXf::Zero(kAct);
    sc::Policy p(ablation, std::vector<float>(static_cast<std::size_t>(obs), 0.0f),
                 std::vector<float>(static_cast<std::size_t>(obs), 1.0f), sc::Mlp(std::move(layers)),
                 std::vector<float>(kAct, -1.0f));
    p.metadata()["policy_version"] = "3";
    p.metadata()["iteration"] = "12";
    write_bytes(dir / (local ? "policy_local_hidden2.safetensors" : "policy_hidden2.safetensors"),
                p.to_safetensors().serialize());
  }
}

template <class T>
void wire_seed(const fs::path& dir, std::uint8_t index, const T& message) {
  std::vector<std::uint8_t> bytes{index};
  const std::vector<std::uint8_t> payload =
      scenebot::fuzz::encode_fastdds(dds_type_ops(static_cast<const T*>(nullptr)), &message);
  bytes.insert(bytes.end(), payload.begin(), payload.end());
  std::string name = T::kTypeName;
  name = name.substr(name.rfind(':') + 1);
  write_bytes(dir / (name + "le.cdr"), bytes);
}

using WireTypes = scenebot::msg::WireTypeList<std::tuple>;

template <std::size_t... I>
void wire_seeds(const fs::path& dir, std::index_sequence<I...>) {
  (
      [&] {
        using T = std::tuple_element_t<I, WireTypes>;
        T m{};
        if constexpr (std::is_same_v<T, unitree_hg::msg::LowCmd>) {
          scenebot::robot_service::JointCommand c;
          for (std::size_t j = 0; j < c.q.size(); ++j) {
            c.q[j] = 0.1f * static_cast<float>(j);
            c.kp[j] = 60.0f;
            c.kd[j] = 1.5f;
          }
          m = scenebot::robot_service::make_low_cmd(c, 5);
        } else if constexpr (std::is_same_v<T, unitree_hg::msg::LowState>) {
          fill_sample(m, 11);
          scenebot::robot::seal(m);
        } else {
          fill_sample(m, 3);
        }
        wire_seed(dir, static_cast<std::uint8_t>(I), m);
      }(),
      ...);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s CORPUS_DIR   (tests/fuzz/corpus)\n", argv[0]);
    return 2;
  }
  const fs::path root(argv[1]);
  npy_seeds(root / "npy");
  npz_seeds(root / "npz");
  policy_seeds(root / "policy");
  wire_seeds(root / "wire", std::make_index_sequence<std::tuple_size_v<WireTypes>>{});
  std::printf("seeds written under %s\n", root.c_str());
  return 0;
}
