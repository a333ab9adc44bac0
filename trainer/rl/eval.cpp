#include "scenebot/rl/eval.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <stdexcept>

#include "scenebot/retarget/motion_io.hpp"
#include "scenebot/robot/g1.hpp"
#include "scenebot/scene/scene.hpp"
#include "scenebot/sim/mujoco.hpp"
#include "yaml_fields.hpp"

namespace scenebot::rl {
namespace {

namespace g1 = robot::g1;

std::string fixed(double v, int decimals) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

Eigen::Index joint_named(const std::string& name) {
  for (std::size_t j = 0; j < g1::kNumJoints; ++j) {
    if (g1::kJoints[j].name == name) return static_cast<Eigen::Index>(j);
  }
  throw std::logic_error("no G1 joint named " + name);
}

double smoothstep(double t) {
  t = std::clamp(t, 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

}  // namespace

const char* category_name(Category c) {
  switch (c) {
    case Category::kFree: return "free";
    case Category::kTerrain: return "terrain";
    case Category::kObject: return "object";
    case Category::kSit: return "sit";
  }
  return "?";
}

EvalSuite load_eval_suite(const std::string& path) {
  using namespace yaml;
  const YAML::Node root = config::load_yaml_file(path);
  EvalSuite suite;
  suite.source = path;
  const fs::path base = fs::absolute(path).parent_path();
  Fields top(root, path, "");
  top.nested({"env", "sequences"});
  top.finish();
  suite.env = read_env(root["env"], path);
  const YAML::Node seqs = root["sequences"];
  if (!seqs || !seqs.IsSequence() || seqs.size() == 0) {
    throw ConfigError(top.where(seqs ? seqs : root) + ": field 'sequences': expected a list of sequences");
  }
  for (std::size_t i = 0; i < seqs.size(); ++i) {
    const std::string prefix = "sequences[" + std::to_string(i) + "]";
    Fields f(seqs[i], path, prefix);
    EvalSequence s;
    std::string category;
    f.get<std::string>("category", category, [](const std::string& c) {
       return c == "free" || c == "terrain" || c == "object" || c == "sit";
     }, "expected free, terrain, object or sit")
        .get<bool>("reconstruct", s.reconstruct)
        .get<std::string>("generate", s.generate, [](const std::string& g) { return g == "sit"; }, "expected 'sit'")
        .get<double>("seat_height_m", s.seat_height_m, [](const double& h) { return h >= 0.3 && h <= 0.6; },
                     "must be in 0.3..0.6 m");
    if (category.empty()) throw ConfigError(f.where(seqs[i]) + ": field '" + prefix + ".category': missing");
    s.category = category == "free" ? Category::kFree : category == "terrain" ? Category::kTerrain
               : category == "object" ? Category::kObject : Category::kSit;
    if (!s.generate.empty()) {
      f.get<std::string>("name", s.clip.name);
      f.finish();
      if (s.clip.name.empty()) s.clip.name = "generated_" + s.generate;
      s.clip.scene = "flat";
    } else {
      s.clip = read_clip(f, seqs[i], base, prefix);
    }
    suite.sequences.push_back(std::move(s));
  }
  return suite;
}

motion::RobotMotion generate_sit_motion(double seat_height_m) {
  if (!(seat_height_m >= 0.3 && seat_height_m <= 0.6)) {
    throw std::invalid_argument("generate_sit_motion: seat height " + std::to_string(seat_height_m) + " m is outside 0.3..0.6 m");
  }
  const auto model = sim::load_model(g1::asset_path("g1.xml"));
  mjData* data = mj_makeData(model.get());
  const int left = mj_name2id(model.get(), mjOBJ_SITE, "left_foot_site");
  const int right = mj_name2id(model.get(), mjOBJ_SITE, "right_foot_site");
  if (left < 0 || right < 0) throw std::runtime_error("generate_sit_motion: the G1 model has no foot sites");
  motion::JointVector standing;
  for (std::size_t j = 0; j < g1::kNumJoints; ++j) standing[static_cast<Eigen::Index>(j)] = g1::kJoints[j].default_rad;
  auto pose = [&](double flexion) {  // hips flex, knees bend as much, the shins stay vertical
    motion::JointVector q = standing;
    for (const char* side : {"left", "right"}) {
      const std::string s(side);
      const Eigen::Index hip = joint_named(s + "_hip_pitch"), knee = joint_named(s + "_knee"),
                         ankle = joint_named(s + "_ankle_pitch");
      q[hip] = standing[hip] - flexion;
      q[knee] = standing[knee] + flexion;
      q[ankle] = -(q[hip] + q[knee]);
    }
    return q;
  };
  // the pelvis origin relative to the mean sole point, the root upright at the origin
  auto root_over_feet = [&](const motion::JointVector& q) {
    mju_zero(data->qpos, model->nq);
    data->qpos[3] = 1;
    for (std::size_t j = 0; j < g1::kNumJoints; ++j) data->qpos[model->jnt_qposadr[j + 1]] = q[static_cast<Eigen::Index>(j)];
    mj_kinematics(model.get(), data);
    const Eigen::Vector3d feet = 0.5 * (Eigen::Vector3d(data->site_xpos + 3 * left) + Eigen::Vector3d(data->site_xpos + 3 * right));
    return Eigen::Vector3d(-feet);
  };
  // the flexion whose seat point (10 cm under the pelvis origin, the reconstruction's) is at the height
  double lo = 0.2, hi = 1.7;
  for (int k = 0; k < 50; ++k) {
    const double mid = 0.5 * (lo + hi);
    (root_over_feet(pose(mid)).z() - 0.10 > seat_height_m ? lo : hi) = mid;
  }
  const double seated = 0.5 * (lo + hi);
  const double seat_z = root_over_feet(pose(seated)).z() - 0.10;
  if (std::abs(seat_z - seat_height_m) > 0.01) {
    mj_deleteData(data);
    throw std::invalid_argument("generate_sit_motion: a " + fixed(seat_height_m, 2) + " m seat is out of the G1's reach (" +
                                fixed(seat_z, 2) + " m at the deepest)");
  }
  const Eigen::Vector3d feet_w(0, 0, 0);  // soles at the origin, on the floor
  motion::RobotMotion m;
  m.fps = 50;
  const double phases[] = {1.0, 1.5, 2.0, 1.5, 1.0};  // stand, down, seated, up, stand
  const int frames = static_cast<int>(std::lround((phases[0] + phases[1] + phases[2] + phases[3] + phases[4]) * m.fps)) + 1;
  for (int f = 0; f < frames; ++f) {
    const double t = f / m.fps;
    double s = 0;
    if (t < phases[0]) s = 0;
    else if (t < phases[0] + phases[1]) s = smoothstep((t - phases[0]) / phases[1]);
    else if (t < phases[0] + phases[1] + phases[2]) s = 1;
    else if (t < phases[0] + phases[1] + phases[2] + phases[3]) s = 1 - smoothstep((t - phases[0] - phases[1] - phases[2]) / phases[3]);
    const motion::JointVector q = pose(s * seated);
    m.joint_pos.push_back(q);
    m.root_pos_w.push_back(feet_w + root_over_feet(q));
    m.root_quat_w.push_back(Eigen::Quaterniond::Identity());
  }
  mj_deleteData(data);
  m.validate("generated sit motion");
  return m;
}

std::vector<EvalClip> prepare_suite(const EvalSuite& suite, const std::string& work_dir,
                                    const std::function<void(const std::string&)>& log) {
  namespace fs = std::filesystem;
  const auto model = sim::load_model(g1::asset_path("g1.xml"));
  TrainConfig loader;
  loader.source = suite.source;
  std::vector<std::string> origins;
  for (const EvalSequence& s : suite.sequences) {
    ClipConfig clip = s.clip;
    std::string origin = clip.motion;
    if (!s.generate.empty() || s.reconstruct) {
      motion::RobotMotion robot;
      if (!s.generate.empty()) {
        robot = generate_sit_motion(s.seat_height_m);
        origin = "generated (sit, " + fixed(s.seat_height_m, 2) + " m seat)";
      } else {
        robot = retarget::to_robot_motion(retarget::load_motion(clip.motion, "", clip.fps), model.get(), control::kPolicyHz);
        origin = "reconstructed from " + clip.motion;
      }
      const scene::SceneConfig sc{};
      const scene::Reconstruction r = scene::reconstruct(model.get(), robot, sc);
      const std::string dir = (fs::path(work_dir) / "scenes" / clip.name).string();
      scene::export_scene(r, robot, dir, sc);
      clip.motion = (fs::path(dir) / "motion.csv").string();
      clip.scene = (fs::path(dir) / "scene.xml").string();
      clip.labels = (fs::path(dir) / "labels.csv").string();
      clip.fps = control::kPolicyHz;
      if (log) {
        log(clip.name + ": " + origin + " -> " + dir + " (" + std::to_string(r.terrain.size()) + " terrain box(es)" +
            (r.object ? ", an object" : "") + ")");
      }
    }
    loader.motions.push_back(clip);
    origins.push_back(origin);
  }
  std::vector<Clip> clips = load_clips(loader);
  std::vector<EvalClip> out;
  for (std::size_t i = 0; i < clips.size(); ++i) {
    out.push_back({suite.sequences[i].category, std::move(clips[i]), origins[i]});
  }
  return out;
}

bool success(Category category, const PlayResult& r) {
  if (r.fell) return false;
  switch (category) {
    case Category::kFree: return true;
    case Category::kTerrain: return r.max_root_height_error_m < 0.2;
    case Category::kObject: return r.object_held;
    case Category::kSit: return r.seat_touched;
  }
  return false;
}

void MethodResult::add(SequenceResult r) {
  Cell& c = cells[static_cast<std::size_t>(r.category)];
  const double n = c.sequences;
  auto mean = [n](double& m, double v) { m = (m * n + v) / (n + 1); };
  mean(c.joint_error_rad, r.play.joint_error_rad);
  mean(c.root_position_error_m, r.play.root_error_m);
  mean(c.root_orientation_error_rad, r.play.root_orientation_error_rad);
  ++c.sequences;
  c.successes += r.success;
  sequences.push_back(std::move(r));
}

MethodResult evaluate(const std::string& method, const control::Policy& policy, const std::vector<EvalClip>& clips,
                      const EnvConfig& env, const std::function<void(const SequenceResult&)>& progress) {
  MethodResult m;
  m.method = method;
  for (const EvalClip& c : clips) {
    SequenceResult r;
    r.name = c.clip.name;
    r.category = c.category;
    r.play = play(c.clip, policy, env);
    r.success = success(c.category, r.play);
    if (progress) progress(r);
    m.add(std::move(r));
  }
  return m;
}

std::string table_markdown(const std::vector<MethodResult>& methods, bool paper) {
  std::ostringstream out;
  out << "| method |";
  for (int c = 0; c < kNumCategories; ++c) out << " " << category_name(static_cast<Category>(c)) << " succ. | E_root (m) | E_ori (rad) | E_joint (rad) |";
  out << "\n|---|";
  for (int c = 0; c < kNumCategories; ++c) out << "---|---|---|---|";
  out << "\n";
  if (paper) {
    out << "| paper, Table 3 (Ours) |";
    for (const PaperFigures& p : kPaperOurs) {
      out << " " << fixed(100 * p.success, 0) << " % | " << fixed(p.root_position_error_m, 3) << " | - | "
          << fixed(p.joint_error_rad, 3) << " |";
    }
    out << "\n";
  }
  for (const MethodResult& m : methods) {
    out << "| " << m.method << " |";
    for (const auto& c : m.cells) {
      if (c.sequences == 0) {
        out << " - | - | - | - |";
        continue;
      }
      out << " " << fixed(100 * c.success_rate(), 0) << " % (" << c.successes << "/" << c.sequences << ") | "
          << fixed(c.root_position_error_m, 3) << " | " << fixed(c.root_orientation_error_rad, 3) << " | "
          << fixed(c.joint_error_rad, 3) << " |";
    }
    out << "\n";
  }
  return out.str();
}

std::string table_csv(const std::vector<MethodResult>& methods) {
  std::ostringstream out;
  out << "kind,method,category,sequence,sequences,success_rate,root_position_error_m,root_orientation_error_rad,"
         "joint_error_rad,survived_s,duration_s,ended_by\n";
  for (const MethodResult& m : methods) {
    for (int c = 0; c < kNumCategories; ++c) {
      const auto& cell = m.cells[static_cast<std::size_t>(c)];
      if (cell.sequences == 0) continue;
      out << "category," << m.method << "," << category_name(static_cast<Category>(c)) << ",," << cell.sequences << ","
          << fixed(cell.success_rate(), 4) << "," << fixed(cell.root_position_error_m, 5) << ","
          << fixed(cell.root_orientation_error_rad, 5) << "," << fixed(cell.joint_error_rad, 5) << ",,,\n";
    }
    for (const SequenceResult& s : m.sequences) {
      out << "sequence," << m.method << "," << category_name(s.category) << "," << s.name << ",1," << (s.success ? 1 : 0)
          << "," << fixed(s.play.root_error_m, 5) << "," << fixed(s.play.root_orientation_error_rad, 5) << ","
          << fixed(s.play.joint_error_rad, 5) << "," << fixed(s.play.survived_s, 3) << "," << fixed(s.play.duration_s, 3)
          << "," << s.play.ended_by << "\n";
    }
  }
  return out.str();
}

core::Image radar_plot(const std::vector<MethodResult>& methods, const std::string& title) {
  // axes: per category with sequences, success / root position / joint error
  struct Axis {
    int category;
    int metric;  // 0 success, 1 root position, 2 joint
  };
  static constexpr double kWorstRoot = 1.0, kWorstJoint = 0.5;  // m, rad: scored 0 at or beyond
  std::vector<Axis> axes;
  for (int c = 0; c < kNumCategories; ++c) {
    const bool any = std::any_of(methods.begin(), methods.end(), [c](const MethodResult& m) {
      return m.cells[static_cast<std::size_t>(c)].sequences > 0;
    });
    if (any) for (int k = 0; k < 3; ++k) axes.push_back({c, k});
  }
  core::Image img(720, 640);
  core::draw_text(img, img.width / 2, 12, title, core::colors::kBlack, 2, core::HAlign::kCenter);
  const int cx = 330, cy = 340, radius = 220;
  if (axes.size() < 3) {
    core::draw_text(img, cx, cy, "no categories to plot", core::colors::kGrey, 2, core::HAlign::kCenter, core::VAlign::kMiddle);
    return img;
  }
  const double step = 2 * M_PI / static_cast<double>(axes.size());
  auto at = [&](std::size_t i, double r) {
    const double a = -M_PI / 2 + step * static_cast<double>(i);
    return std::pair<int, int>{cx + static_cast<int>(std::lround(r * radius * std::cos(a))),
                               cy + static_cast<int>(std::lround(r * radius * std::sin(a)))};
  };
  for (double ring : {0.25, 0.5, 0.75, 1.0}) {
    for (std::size_t i = 0; i < axes.size(); ++i) {
      const auto [x0, y0] = at(i, ring);
      const auto [x1, y1] = at((i + 1) % axes.size(), ring);
      img.draw_line(x0, y0, x1, y1, core::colors::kLightGrey);
    }
  }
  static const char* kMetric[] = {"succ", "E_root", "E_joint"};
  for (std::size_t i = 0; i < axes.size(); ++i) {
    const auto [x, y] = at(i, 1.0);
    img.draw_line(cx, cy, x, y, core::colors::kLightGrey);
    const auto [lx, ly] = at(i, 1.13);
    const std::string label = std::string(category_name(static_cast<Category>(axes[i].category))) + " " + kMetric[axes[i].metric];
    core::draw_text(img, lx, ly, label, core::colors::kBlack, 1, core::HAlign::kCenter, core::VAlign::kMiddle);
  }
  auto score = [&](const MethodResult& m, const Axis& a) {
    const auto& c = m.cells[static_cast<std::size_t>(a.category)];
    if (c.sequences == 0) return 0.0;
    if (a.metric == 0) return c.success_rate();
    if (a.metric == 1) return 1 - std::min(c.root_position_error_m / kWorstRoot, 1.0);
    return 1 - std::min(c.joint_error_rad / kWorstJoint, 1.0);
  };
  for (std::size_t k = 0; k < methods.size(); ++k) {
    const core::Rgb color = core::palette(static_cast<int>(k));
    for (std::size_t i = 0; i < axes.size(); ++i) {
      const auto [x0, y0] = at(i, score(methods[k], axes[i]));
      const auto [x1, y1] = at((i + 1) % axes.size(), score(methods[k], axes[(i + 1) % axes.size()]));
      img.draw_line(x0, y0, x1, y1, color, 2);
      img.fill_circle(x0, y0, 3, color);
    }
    img.fill_rect(20, img.height - 24 - 16 * static_cast<int>(methods.size() - k), 12, 10, color);
    core::draw_text(img, 38, img.height - 24 - 16 * static_cast<int>(methods.size() - k), methods[k].method, core::colors::kBlack);
  }
  core::draw_text(img, img.width - 10, img.height - 20,
                  "outward is better: success; errors as 1 - err/worst (worst 1 m, 0.5 rad)", core::colors::kGrey, 1,
                  core::HAlign::kRight);
  return img;
}

}  // namespace scenebot::rl
