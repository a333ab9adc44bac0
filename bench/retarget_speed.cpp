// Retargeting speed on one thread: frames per second of `Retargeter::retarget` on real clips,
// beside a baseline measured in the same run: the bare MuJoCo work one Gauss-Newton iteration
// needs (kinematics, com positions and the 14 body Jacobians), so "iterations per frame" shows
// how much of the time is the solver's own. GMR reports 35-70 frames/s; the goal is >= 1000.
#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>

#include "scenebot/core/data.hpp"
#include "scenebot/motion/formats.hpp"
#include "scenebot/retarget/retargeter.hpp"
#include "scenebot/robot/g1.hpp"
#include "scenebot/sim/mujoco.hpp"
#include "report.hpp"

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// One IK iteration's MuJoCo work: forward kinematics plus 14 point Jacobians.
double baseline_iterations_per_s(const mjModel* m, int n) {
  auto d = scenebot::sim::make_data(m);
  std::vector<mjtNum> jacp(3 * static_cast<std::size_t>(m->nv)), jacr(jacp.size());
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < n; ++i) {
    d->qpos[7] = 0.001 * (i % 100);
    mj_kinematics(m, d.get());
    mj_comPos(m, d.get());
    for (int b = 1; b <= 14; ++b) mj_jacBody(m, d.get(), jacp.data(), jacr.data(), b);
  }
  return n / seconds_since(t0);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"scenebot-bench-retarget: retargeted frames per second on one thread"};
  int repeats = 3;
  app.add_option("--repeats", repeats, "runs per clip (best is reported)")->check(CLI::Range(1, 100));
  CLI11_PARSE(app, argc, argv);
  auto model = scenebot::sim::load_model(scenebot::robot::g1::asset_path("g1.xml"));
  const double base = baseline_iterations_per_s(model.get(), 20000);
  std::printf("baseline: %.0f bare IK iterations/s (kinematics + 14 Jacobians)\n\n", base);
  std::printf("| clip | input | frames out | best s | frames/s | x GMR (70/s) | baseline iterations per frame |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  struct Clip {
    const char* name;
    const char* path;
  };
  const Clip clips[] = {{"LAFAN1 walk excerpt", "lafan1_bvh/walk1_subject1_excerpt18.bvh"},
                        {"holosoma climb", "holosoma/climb/mocap_climb_seq_1/mocap_climb_seq_1_joint_positions_f0-2422.npy"},
                        {"OMOMO sub3 box", "holosoma/omomo/sub3_largebox_003.pt"}};
  int measured = 0;
  for (const Clip& c : clips) {
    const auto path = scenebot::data::shared_data_file(c.path);
    if (!path) {
      std::printf("| %s | missing (set SCENEBOT_DATA) | | | | | |\n", c.name);
      continue;
    }
    scenebot::motion::HumanMotion human;
    const std::string p = *path;
    if (p.ends_with(".bvh")) human = scenebot::motion::bvh_to_human(scenebot::motion::read_bvh(p));
    if (p.ends_with(".npy")) human = scenebot::motion::read_holosoma_npy(p);
    if (p.ends_with(".pt")) human = scenebot::motion::read_omomo_pt(p);
    scenebot::retarget::Retargeter retargeter(model.get());
    double best = 1e9;
    int frames = 0;
    for (int r = 0; r < repeats; ++r) {
      const auto t0 = std::chrono::steady_clock::now();
      frames = retargeter.retarget(human).num_frames();
      best = std::min(best, seconds_since(t0));
    }
    const double fps = frames / best;
    scenebot::bench::report_ratio("retarget", std::string("time per frame in bare IK iterations, ") + c.name, base / fps, "bare IK iterations");
    std::printf("| %s | %d frames @ %.0f Hz | %d | %.3f | %.0f | %.0fx | %.1f |\n", c.name, human.num_frames(), human.fps,
                frames, best, fps, fps / 70.0, base / fps);
    ++measured;
  }
  return measured > 0 ? 0 : 1;
}
