// Terrain representation cost: the G1 standing (hold PD) on a 0.2 m plateau expressed as static
// boxes, as a heightfield of the same shape, and on a plain floor, in the same run. DESIGN.md
// measured boxes ~3x faster than a heightfield in MuJoCo 2.2, which is why reconstruction exports
// boxes.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <cstdint>
#include <sstream>

#include <unistd.h>
#include <cmath>

#include "scenebot/robot/g1.hpp"
#include "scenebot/sim/mujoco.hpp"
#include "report.hpp"

namespace {

namespace fs = std::filesystem;
namespace g1 = scenebot::robot::g1;

std::string g1_without_keyframe() {
  std::ifstream in(g1::asset_path("g1.xml"));
  std::stringstream ss;
  ss << in.rdbuf();
  std::string xml = ss.str();
  const auto a = xml.find("<keyframe>"), b = xml.find("</keyframe>");
  if (a != std::string::npos && b != std::string::npos) xml.erase(a, b + 11 - a);
  return xml;
}

// The robot stands on terrain 0.2 m high around the origin: `terrain` is the MJCF for it.
double steps_per_s(const fs::path& dir, const std::string& name, const std::string& assets, const std::string& terrain,
                   double ground_z, int steps) {
  const fs::path file = dir / (name + ".xml");
  std::ofstream(file) << "<mujoco><include file=\"g1.xml\"/><asset>" << assets << "</asset><worldbody>"
                      << "<geom name=\"floor\" type=\"plane\" size=\"0 0 0.05\"/>" << terrain << "</worldbody></mujoco>";
  auto m = scenebot::sim::load_model(file.string());
  auto d = scenebot::sim::make_data(m.get(), nullptr);
  auto stand = [&] {
    mj_resetData(m.get(), d.get());
    d->qpos[2] = 0.7842 + ground_z;
    d->qpos[3] = 1;
    for (std::size_t j = 0; j < g1::kNumJoints; ++j) d->qpos[7 + j] = g1::kJoints[j].default_rad;
  };
  stand();
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 0; k < steps; ++k) {
    for (std::size_t j = 0; j < g1::kNumJoints; ++j) {
      d->ctrl[j] = g1::kJoints[j].hold_kp * (g1::kJoints[j].default_rad - d->qpos[7 + j]) - g1::kJoints[j].hold_kd * d->qvel[6 + j];
    }
    mj_step(m.get(), d.get());
    if (k % 400 == 399) stand();  // plain PD slowly tips over: keep measuring the standing case
  }
  return steps / std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

int main() {
  const fs::path dir = fs::temp_directory_path() / ("scenebot_terrain_bench_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "g1.xml") << g1_without_keyframe();
  // a 2 x 2 m plateau, 0.2 m high, centred on the robot
  const std::string boxes = "<geom name=\"terrain_0\" type=\"box\" pos=\"0 0 0.1\" size=\"1 1 0.1\"/>";
  // the same plateau as a 4 x 4 m heightfield with 5 cm cells: 0.2 m inside |x|,|y| < 1, 0 outside,
  // in MuJoCo 2.2's binary heightfield file (int32 nrow, int32 ncol, float32 data row by row)
  const std::int32_t n = 81;
  {
    std::ofstream bin(dir / "plateau.bin", std::ios::binary);
    bin.write(reinterpret_cast<const char*>(&n), 4);
    bin.write(reinterpret_cast<const char*>(&n), 4);
    for (int r = 0; r < n; ++r) {
      for (int c = 0; c < n; ++c) {
        const double x = -2.0 + 4.0 * c / (n - 1), y = -2.0 + 4.0 * r / (n - 1);
        const float v = (std::abs(x) < 1.0 && std::abs(y) < 1.0) ? 1.0f : 0.0f;
        bin.write(reinterpret_cast<const char*>(&v), 4);
      }
    }
  }
  const std::string hfield_asset = "<hfield name=\"plateau\" file=\"plateau.bin\" size=\"2 2 0.2 0.05\"/>";
  const std::string hfield = "<geom name=\"terrain_hfield\" type=\"hfield\" hfield=\"plateau\"/>";
  const int steps = 8000;
  const double floor_rate = steps_per_s(dir, "floor", "", "", 0.0, steps);
  const double box_rate = steps_per_s(dir, "boxes", "", boxes, 0.2, steps);
  const double hfield_rate = steps_per_s(dir, "hfield", hfield_asset, hfield, 0.2, steps);
  std::printf("| terrain | mj_step/s | vs heightfield |\n|---|---|---|\n");
  std::printf("| plain floor | %.0f | %.2fx |\n", floor_rate, floor_rate / hfield_rate);
  std::printf("| plateau as a static box | %.0f | %.2fx |\n", box_rate, box_rate / hfield_rate);
  std::printf("| plateau as a heightfield (81 x 81) | %.0f | 1.00x |\n", hfield_rate);
  scenebot::bench::report_ratio("terrain", "mj_step/s, plateau as a static box vs as a heightfield", box_rate / hfield_rate, "the same plateau as a heightfield", 1.0);
  fs::remove_all(dir);
  return 0;
}
