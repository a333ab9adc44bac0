// `scenebot reconstruct MOTION -o DIR`: hindsight scene reconstruction. Human inputs are
// retargeted to the G1 first; G1 inputs are resampled to 50 Hz.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>

#include "commands.hpp"
#include "scenebot/motion/reference_file.hpp"
#include "scenebot/motion/resample.hpp"
#include "scenebot/retarget/motion_io.hpp"
#include "scenebot/retarget/retargeter.hpp"
#include "scenebot/robot/g1.hpp"
#include "scenebot/scene/reference_check.hpp"
#include "scenebot/scene/scene.hpp"
#include "scenebot/scene/truth.hpp"
#include "scenebot/sim/motion_kinematics.hpp"
#include "scenebot/sim/mujoco.hpp"

namespace {

struct ReconstructArgs {
  std::string input;
  std::string output;
  std::string format;
  std::string config;
  std::string truth;
  double input_fps = 0.0;
};

int run_reconstruct(const ReconstructArgs& a) {
  namespace sc = scenebot::scene;
  const sc::SceneConfig config = a.config.empty() ? sc::SceneConfig{} : sc::load_scene_config(a.config);
  const auto model = scenebot::sim::load_model(scenebot::robot::g1::asset_path("g1.xml"));
  const auto in = scenebot::retarget::load_motion(a.input, a.format, a.input_fps);
  // a human input is retargeted here (not through to_robot_motion) to know its scale: the true
  // scene of a capture is in the human's frame, scaled with it about the origin
  double scale = 1.0;
  scenebot::motion::RobotMotion robot;
  scenebot::retarget::RetargetReport report;
  if (in.human) {
    scenebot::retarget::Retargeter retargeter(model.get());
    robot = retargeter.retarget(*in.human, &report);
    scale = report.scale;
  } else {
    robot = scenebot::retarget::to_robot_motion(in, model.get());
  }
  const sc::Reconstruction r = sc::reconstruct(model.get(), robot, config);
  auto files = sc::export_scene(r, robot, a.output, config);
  {  // the folder's reference for scenebot-reference (which computes no kinematics): motion.csv + labels.csv
    namespace mo = scenebot::motion;
    mo::ReferenceClip reference;
    reference.clip = std::filesystem::path(a.input).stem().string();
    reference.source = {"motion.csv", r.fps, 0, 0, "labels.csv"};
    const auto bodies = scenebot::sim::forward_kinematics(model.get(), robot);
    reference.frames = scenebot::sim::reference_frames(robot, bodies, r.labels);
    files.push_back(mo::reference_file_beside((std::filesystem::path(a.output) / "motion.csv").string()));
    mo::write_reference_file(reference, files.back());
  }
  const sc::Feasibility feas = sc::check_feasibility(model.get(), robot, r);
  sc::ReferenceCheck reference = sc::check_reference(model.get(), robot, r.labels, sc::scene_geometry(r));
  sc::check_collisions(scenebot::sim::load_model((std::filesystem::path(a.output) / "scene.xml").string()).get(), robot,
                       r.labels, reference);
  files.push_back((std::filesystem::path(a.output) / "check.png").string());
  sc::write_check_plot(reference, std::filesystem::path(a.input).stem().string(), files.back());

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
    std::printf("; %.2f x %.2f m, top %.3f m%s", b.max.x() - b.min.x(), b.max.y() - b.min.y(), b.top_m,
                b.seat ? " (seat)" : "");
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
              feas.worst_frame >= 0
                  ? (" (" + feas.worst_link + " at " + std::to_string(feas.worst_frame / r.fps) + " s)").c_str()
                  : "");
  std::printf("  balance       %s\n", reference.summary().c_str());
  std::printf("  speed         %.4f s for %.2f s of motion (%.0fx real time)\n", r.seconds, (r.frames - 1) / r.fps,
              (r.frames - 1) / r.fps / std::max(r.seconds, 1e-9));
  for (const auto& e : r.edges) {
    if (e.pruned) {
      std::printf("  pruned        %s x %s %.2f-%.2f s: %s\n", sc::link_name(e.link),
                  e.scene == sc::kTerrain ? "terrain" : "object", e.begin / r.fps, e.end / r.fps,
                  e.prune_reason.c_str());
    }
  }
  if (!a.truth.empty()) {
    // the true boxes, scaled like the motion, against the plateaus: about the file's z = 0 and
    // about the floor the capture stood on (which the retarget put at the robot's z = 0)
    const double floor_m = in.human ? sc::capture_floor_height(sc::read_true_boxes(a.truth, 1.0),
                                                               report.planted_ankles_m, report.floor_ankle_m)
                                    : 0.0;
    const auto truth = sc::read_true_boxes(a.truth, scale);
    const auto on_floor = sc::score_terrain(r, sc::read_true_boxes(a.truth, scale, floor_m));
    std::printf(
        "  truth         %zu box(es) of %s at scale %.3f; the capture's floor %+.1f mm over the file's z = 0%s\n",
        truth.size(), a.truth.c_str(), scale, 1000 * floor_m,
        std::abs(floor_m) > 0.01 ? " (a floor the file does not hold: errors also given from the capture's floor)"
                                 : "");
    const auto scores = sc::score_terrain(r, truth);
    for (std::size_t i = 0; i < scores.size(); ++i) {
      const sc::BoxScore& s = scores[i];
      if (s.rebuilt < 0) {
        std::printf("    box top %.3f m (stood on %.1f s): not rebuilt\n", s.true_top_m, s.stood_s);
        continue;
      }
      std::printf("    box top %.3f m (stood on %.1f s): plateau %d, top error %+.1f mm", s.true_top_m, s.stood_s,
                  s.rebuilt, 1000 * s.top_error_m);
      if (std::abs(floor_m) > 0.01 && on_floor[i].rebuilt == s.rebuilt) {
        std::printf(" (%+.1f mm from the capture's floor)", 1000 * on_floor[i].top_error_m);
      }
      std::printf(", %.0f%% of the plateau on the box, %.0f%% of the box covered\n", 100 * s.precision,
                  100 * s.coverage);
    }
  }
  if (in.object && r.object) {
    // the input's true object, at the motion's frames (scaled like the motion)
    std::vector<Eigen::Vector3d> true_pos(static_cast<std::size_t>(r.frames));
    for (int f = 0; f < r.frames; ++f) {
      const long k =
          std::clamp<long>(std::lround(f / r.fps * in.object->fps), 0, static_cast<long>(in.object->pos_w.size()) - 1);
      true_pos[static_cast<std::size_t>(f)] = in.object->pos_w[static_cast<std::size_t>(k)] * scale;
    }
    const sc::ObjectScore s = sc::score_object(*r.object, true_pos);
    std::printf(
        "  object truth  centre error over the grasp (%d frames): mean %.1f mm horizontal (max %.1f), %.1f mm 3D\n",
        s.frames, 1000 * s.mean_xy_m, 1000 * s.max_xy_m, 1000 * s.mean_3d_m);
  } else if (in.object) {
    std::printf("  object truth  the input has a true object; none was rebuilt\n");
  }
  for (const auto& f : files) std::printf("  wrote         %s\n", f.c_str());
  return 0;
}

}  // namespace

namespace scenebot::cli {

void add_reconstruct_command(CLI::App& app, int& exit_code) {
  auto a = std::make_shared<ReconstructArgs>();
  auto* cmd = app.add_subcommand("reconstruct",
                                 "infer the terrain and objects a motion touched (hindsight scene reconstruction)");
  cmd->add_option("motion", a->input, "BVH, holosoma joint .npy, OMOMO .pt, G1 .csv or .npz")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("-o,--output", a->output,
                  "output folder (scene.xml, motion.csv, labels.csv, motion.reference.csv, graph.json, pictures)")
      ->required();
  cmd->add_option("--format", a->format, "input format, when the extension does not tell")
      ->check(CLI::IsMember({"bvh", "csv", "npz", "npy", "pt"}));
  cmd->add_option("--input-fps", a->input_fps, "input frame rate (G1 CSV: 30, holosoma npy: 120, OMOMO: 30)")
      ->check(CLI::Range(1.0, 1000.0));
  cmd->add_option("--config", a->config, "YAML file with a `scene:` section of thresholds")->check(CLI::ExistingFile);
  cmd->add_option(
         "--truth", a->truth,
         "true boxes (holosoma multi_boxes.obj, the motion's frame): print each box's top error and footprint overlap")
      ->check(CLI::ExistingFile);
  cmd->callback([a, &exit_code] { exit_code = run_reconstruct(*a); });
}

}  // namespace scenebot::cli
