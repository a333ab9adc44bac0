// `scenebot render POLICY SUITE -o video.mp4`: an MP4 of a policy's rollout on one sequence of an
// evaluation suite (offscreen MuJoCo, frames piped to ffmpeg), with the reference pose as a
// translucent blue ghost and the active contact labels drawn on their links: orange = terrain,
// blue = object; solid while the simulation shows the contact, faint while the label asks for one
// that is not (yet) made.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>

#include "commands.hpp"
#include "rollout_video.hpp"
#include "scenebot/core/image.hpp"
#include "scenebot/rl/eval.hpp"
#include "scenebot/sim/motion_kinematics.hpp"
#include "scenebot/sim/mujoco.hpp"
#include "scenebot/sim/render.hpp"

namespace {

namespace fs = std::filesystem;
namespace rl = scenebot::rl;
namespace core = scenebot::core;
namespace sim = scenebot::sim;
namespace control = scenebot::control;

struct RenderArgs {
  std::string policy, suite, sequence, out = "rollout.mp4", work = "render_out";
  int width = 640, height = 480;
  bool zero_labels = false, no_ghost = false;
  std::string still;
};

// The label links in label order (2 * link + scene).
constexpr const char* kLinkBodies[] = {"left_wrist_yaw_link", "right_wrist_yaw_link", "left_ankle_roll_link",
                                       "right_ankle_roll_link", "pelvis"};
constexpr const char* kLinkNames[] = {"L wrist", "R wrist", "L foot", "R foot", "pelvis"};

struct PipeCloser {
  void operator()(FILE* f) const {
    if (f) pclose(f);
  }
};

}  // namespace

namespace scenebot::cli {

VideoResult render_rollout(const rl::EvalClip& clip, const control::Policy& policy, const rl::EnvConfig& env,
                           const VideoOptions& a) {
  if (a.width % 2 || a.height % 2)
    throw std::invalid_argument("video width and height must be even (H.264 with 4:2:0 colour)");
  if (std::system("command -v ffmpeg >/dev/null 2>&1") != 0) {
    throw std::runtime_error("ffmpeg not found: install it (Debian: apt-get install ffmpeg; scripts/setup.sh does)");
  }
  const fs::path out = fs::absolute(a.out);
  if (out.has_parent_path()) fs::create_directories(out.parent_path());
  const std::string tmp = out.string() + ".part.mp4";
  const std::string command = "ffmpeg -loglevel error -y -f rawvideo -pix_fmt rgb24 -s " + std::to_string(a.width) +
                              "x" + std::to_string(a.height) +
                              " -r 25 -i - -c:v libx264 -pix_fmt yuv420p -preset veryfast '" + tmp + "'";
  std::unique_ptr<FILE, PipeCloser> pipe(popen(command.c_str(), "w"));
  if (!pipe) throw std::runtime_error("cannot start ffmpeg");

  std::unique_ptr<sim::OffscreenRenderer> renderer;
  sim::DataPtr ghost_data;  // the reference pose, in the same model
  sim::Ghost ghost;
  bool still_written = false;
  std::vector<std::uint8_t> rgb;
  std::array<double, 3> lookat{};
  int steps = 0;
  VideoResult result;
  bool write_failed = false;
  auto observer = [&](const sim::TrackingEnv& e) {
    const mjModel* m = e.robot().model();
    const mjData* d = e.robot().data();
    if (!renderer) {
      renderer = std::make_unique<sim::OffscreenRenderer>(m, a.width, a.height);
      lookat = {d->qpos[0], d->qpos[1], d->qpos[2]};
      if (a.ghost) {
        ghost_data = sim::make_data(m, nullptr);
        ghost.data = ghost_data.get();
        ghost.root_body = m->body_rootid[mj_name2id(m, mjOBJ_BODY, "pelvis")];
      }
    }
    if (steps++ % 2 != 0) return;  // 50 Hz policy, 25 fps video
    if (ghost_data) {              // the reference pose of this frame, for the frames drawn only
      sim::set_qpos(m, ghost_data.get(), e.reference()->motion, e.frame());
      mj_kinematics(m, ghost_data.get());
    }
    for (int k = 0; k < 3; ++k)
      lookat[static_cast<std::size_t>(k)] += 0.1 * (d->qpos[k] - lookat[static_cast<std::size_t>(k)]);
    const auto& labels =
        clip.clip.labels.empty()
            ? std::array<std::uint8_t, 10>{}
            : clip.clip.labels[std::min(static_cast<std::size_t>(e.frame()), clip.clip.labels.size() - 1)];
    const auto truth = e.robot().ground_truth();
    std::vector<sim::Marker> markers;
    std::string active;
    for (int link = 0; link < 5; ++link) {
      for (int scene = 0; scene < 2; ++scene) {
        const auto i = static_cast<std::size_t>(2 * link + scene);
        if (!labels[i]) continue;
        const int body = mj_name2id(m, mjOBJ_BODY, kLinkBodies[link]);
        if (body < 0) continue;
        sim::Marker mk;
        mk.pos = {d->xpos[3 * body], d->xpos[3 * body + 1], d->xpos[3 * body + 2]};
        mk.radius = link == 4 ? 0.09 : 0.06;
        const float alpha = truth.contacts[i] ? 0.95f : 0.35f;
        mk.rgba = scene == 0 ? std::array<float, 4>{0.84f, 0.51f, 0.16f, alpha}
                             : std::array<float, 4>{0.16f, 0.43f, 0.82f, alpha};
        markers.push_back(mk);
        active += std::string(active.empty() ? "" : ", ") + kLinkNames[link] + (scene == 0 ? " terrain" : " object");
      }
    }
    renderer->render(d, sim::RenderCamera::framing({lookat[0], lookat[1], lookat[2]}, 1.4), markers, ghost, rgb);
    core::Image img = core::Image::from_rgb(a.width, a.height, std::move(rgb));
    char line[160];
    std::snprintf(line, sizeof line, "%s  t %.2f s  frame %d", clip.clip.name.c_str(), e.frame() / 50.0, e.frame());
    core::draw_text(img, 8, 8, line, core::colors::kBlack, 2);
    core::draw_text(img, 8, 30, "labels: " + (active.empty() ? std::string("none (free space)") : active),
                    core::colors::kBlack, 1);
    if (ghost_data) core::draw_text(img, 8, a.height - 20, "blue ghost: the reference", core::colors::kBlack, 1);
    if (env.ablation.no_labels) core::draw_text(img, 8, 44, "(labels zeroed for the policy)", core::colors::kGrey, 1);
    write_failed = write_failed || std::fwrite(img.rgb.data(), 1, img.rgb.size(), pipe.get()) != img.rgb.size();
    if (!a.still.empty() && !still_written && steps >= 50) {
      core::write_png(img, a.still);
      still_written = true;
    }
    rgb = std::move(img.rgb);
    ++result.frames;
  };
  result.play = rl::play(clip.clip, policy, env, 0, observer);
  if (!a.still.empty() && !still_written && !rgb.empty())
    core::write_png(core::Image::from_rgb(a.width, a.height, std::move(rgb)), a.still);
  const int status = pclose(pipe.release());
  if (write_failed || status != 0 || result.frames == 0) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw std::runtime_error("ffmpeg failed writing " + out.string() + " (status " + std::to_string(status) + ")");
  }
  fs::rename(tmp, out);
  return result;
}

}  // namespace scenebot::cli

namespace {

int run_render(const RenderArgs& a) {
  const rl::EvalSuite full = rl::load_eval_suite(a.suite);
  rl::EvalSuite suite = full;
  suite.sequences.clear();
  // a sequence with `mirror: true` is two: NAME and NAME_mirror (as scenebot eval's table names them)
  const auto names_of = [](const rl::EvalSequence& s) {
    return s.clip.mirror ? std::vector<std::string>{s.clip.name, s.clip.name + "_mirror"}
                         : std::vector<std::string>{s.clip.name};
  };
  for (const auto& s : full.sequences) {
    if (a.sequence.empty() || std::ranges::count(names_of(s), a.sequence) > 0) suite.sequences.push_back(s);
    if (!suite.sequences.empty()) break;
  }
  if (suite.sequences.empty()) {
    std::string names;
    for (const auto& s : full.sequences) {
      for (const std::string& n : names_of(s)) names += (names.empty() ? "" : ", ") + n;
    }
    throw std::invalid_argument(a.suite + ": no sequence named '" + a.sequence + "' (there are: " + names + ")");
  }
  const auto clips = rl::prepare_suite(suite, a.work);
  const auto chosen = std::ranges::find_if(
      clips, [&](const rl::EvalClip& c) { return a.sequence.empty() || c.clip.name == a.sequence; });
  const rl::EvalClip& clip = *chosen;
  const scenebot::control::Policy policy = scenebot::control::Policy::load(a.policy);
  rl::EnvConfig env = suite.env;
  env.ablation.no_labels = a.zero_labels;
  const auto v = scenebot::cli::render_rollout(clip, policy, env, {a.out, a.width, a.height, !a.no_ghost, a.still});
  const auto& r = v.play;
  std::printf("%s: %s, %d frames at 25 fps (%.2f of %.2f s, %s; E_root %.3f m, E_joint %.3f rad) -> %s\n",
              clip.clip.name.c_str(), rl::category_name(clip.category), v.frames, r.survived_s, r.duration_s,
              r.ended_by.c_str(), r.root_error_m, r.joint_error_rad, fs::absolute(a.out).c_str());
  return 0;
}

}  // namespace

namespace scenebot::cli {

void add_render_command(CLI::App& app, int& exit_code) {
  auto a = std::make_shared<RenderArgs>();
  CLI::App* cmd =
      app.add_subcommand("render", "An MP4 of a policy's rollout on one sequence of a suite, contact labels drawn");
  cmd->add_option("policy", a->policy, "policy file (.safetensors)")->required()->check(CLI::ExistingFile);
  cmd->add_option("suite", a->suite, "evaluation suite (YAML, as scenebot eval's)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--sequence", a->sequence, "the sequence's name (default: the first)");
  cmd->add_option("-o,--output", a->out, "MP4 file")->capture_default_str();
  cmd->add_option("--work", a->work, "folder for rebuilt scenes")->capture_default_str();
  cmd->add_option("--width", a->width, "pixels (at most the scene's offscreen buffer)")
      ->check(CLI::Range(64, 1920))
      ->capture_default_str();
  cmd->add_option("--height", a->height, "pixels")->check(CLI::Range(64, 1080))->capture_default_str();
  cmd->add_flag("--no-ghost", a->no_ghost, "leave out the translucent reference pose");
  cmd->add_option("--still", a->still, "also write the frame at 1 s as a PNG");
  cmd->add_flag("--zero-labels", a->zero_labels, "zero the contact labels the policy sees (the test-time ablation)");
  cmd->callback([a, &exit_code] { exit_code = run_render(*a); });
}

}  // namespace scenebot::cli
