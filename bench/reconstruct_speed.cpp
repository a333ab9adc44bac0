// Scene reconstruction speed: reconstruction time against clip duration (goal >= 1000x real
// time without rendering), beside a baseline measured in the same run: one forward-kinematics
// pass over the clip, the floor any reconstruction from a G1 motion pays.
#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>

#include "scenebot/core/data.hpp"
#include "scenebot/motion/formats.hpp"
#include "scenebot/retarget/retargeter.hpp"
#include "scenebot/robot/g1.hpp"
#include "scenebot/scene/scene.hpp"
#include "scenebot/sim/motion_kinematics.hpp"
#include "scenebot/sim/mujoco.hpp"
#include "report.hpp"

int main(int argc, char** argv) {
  CLI::App app{"scenebot-bench-reconstruct: hindsight scene reconstruction speed"};
  int repeats = 5;
  app.add_option("--repeats", repeats, "runs per clip (best is reported)")->check(CLI::Range(1, 100));
  CLI11_PARSE(app, argc, argv);
  auto model = scenebot::sim::load_model(scenebot::robot::g1::asset_path("g1.xml"));
  struct Clip {
    const char* name;
    const char* path;
  };
  const Clip clips[] = {{"holosoma climb (retargeted)", "holosoma/climb/mocap_climb_seq_1/mocap_climb_seq_1_joint_positions_f0-2422.npy"},
                        {"OMOMO sub3 G1 box carry", "holosoma/g1_wbt_npz/sub3_largebox_003_mj_w_obj.npz"},
                        {"LAFAN1 walk1 subject1 (G1 CSV)", "g1_lafan1_csv/walk1_subject1.csv"}};
  std::printf("| clip | duration s | reconstruct ms | x real time | FK pass ms | reconstruct / FK |\n|---|---|---|---|---|---|\n");
  int measured = 0;
  for (const Clip& c : clips) {
    const auto path = scenebot::data::shared_data_file(c.path);
    if (!path) {
      std::printf("| %s | missing (set SCENEBOT_DATA) | | | | |\n", c.name);
      continue;
    }
    scenebot::motion::RobotMotion motion;
    const std::string p = *path;
    if (p.ends_with(".npy")) {
      scenebot::retarget::Retargeter retargeter(model.get());
      motion = retargeter.retarget(scenebot::motion::read_holosoma_npy(p));
    } else if (p.ends_with(".npz")) {
      motion = scenebot::motion::read_motion_npz(p);
    } else {
      motion = scenebot::motion::read_g1_csv(p, 30.0);
    }
    double best = 1e9, fk = 1e9;
    for (int r = 0; r < repeats; ++r) {
      auto t0 = std::chrono::steady_clock::now();
      const auto scene = scenebot::scene::reconstruct(model.get(), motion);
      best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      t0 = std::chrono::steady_clock::now();
      const auto bodies = scenebot::sim::forward_kinematics(model.get(), motion);
      fk = std::min(fk, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
    const double duration = motion.duration_s();
    scenebot::bench::report_ratio("reconstruct", std::string("reconstruction time vs one forward-kinematics pass, ") + c.name, best / fk,
                                  "forward kinematics of the clip");
    std::printf("| %s | %.1f | %.2f | %.0fx | %.2f | %.1fx |\n", c.name, duration, best * 1000, duration / best, fk * 1000,
                best / fk);
    ++measured;
  }
  return measured > 0 ? 0 : 1;
}
