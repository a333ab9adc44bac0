// libFuzzer target for a scene folder as `scenebot reconstruct` writes it and the simulator and the
// trainer read it back: scene.xml (MJCF including g1.xml; sim::SimRobot loads it and checks it is our
// G1), labels.csv (motion::read_labels_csv) and object_trajectory.csv (sim::ObjectTrajectory::read_csv,
// the magic force's reference). Input: the three files, separated by "\n====\n"
// (fuzz_support.hpp); g1.xml is the repository's, without its keyframe (as scene_export.cpp writes it).
//
// Contract: each reader either succeeds or throws std::runtime_error / std::invalid_argument naming the
// file. What read_labels_csv returns holds only 0 and 1; what ObjectTrajectory::read_csv returns has a
// positive finite frame rate and finite unit quaternions and positions (ObjectAssist relies on both).
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>

#include "fuzz_support.hpp"
#include "scenebot/motion/label_track.hpp"
#include "scenebot/rl/rollout.hpp"
#include "scenebot/robot/g1.hpp"
#include "scenebot/sim/object_assist.hpp"
#include "scenebot/sim/sim_robot.hpp"

namespace {

using scenebot::fuzz::finding;

template <class F>
void expect_named_error_only(const std::string& path, F&& read) {
  try {
    read();
  } catch (const std::runtime_error& e) {
    scenebot::fuzz::note_refusal(e);
    if (std::string_view(e.what()).find(path) == std::string_view::npos) finding(std::string("error without the file name: ") + e.what());
  } catch (const std::invalid_argument& e) {
    scenebot::fuzz::note_refusal(e);
    if (std::string_view(e.what()).find(path) == std::string_view::npos) finding(std::string("error without the file name: ") + e.what());
  }
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  std::ifstream in(scenebot::robot::g1::asset_path("g1.xml"));
  std::stringstream g1;
  g1 << in.rdbuf();
  std::string xml = g1.str();
  if (xml.empty()) finding(scenebot::robot::g1::asset_path("g1.xml") + ": cannot read");
  // as scene_export.cpp writes it: without its keyframe (the scene declares robot and object's)
  const auto a = xml.find("<keyframe>"), b = xml.find("</keyframe>");
  if (a != std::string::npos && b != std::string::npos) xml.erase(a, b + std::string("</keyframe>").size() - a);
  std::filesystem::create_directories(scenebot::fuzz::scratch_dir() / "scene");
  scenebot::fuzz::write_scratch("scene/g1.xml", xml);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto parts = scenebot::fuzz::split_parts(std::string_view(reinterpret_cast<const char*>(data), size), 3);
  const std::string dir = (scenebot::fuzz::scratch_dir() / "scene").string();
  const std::string xml = scenebot::fuzz::write_scratch("scene/scene.xml", parts[0]);
  const std::string labels = scenebot::fuzz::write_scratch("scene/labels.csv", parts.size() > 1 ? parts[1] : "");
  const std::string trajectory = scenebot::fuzz::write_scratch("scene/object_trajectory.csv", parts.size() > 2 ? parts[2] : "");

  // MuJoCo compiles the G1 in about 0.1 s (1 s under ASan): load a scene.xml only when it changed, so
  // the inputs that mutate only the CSV files run at CSV speed.
  static std::string last_xml;
  if (last_xml.empty() || parts[0] != last_xml) {
    last_xml = std::string(parts[0]);
    expect_named_error_only(dir, [&] { scenebot::sim::SimRobot robot(dir); });
  }
  expect_named_error_only(labels, [&] {
    for (const auto& row : scenebot::motion::read_labels_csv(labels)) {
      for (const std::uint8_t v : row) {
        if (v > 1) finding("read_labels_csv returned a label " + std::to_string(v));
      }
    }
  });
  expect_named_error_only(trajectory, [&] {
    const auto t = scenebot::sim::ObjectTrajectory::read_csv(trajectory);
    if (!std::isfinite(t.fps) || !(t.fps > 0)) finding("ObjectTrajectory::read_csv returned fps " + std::to_string(t.fps));
    for (std::size_t f = 0; f < t.pos_w.size(); ++f) {
      const double n = t.quat_w[f].norm();
      if (!t.pos_w[f].allFinite() || !std::isfinite(n) || std::abs(n - 1.0) > 1e-6) {
        finding("ObjectTrajectory::read_csv returned frame " + std::to_string(f) + " with quaternion norm " + std::to_string(n));
      }
    }
  });
  return 0;
}
