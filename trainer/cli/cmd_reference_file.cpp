// `scenebot reference-file MOTION [-o FILE]`: the reference frames scenebot-reference streams, computed
// here because they need the G1's forward kinematics (MuJoCo), which the deployment services do not
// link. The clip is loaded as a training clip is (human motions retargeted, resampled to 50 Hz, cut),
// and the file records these options so the service can check them.
#include <cstdio>
#include <filesystem>
#include <memory>

#include "commands.hpp"
#include "scenebot/motion/reference_file.hpp"
#include "scenebot/retarget/motion_io.hpp"
#include "scenebot/rl/rollout.hpp"
#include "scenebot/robot/g1.hpp"
#include "scenebot/sim/motion_kinematics.hpp"
#include "scenebot/sim/mujoco.hpp"

namespace {

namespace fs = std::filesystem;

struct ReferenceFileArgs {
  std::string motion;
  std::string labels;
  std::string output;
  double fps = 0;
  double start_s = 0;
  double end_s = 0;
};

int run_reference_file(const ReferenceFileArgs& a) {
  namespace mo = scenebot::motion;
  scenebot::rl::TrainConfig config;
  config.source = a.motion;
  scenebot::rl::ClipConfig c;
  c.name = fs::path(a.motion).stem().string();
  c.motion = a.motion;
  c.labels = a.labels;
  c.fps = a.fps;
  c.start_s = a.start_s;
  c.end_s = a.end_s;
  config.motions.push_back(c);
  const scenebot::rl::Clip clip = scenebot::rl::load_clips(config).front();
  const auto model = scenebot::sim::load_model(scenebot::robot::g1::asset_path("g1.xml"));

  mo::ReferenceClip out;
  out.clip = clip.name;
  out.source.motion = fs::path(a.motion).filename().string();
  // the rate the motion was read at: a robot file's own (or --fps), a human clip's capture rate
  const scenebot::retarget::LoadedMotion loaded = scenebot::retarget::load_motion(a.motion, "", a.fps);
  out.source.fps = loaded.robot ? loaded.robot->fps : loaded.human->fps;
  out.source.start_s = a.start_s;
  out.source.end_s = a.end_s;
  out.source.labels = a.labels.empty() ? "" : fs::path(a.labels).filename().string();
  out.frames = scenebot::sim::reference_frames(clip.motion, scenebot::sim::forward_kinematics(model.get(), clip.motion),
                                               clip.labels);
  const std::string path = a.output.empty() ? mo::reference_file_beside(a.motion) : a.output;
  mo::write_reference_file(out, path);
  std::printf("%s -> %s: %zu frames at 50 Hz (%.2f s)%s\n", a.motion.c_str(), path.c_str(), out.frames.size(),
              (static_cast<double>(out.frames.size()) - 1) / 50.0, clip.labels.empty() ? ", no contact labels" : "");
  return 0;
}

}  // namespace

namespace scenebot::cli {

void add_reference_file_command(CLI::App& app, int& exit_code) {
  auto a = std::make_shared<ReferenceFileArgs>();
  auto* cmd =
      app.add_subcommand("reference-file", "write the reference frames scenebot-reference streams for a motion");
  cmd->add_option("motion", a->motion, "G1 CSV/npz, or a human clip (retargeted as a training clip is)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("-o,--output", a->output, "reference file (default: MOTION's stem + .reference.csv beside it)");
  cmd->add_option("--labels", a->labels, "contact-label track (labels.csv of scenebot reconstruct); default all zeros")
      ->check(CLI::ExistingFile);
  cmd->add_option("--fps", a->fps, "frame rate of a CSV motion (default 30)")->check(CLI::Range(1.0, 1000.0));
  cmd->add_option("--start-s", a->start_s, "first second of the clip")->check(CLI::NonNegativeNumber);
  cmd->add_option("--end-s", a->end_s, "last second of the clip (0: to the end)")->check(CLI::NonNegativeNumber);
  cmd->callback([a, &exit_code] { exit_code = run_reference_file(*a); });
}

}  // namespace scenebot::cli
