// `scenebot demo`: runs everything that exists so far, end to end, and says what does not exist yet.
#include "commands.hpp"
#include "eval_dds.hpp"
#include "rollout_video.hpp"

#include <mujoco/mujoco.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <string_view>
#include <thread>

#include "scenebot/core/config.hpp"
#include "scenebot/core/data.hpp"
#include "scenebot/core/image.hpp"
#include "scenebot/motion/resample.hpp"
#include "scenebot/retarget/motion_io.hpp"
#include "scenebot/retarget/retargeter.hpp"
#include "scenebot/rl/config.hpp"
#include "scenebot/rl/eval.hpp"
#include "scenebot/rl/play.hpp"
#include "scenebot/robot/crc.hpp"
#include "scenebot/robot/g1.hpp"
#include "scenebot/scene/reference_check.hpp"
#include "scenebot/scene/scene.hpp"
#include "scenebot/sim/mujoco.hpp"
#include "scenebot/sim/stand_controller.hpp"
#include "scenebot/transport/topics.hpp"
#include "scenebot/transport/transport.hpp"

namespace fs = std::filesystem;
namespace g1 = scenebot::robot::g1;
namespace st = scenebot::transport;

namespace {

struct ModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct DataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};

std::unique_ptr<mjModel, ModelDeleter> load_model(const std::string& path) {
  char error[1024] = "";
  mjModel* m = mj_loadXML(path.c_str(), nullptr, error, sizeof error);
  if (m == nullptr) throw std::runtime_error(path + ": " + error);
  return std::unique_ptr<mjModel, ModelDeleter>(m);
}

// Fills a LowState_ from the simulation the way the G1 reports itself: joint q/dq/tau, pelvis IMU.
void fill_low_state(const mjModel* m, const mjData* d, std::uint32_t tick_ms, unitree_hg::msg::LowState& s) {
  s = {};
  s.mode_machine = g1::kModeMachine29Dof;
  s.tick = tick_ms;
  for (std::size_t i = 0; i < g1::kNumJoints; ++i) {
    const int j = static_cast<int>(i) + 1;  // after the free joint
    auto& ms = s.motor_state[i];
    ms.mode = 1;
    ms.q = static_cast<float>(d->qpos[m->jnt_qposadr[j]]);
    ms.dq = static_cast<float>(d->qvel[m->jnt_dofadr[j]]);
    ms.tau_est = static_cast<float>(d->ctrl[i]);
  }
  for (int k = 0; k < 4; ++k) s.imu_state.quaternion[k] = static_cast<float>(d->qpos[3 + k]);
  for (int k = 0; k < 3; ++k) s.imu_state.gyroscope[k] = static_cast<float>(d->qvel[3 + k]);
  scenebot::robot::seal(s);
}

struct DemoOptions {
  std::string dds;  ///< empty: by the one rule (environment, --config's transport:, default)
  std::string peer_dds;
  int domain = -1;  ///< -1: likewise
  double seconds = 10.0;
  std::string out = "demo_out";
  std::string config;
};

// Retargets the LAFAN1 walk excerpt and the holosoma climb from the shared data to the G1.
bool demo_retarget(const std::string& out_dir) {
  namespace rt = scenebot::retarget;
  struct Clip {
    const char* relative;
    const char* output;
  };
  const Clip clips[] = {
      {"lafan1_bvh/walk1_subject1_excerpt18.bvh", "walk1_excerpt_g1.npz"},
      {"holosoma/climb/mocap_climb_seq_1/mocap_climb_seq_1_joint_positions_f0-2422.npy", "climb_g1.csv"}};
  const auto model = scenebot::sim::load_model(g1::asset_path("g1.xml"));
  bool ok = true;
  for (const Clip& c : clips) {
    const auto path = scenebot::data::shared_data_file(c.relative);
    if (!path) {
      std::printf("[4/8] retarget: %s not found, skipped (set SCENEBOT_DATA to the shared data folder)\n", c.relative);
      continue;
    }
    const rt::LoadedMotion in = rt::load_motion(*path);
    rt::Retargeter retargeter(model.get());
    rt::RetargetReport r;
    const auto robot = retargeter.retarget(*in.human, &r);
    const std::string out = (fs::path(out_dir) / c.output).string();
    rt::save_robot_motion(robot, out, model.get());
    std::printf(
        "[4/8] Retargeted %s (%s) -> %s: %d frames at 50 Hz in %.0f ms, scale %.3f, %d joint-limit violations,\n"
        "      planted feet slide %.2f mm/frame (max %.2f), lowest sole %+.1f mm\n",
        c.relative, rt::to_string(r.skeleton), out.c_str(), r.frames, r.seconds * 1000, r.scale,
        r.joint_limit_violations, r.mean_stance_slide_m * 1000, r.max_stance_slide_m * 1000, r.lowest_sole_m * 1000);
    ok = ok && r.joint_limit_violations == 0 && r.max_stance_slide_m < 0.01;
  }
  return ok;
}

// Reconstructs the scenes of the climb (boxes) and the OMOMO box carry (an object).
bool demo_reconstruct(const std::string& out_dir) {
  namespace sc = scenebot::scene;
  struct Clip {
    const char* relative;
    const char* folder;
  };
  const Clip clips[] = {
      {"holosoma/climb/mocap_climb_seq_1/mocap_climb_seq_1_joint_positions_f0-2422.npy", "climb_scene"},
      {"holosoma/g1_wbt_npz/sub3_largebox_003_mj_w_obj.npz", "box_carry_scene"}};
  const auto model = scenebot::sim::load_model(g1::asset_path("g1.xml"));
  bool ok = true;
  for (const Clip& c : clips) {
    const auto path = scenebot::data::shared_data_file(c.relative);
    if (!path) {
      std::printf("[5/8] reconstruct: %s not found, skipped (set SCENEBOT_DATA)\n", c.relative);
      continue;
    }
    const scenebot::retarget::LoadedMotion in = scenebot::retarget::load_motion(*path);
    const scenebot::motion::RobotMotion robot = scenebot::retarget::to_robot_motion(in, model.get());
    const sc::Reconstruction r = sc::reconstruct(model.get(), robot);
    const std::string dir = (fs::path(out_dir) / c.folder).string();
    sc::export_scene(r, robot, dir, {});
    int contacts = 0;
    for (const auto& e : r.edges) contacts += !e.pruned;
    std::printf("[5/8] Reconstructed the scene of %s -> %s/: %d contacts, %zu terrain box(es)%s%s, %.1f ms\n",
                c.relative, dir.c_str(), contacts, r.terrain.size(), r.object ? ", an object of width " : "",
                r.object ? (std::to_string(r.object->size_m.y()).substr(0, 4) + " m").c_str() : "", r.seconds * 1000);
    for (const auto& b : r.terrain)
      std::printf("      box %.2f x %.2f m, top %.3f m\n", b.max.x() - b.min.x(), b.max.y() - b.min.y(), b.top_m);
    // can a body follow it in that scene? (scenebot check; the picture beside the scene)
    const sc::ReferenceCheck check = sc::check_reference(model.get(), robot, r.labels, sc::scene_geometry(r));
    sc::write_check_plot(check, c.folder, (fs::path(dir) / "check.png").string());
    std::printf("      reference check: %s\n", check.summary().c_str());
    ok = ok && (in.human ? !r.terrain.empty() : r.object.has_value());
  }
  return ok;
}

// The general walking recipe's policy (trainer/configs/walk_many.yaml): the best as judged by its
// checkpoint evaluations where it has one, else its last.
fs::path walk_policy_path(const fs::path& root) {
  const fs::path best = root / "trainer/policies/walk_many/policy_best.safetensors";
  return fs::exists(best) ? best : root / "trainer/policies/walk_many/policy.safetensors";
}

// 6. the committed policy of the training recipe, played without noise from the clip's start
bool demo_policy(const std::string& out) {
  const fs::path root(SCENEBOT_SOURCE_DIR);
  const fs::path policy_path = walk_policy_path(root);
  const fs::path config_path = root / "trainer/configs/walk_many.yaml";
  if (!scenebot::data::shared_data_dir()) {
    std::printf("[6/8] policy: the shared data folder was not found, skipped (set SCENEBOT_DATA)\n");
    return true;
  }
  if (!fs::exists(policy_path)) {
    std::printf("[6/8] policy: %s not found, skipped (train one: scenebot train %s)\n", policy_path.c_str(),
                config_path.c_str());
    return true;
  }
  const auto config = scenebot::rl::load_train_config(config_path.string());
  const auto policy = scenebot::control::Policy::load(policy_path.string());
  const auto clips = scenebot::rl::load_clips(config);
  scenebot::rl::LinkTrace trace;
  const auto r = scenebot::rl::play(clips.front(), policy, config.env, 0, trace.observer());
  std::printf(
      "[6/8] Played %s (PPO iteration %s) on %s in MuJoCo: %.2f of %.2f s (%s), body error %.1f cm,\n"
      "      joint error %.3f rad, root error %.1f cm\n",
      policy_path.filename().c_str(),
      policy.metadata().count("iteration") ? policy.metadata().at("iteration").c_str() : "?", r.clip.c_str(),
      r.survived_s, r.duration_s, r.ended_by.c_str(), 100 * r.body_error_m, r.joint_error_rad, 100 * r.root_error_m);
  std::vector<double> err(r.body_error_per_step_m);
  for (double& v : err) v *= 10;
  const std::string png = (fs::path(out) / "policy_walk.png").string();
  scenebot::core::write_png(scenebot::core::plot_curves(r.time_s,
                                                        {{"pelvis height (m)", r.pelvis_height_m},
                                                         {"reference pelvis height (m)", r.reference_height_m},
                                                         {"body position error (dm)", err}},
                                                        "Committed policy on " + r.clip, "time (s)", ""),
                            png);
  const std::string csv = (fs::path(out) / "policy_walk_trace.csv").string();
  trace.write_csv(csv);
  std::printf("      wrote %s and %s (every step's key links against the reference's, contacts)\n", png.c_str(),
              csv.c_str());
  return true;
}

// 7. the sim-to-sim evaluation of the committed policies over the paper's four categories,
//    and a video of its walk; 8. the deployment services over loopback DDS with the standing policy.
bool demo_evaluate(const std::string& out, const st::TransportConfig& transport) {
  namespace rl = scenebot::rl;
  const fs::path root(SCENEBOT_SOURCE_DIR);
  if (!scenebot::data::shared_data_dir()) {
    std::printf("[7/8] evaluation: the shared data folder was not found, skipped (set SCENEBOT_DATA)\n");
    return true;
  }
  const std::string suite_path = (root / "trainer/configs/eval_suite.yaml").string();
  const rl::EvalSuite suite = rl::load_eval_suite(suite_path);
  const auto clips = rl::prepare_suite(suite, (fs::path(out) / "eval").string());
  const auto policy = scenebot::control::Policy::load(walk_policy_path(root).string());
  const auto iteration = [](const scenebot::control::Policy& p) {
    return p.metadata().count("iteration") ? p.metadata().at("iteration") : std::string("?");
  };
  std::vector<rl::MethodResult> m{
      rl::evaluate("SceneBot walk policy (iteration " + iteration(policy) + ")", policy, clips, suite.env)};
  // the per-category experts (#18), the students, their ablations (student_nolabel.yaml, student_local.yaml),
  // the four-category policy and its ablations (trainer/configs/scenes.yaml), where committed
  const std::pair<const char*, const char*> kScenes[] = {
      {"sit", "SceneBot sitting expert"},
      {"climb", "SceneBot climbing expert"},
      {"climb_mpc", "SceneBot climbing expert + MPC demonstrations"},
      {"climb_iter", "SceneBot climbing expert taught by the MPC over itself"},
      {"carry", "SceneBot carrying expert"},
      {"student", "SceneBot student (distilled)"},
      {"student_climb", "SceneBot student re-distilled with climb_iter"},
      {"student_iter", "SceneBot student taught by the MPC over itself"},
      {"student_terrain", "SceneBot student, climbs weighted"},
      {"student_anchor", "SceneBot student anchored to its own runs"},
      {"student_anchor2", "SceneBot student, sits anchored too"},
      {"student_control", "SceneBot student, retrained (the ablations' control)"},
      {"student_nolabel", "No label (the student's recipe)"},
      {"student_local", "Local (the student's recipe)"},
      {"scenes", "SceneBot four-category policy"},
      {"scenes_no_label", "No label"},
      {"scenes_no_foot_label", "No foot label"},
      {"scenes_local", "Local"}};
  for (const auto& [dir, name] : kScenes) {
    const fs::path file = root / "trainer/policies" / dir / "policy_best.safetensors";
    if (!fs::is_regular_file(file)) continue;
    const auto p = scenebot::control::Policy::load(file.string());  // it plays with its own ablation switches
    // the distilled student also from 5 perturbed starts per sequence (`scenebot eval --trials`)
    const rl::Trials trials{.count = std::string_view(dir) == "student" ? 5 : 0};
    m.push_back(rl::evaluate(std::string(name) + " (iteration " + iteration(p) + ")", p, clips, suite.env, {}, trials));
  }
  std::printf("[7/8] Evaluated %zu policies on %zu sequences of %s (scenes rebuilt in %s/eval/scenes):\n\n%s\n",
              m.size(), clips.size(), suite_path.c_str(), out.c_str(), rl::table_markdown(m).c_str());
  rl::ReportInputs report;
  report.subtitle = "scenebot demo: the committed policies on " + suite_path;
  try {
    const std::string mp4 = (fs::path(out) / "rollout_walk.mp4").string(),
                      png = (fs::path(out) / "rollout_walk.png").string();
    const auto v = scenebot::cli::render_rollout(clips.front(), policy, suite.env, {mp4, 640, 480, true, png});
    std::printf("      wrote %s (%d frames, %s; the reference as a blue ghost) and %s\n", mp4.c_str(), v.frames,
                clips.front().clip.name.c_str(), png.c_str());
    report.videos[clips.front().clip.name] = mp4;
  } catch (const std::exception& e) {
    std::printf("      video skipped: %s\n", e.what());
  }
  rl::write_evaluation(m, (fs::path(out) / "eval").string(), report);
  std::printf("      wrote %s/eval/table.md, table.csv, radar.png, report.html\n", out.c_str());

  // 8. the same scoring through the deployment path: six services under scenebot-launch
  rl::EvalSuite stand;
  stand.source = "demo";
  rl::EvalSequence s;
  s.clip.name = "stand";
  s.clip.motion = (root / "deploy/motions/stand.csv").string();
  s.clip.fps = 30;
  s.clip.scene = "flat";
  stand.sequences.push_back(s);
  const auto stand_clips = rl::prepare_suite(stand, (fs::path(out) / "eval").string());
  scenebot::cli::DdsEvalOptions d;
  d.dds = std::string(st::to_string(transport.vendor));
  d.domain = transport.domain_id;
  d.work_dir = (fs::path(out) / "dds").string();
  const auto r = scenebot::cli::evaluate_via_dds("standing policy via DDS",
                                                 (root / "trainer/policies/stand/policy.safetensors").string(),
                                                 stand_clips, stand.env, d);
  const auto& p = r.sequences.front().play;
  std::printf(
      "[8/8] Deployment loop on loopback DDS (%s, domain %d): scenebot-sim, -robot, -odometry, -fusion,\n"
      "      -reference, -policy under scenebot-launch, the standing policy on the policy's fused state:\n"
      "      %.2f of %.2f s (%s), root error %.1f cm, joint error %.3f rad (logs in %s/dds)\n",
      d.dds.c_str(), d.domain, p.survived_s, p.duration_s, p.ended_by.c_str(), 100 * p.root_error_m, p.joint_error_rad,
      out.c_str());
  return !p.fell;
}

int run_demo(const DemoOptions& o) {
  // the one rule: the flags, then SCENEBOT_DDS / SCENEBOT_DOMAIN, then --config's transport:, then the default
  const YAML::Node section = o.config.empty() ? YAML::Node()
                                              : scenebot::config::yaml_section(
                                                    scenebot::config::load_yaml_file(o.config), "transport", o.config);
  const scenebot::config::TransportChoice choice =
      scenebot::config::choose_transport(section, o.config, o.dds, o.domain);
  const st::TransportConfig transport = choice.config;
  std::printf("scenebot demo: transport %s\n", choice.summary().c_str());
  st::TransportConfig peer = transport;
  peer.vendor = o.peer_dds.empty()
                    ? (transport.vendor == st::Vendor::kFastDds ? st::Vendor::kCycloneDds : st::Vendor::kFastDds)
                    : st::parse_vendor(o.peer_dds);
  fs::create_directories(o.out);

  std::printf(
      "SceneBot demo: the wire types on both DDS vendors with Unitree's CRC, our G1 model, retargeting,\n"
      "hindsight scene reconstruction, the committed walking policy, the sim-to-sim evaluation with a\n"
      "video, and the deployment services on loopback DDS.\n\n");

  // 1. the model
  const std::string model_path = g1::asset_path("g1_flat.xml");
  auto model = load_model(model_path);
  std::unique_ptr<mjData, DataDeleter> data(mj_makeData(model.get()));
  const int key = mj_name2id(model.get(), mjOBJ_KEY, "default");
  if (key < 0) throw std::runtime_error(model_path + ": no keyframe 'default'");
  mj_resetDataKeyframe(model.get(), data.get(), key);
  mj_forward(model.get(), data.get());
  double mass = 0;
  for (int b = 0; b < model->nbody; ++b) mass += model->body_mass[b];
  std::printf(
      "[1/8] G1 model %s\n      %d hinge joints in Unitree motor order, %d actuators, %.2f kg, pelvis at %.3f m\n",
      model_path.c_str(), model->njnt - 1, model->nu, mass, data->qpos[2]);

  // 2 + 3. stand under the balance-PD hold while the "robot" publishes rt/lowstate on one vendor
  // and a bridge on the other vendor checks every sample's CRC and joint angles.
  auto robot_side = st::Participant::create(transport);
  auto bridge_side = st::Participant::create(peer);
  st::Publisher<unitree_hg::msg::LowState> low_state(*robot_side, scenebot::topics::kLowState, st::Qos::command(8));
  std::atomic<int> received{0}, crc_ok{0};
  std::atomic<float> last_knee{0};
  st::Subscriber<unitree_hg::msg::LowState> bridge(*bridge_side, scenebot::topics::kLowState, st::Qos::command(8),
                                                   [&](const unitree_hg::msg::LowState& s) {
                                                     ++received;
                                                     if (scenebot::robot::crc_ok(s)) ++crc_ok;
                                                     last_knee = s.motor_state[3].q;
                                                   });
  if (!low_state.wait_for_subscribers(1, std::chrono::seconds(10)) ||
      !bridge.wait_for_publishers(1, std::chrono::seconds(10))) {
    throw std::runtime_error("rt/lowstate: the two participants did not discover each other within 10 s");
  }

  const scenebot::sim::StandController stand(model.get());
  const double z0 = data->qpos[2];
  const int steps = static_cast<int>(std::lround(o.seconds / model->opt.timestep));
  double max_dz = 0;
  std::ofstream csv(fs::path(o.out) / "stand_pelvis.csv");
  csv << "t_s,pelvis_z_m,left_knee_rad\n";
  unitree_hg::msg::LowState state;
  const auto wall0 = std::chrono::steady_clock::now();
  for (int k = 0; k < steps; ++k) {
    stand.apply(model.get(), data.get());
    mj_step(model.get(), data.get());
    max_dz = std::max(max_dz, std::fabs(data->qpos[2] - z0));
    fill_low_state(model.get(), data.get(), static_cast<std::uint32_t>(std::lround(data->time * 1000)), state);
    low_state.publish(state);
    if (k % 10 == 0) csv << data->time << "," << data->qpos[2] << "," << data->qpos[7 + 3] << "\n";
    // Real time, as the robot would: one physics step per 5 ms.
    std::this_thread::sleep_until(wall0 + std::chrono::microseconds(static_cast<long>((k + 1) * 5000)));
  }
  st::detail::wait_until([&] { return received.load() >= steps; }, std::chrono::seconds(2));
  std::printf("[2/8] Stood %.1f s in MuJoCo 2.2 (dt 0.005) under the balance-PD hold: pelvis moved at most %.1f mm\n",
              o.seconds, max_dz * 1000);
  std::printf("[3/8] rt/lowstate %s -> %s on loopback, domain %d: %d of %d samples received, %d with a good CRC\n",
              std::string(st::to_string(transport.vendor)).c_str(), std::string(st::to_string(peer.vendor)).c_str(),
              transport.domain_id, received.load(), steps, crc_ok.load());
  std::printf("\nWrote %s (pelvis height and left knee angle over time, CSV).\n",
              (fs::path(o.out) / "stand_pelvis.csv").c_str());
  const bool retarget_ok =
      demo_retarget(o.out) && demo_reconstruct(o.out) && demo_policy(o.out) && demo_evaluate(o.out, transport);
  const bool ok = max_dz < 0.03 && received.load() == steps && crc_ok.load() == steps && retarget_ok;
  std::printf("demo: %s\n", ok ? "ok" : "FAILED");
  return ok ? 0 : 1;
}

}  // namespace

namespace scenebot::cli {

void add_demo_command(CLI::App& app, int& exit_code) {
  auto o = std::make_shared<DemoOptions>();
  auto* cmd = app.add_subcommand("demo", "run the whole pipeline that exists so far on loopback DDS");
  cmd->add_option("--dds", o->dds, "DDS vendor of the robot side (then $SCENEBOT_DDS, --config, cyclonedds)")
      ->check(CLI::IsMember({"fastdds", "cyclonedds"}));
  cmd->add_option("--peer-dds", o->peer_dds, "DDS vendor of the bridge side (default: the other one)")
      ->check(CLI::IsMember({"fastdds", "cyclonedds"}));
  cmd->add_option("--domain", o->domain, "DDS domain id (then $SCENEBOT_DOMAIN, --config, 0)")
      ->check(CLI::Range(0, 232));
  cmd->add_option("--seconds", o->seconds, "simulated (and wall-clock) seconds to stand")
      ->check(CLI::Range(0.1, 600.0));
  cmd->add_option("-o,--out", o->out, "output folder");
  cmd->add_option("--config", o->config, "YAML file with a `transport:` section")->check(CLI::ExistingFile);
  cmd->callback([o, &exit_code] { exit_code = run_demo(*o); });
}

}  // namespace scenebot::cli
