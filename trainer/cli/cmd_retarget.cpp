// `scenebot retarget INPUT -o OUTPUT`: human motion (BVH, holosoma .npy, OMOMO .pt) to a G1 motion
// (Unitree CSV or BeyondMimic npz); robot inputs (G1 CSV, npz) are resampled and converted.
#include <cstdio>
#include <memory>

#include "commands.hpp"
#include "scenebot/core/progress.hpp"
#include "scenebot/motion/resample.hpp"
#include "scenebot/retarget/motion_io.hpp"
#include "scenebot/retarget/retargeter.hpp"
#include "scenebot/robot/g1.hpp"
#include "scenebot/sim/mujoco.hpp"

namespace {

struct RetargetArgs {
  std::string input;
  std::string output;
  std::string format;
  double fps = 50.0;
  double input_fps = 0.0;
  bool no_stance_lock = false;
  bool no_ground_align = false;
};

int run_retarget(const RetargetArgs& a) {
  namespace rt = scenebot::retarget;
  const auto model = scenebot::sim::load_model(scenebot::robot::g1::asset_path("g1.xml"));
  const rt::LoadedMotion in = rt::load_motion(a.input, a.format, a.input_fps);
  scenebot::motion::RobotMotion out;
  std::array<std::vector<bool>, 2> stance;
  const std::array<std::vector<bool>, 2>* stance_ptr = nullptr;
  double seconds = 0, scale = 1, residual = 0, jitter = 0;
  const char* what = "G1 motion";
  if (in.human) {
    rt::RetargetOptions options;
    options.fps = a.fps;
    options.lock_stance_feet = !a.no_stance_lock;
    options.ground_align = !a.no_ground_align;
    std::unique_ptr<scenebot::core::ProgressBar> bar;
    options.progress = [&bar](int done, int total) {
      if (!bar) bar = std::make_unique<scenebot::core::ProgressBar>("retarget", total);
      bar->update(done);
    };
    rt::Retargeter retargeter(model.get(), options);
    rt::RetargetReport report;
    out = retargeter.retarget(*in.human, &report);
    if (bar) bar->finish();
    stance = report.stance;
    stance_ptr = &stance;
    seconds = report.seconds;
    scale = report.scale;
    residual = report.mean_keypoint_error_m;
    jitter = report.jitter_rad_s2;
    what = rt::to_string(report.skeleton);
  } else {
    out = scenebot::motion::resample(*in.robot, a.fps);
  }
  rt::save_robot_motion(out, a.output, model.get());
  const rt::MotionQuality q = rt::measure_quality(model.get(), out, stance_ptr);
  std::printf("%s -> %s\n", a.input.c_str(), a.output.c_str());
  std::printf("  input            %s (%s)\n", what, in.format.c_str());
  std::printf("  frames           %d at %.0f Hz (%.2f s)\n", out.num_frames(), out.fps, out.duration_s());
  if (in.human) {
    std::printf("  height scale     %.3f (robot leg / human leg)\n", scale);
    std::printf("  IK residual      %.1f mm mean over key bodies\n", residual * 1000);
    std::printf("  jitter           %.2f rad/s^2 mean |joint acceleration|\n", jitter);
    std::printf("  speed            %.0f frames/s (%.3f s)\n", out.num_frames() / std::max(seconds, 1e-9), seconds);
  }
  std::printf("  joint limits     %d violations\n", q.joint_limit_violations);
  std::printf("  stance slide     %.2f mm/frame mean, %.2f mm max over %d planted frames\n",
              q.mean_stance_slide_m * 1000, q.max_stance_slide_m * 1000, q.stance_frames);
  std::printf("  lowest sole      %+.1f mm\n", q.lowest_sole_m * 1000);
  return 0;
}

}  // namespace

namespace scenebot::cli {

void add_retarget_command(CLI::App& app, int& exit_code) {
  auto a = std::make_shared<RetargetArgs>();
  auto* cmd = app.add_subcommand("retarget", "retarget a human motion to the G1 (or convert a G1 motion)");
  cmd->add_option("input", a->input, "BVH, holosoma joint .npy, OMOMO .pt, G1 .csv or .npz")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("-o,--output", a->output, "G1 motion: .csv (Unitree layout) or .npz (BeyondMimic layout)")
      ->required();
  cmd->add_option("--format", a->format, "input format, when the extension does not tell")
      ->check(CLI::IsMember({"bvh", "csv", "npz", "npy", "pt"}));
  cmd->add_option("--fps", a->fps, "output frame rate")->check(CLI::Range(1.0, 1000.0));
  cmd->add_option("--input-fps", a->input_fps, "input frame rate (G1 CSV: 30, holosoma npy: 120, OMOMO: 30)")
      ->check(CLI::Range(1.0, 1000.0));
  cmd->add_flag("--no-stance-lock", a->no_stance_lock, "let planted feet follow the human (GMR's behaviour)");
  cmd->add_flag("--no-ground-align", a->no_ground_align, "keep the human's heights as scaled");
  cmd->callback([a, &exit_code] { exit_code = run_retarget(*a); });
}

}  // namespace scenebot::cli
