// `scenebot reconstruct MOTION -o DIR`: hindsight scene reconstruction. Human inputs are
// retargeted to the G1 first; G1 inputs are resampled to 50 Hz.
#include <cstdio>
#include <memory>

#include "commands.hpp"
#include "scenebot/motion/resample.hpp"
#include "scenebot/retarget/motion_io.hpp"
#include "scenebot/retarget/retargeter.hpp"
#include "scenebot/robot/g1.hpp"
#include "scenebot/scene/scene.hpp"
#include "scenebot/sim/mujoco.hpp"

namespace {

struct ReconstructArgs {
  std::string input;
  std::string output;
  std::string format;
  std::string config;
  double input_fps = 0.0;
};

int run_reconstruct(const ReconstructArgs& a) {
  namespace sc = scenebot::scene;
  const sc::SceneConfig config = a.config.empty() ? sc::SceneConfig{} : sc::load_scene_config(a.config);
  const auto model = scenebot::sim::load_model(scenebot::robot::g1::asset_path("g1.xml"));
  const auto in = scenebot::retarget::load_motion(a.input, a.format, a.input_fps);
  const scenebot::motion::RobotMotion robot = scenebot::retarget::to_robot_motion(in, model.get());
  const sc::Reconstruction r = sc::reconstruct(model.get(), robot, config);
  const auto files = sc::export_scene(r, robot, a.output, config);
  const sc::Feasibility feas = sc::check_feasibility(model.get(), robot, r);

  std::printf("%s -> %s/\n", a.input.c_str(), a.output.c_str());
  std::printf("  motion        %d frames at %.0f Hz (%.2f s)%s\n", r.frames, r.fps, (r.frames - 1) / r.fps,
              in.human ? ", retargeted from human motion" : "");
  std::printf("  contacts      ");
  for (int l = 0; l < sc::kNumLinks; ++l) {
    int terrain = 0, object = 0, pruned = 0;
    for (const auto& e : r.edges) {
      if (e.link != l) continue;
      if (e.pruned) {
        ++pruned;
      } else {
        (e.scene == sc::kTerrain ? terrain : object) += 1;
      }
    }
    std::printf("%s%s %d terrain / %d object%s", l ? ", " : "", sc::link_name(l), terrain, object,
                pruned ? (" (" + std::to_string(pruned) + " pruned)").c_str() : "");
  }
  std::printf("\n  terrain       %zu box(es)", r.terrain.size());
  for (const auto& b : r.terrain) {
    std::printf("; %.2f x %.2f m, top %.3f m%s", b.max.x() - b.min.x(), b.max.y() - b.min.y(), b.top_m, b.seat ? " (seat)" : "");
  }
  if (r.object) {
    std::printf("\n  object        box %.2f x %.2f x %.2f m, %.1f kg, held %.2f-%.2f s", r.object->size_m.x(),
                r.object->size_m.y(), r.object->size_m.z(), r.object->mass_kg, r.object->grasp_begin / r.fps,
                r.object->grasp_end / r.fps);
  } else {
    std::printf("\n  object        none");
  }
  std::printf("\n  feasibility   planted feet within %.1f mm of their support, deepest intrusion %.1f mm%s\n",
              feas.max_support_residual_m * 1000, feas.max_penetration_m * 1000,
              feas.worst_frame >= 0 ? (" (" + feas.worst_link + " at " + std::to_string(feas.worst_frame / r.fps) + " s)").c_str() : "");
  std::printf("  speed         %.4f s for %.2f s of motion (%.0fx real time)\n", r.seconds, (r.frames - 1) / r.fps,
              (r.frames - 1) / r.fps / std::max(r.seconds, 1e-9));
  for (const auto& f : files) std::printf("  wrote         %s\n", f.c_str());
  return 0;
}

}  // namespace

namespace scenebot::cli {

void add_reconstruct_command(CLI::App& app, int& exit_code) {
  auto a = std::make_shared<ReconstructArgs>();
  auto* cmd = app.add_subcommand("reconstruct", "infer the terrain and objects a motion touched (hindsight scene reconstruction)");
  cmd->add_option("motion", a->input, "BVH, holosoma joint .npy, OMOMO .pt, G1 .csv or .npz")->required()->check(CLI::ExistingFile);
  cmd->add_option("-o,--output", a->output, "output folder (scene.xml, labels.csv, graph.json, pictures)")->required();
  cmd->add_option("--format", a->format, "input format, when the extension does not tell")
      ->check(CLI::IsMember({"bvh", "csv", "npz", "npy", "pt"}));
  cmd->add_option("--input-fps", a->input_fps, "input frame rate (G1 CSV: 30, holosoma npy: 120, OMOMO: 30)")
      ->check(CLI::Range(1.0, 1000.0));
  cmd->add_option("--config", a->config, "YAML file with a `scene:` section of thresholds")->check(CLI::ExistingFile);
  cmd->callback([a, &exit_code] { exit_code = run_reconstruct(*a); });
}

}  // namespace scenebot::cli
