// Scene folder output (MJCF, label track, graph JSON, trajectories) and the YAML config.
#include <yaml-cpp/yaml.h>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <stdexcept>

#include "scenebot/core/image.hpp"
#include "scenebot/core/yaml_fields.hpp"
#include "scenebot/motion/formats.hpp"
#include "scenebot/motion/label_track.hpp"
#include "scenebot/robot/g1.hpp"
#include "scenebot/scene/scene.hpp"
#include "scenebot/sim/motion_kinematics.hpp"
#include "scenebot/sim/mujoco.hpp"
#include "scenebot/sim/render.hpp"

namespace scenebot::scene {
namespace {

namespace fs = std::filesystem;

// Writes a text file through a temporary and a rename: a failed export leaves no partial file.
void write_text(const fs::path& path, const std::string& text) {
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary);
    if (!out) throw std::runtime_error(tmp.string() + ": cannot write");
    out << text;
    if (!out) throw std::runtime_error(tmp.string() + ": write failed");
  }
  fs::rename(tmp, path);
}

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

std::string vec(const Eigen::Vector3d& v) { return num(v.x()) + " " + num(v.y()) + " " + num(v.z()); }
std::string quat(const Eigen::Quaterniond& q) {
  return num(q.w()) + " " + num(q.x()) + " " + num(q.y()) + " " + num(q.z());
}

// Our G1 without its keyframe: the scene declares the keyframe for robot and object together.
std::string g1_without_keyframe() {
  std::ifstream in(robot::g1::asset_path("g1.xml"));
  if (!in) throw std::runtime_error(robot::g1::asset_path("g1.xml") + ": cannot read");
  std::stringstream ss;
  ss << in.rdbuf();
  std::string xml = ss.str();
  const auto a = xml.find("<keyframe>");
  const auto b = xml.find("</keyframe>");
  if (a != std::string::npos && b != std::string::npos) xml.erase(a, b + std::string("</keyframe>").size() - a);
  return xml;
}

std::string scene_xml(const Reconstruction& r, const motion::RobotMotion& m) {
  std::ostringstream x;
  x << "<!-- SceneBot hindsight scene reconstruction: the G1, the terrain its motion needs (static boxes),\n"
       "     and the object it carries (a free body; reference trajectory in object_trajectory.csv). -->\n";
  x << "<mujoco model=\"scenebot_scene\">\n  <include file=\"g1.xml\"/>\n";
  x << "  <visual>\n    <headlight ambient=\"0.4 0.4 0.4\" diffuse=\"0.6 0.6 0.6\" specular=\"0 0 0\"/>\n"
       "    <global azimuth=\"150\" elevation=\"-20\" offwidth=\"1280\" offheight=\"720\"/>\n  </visual>\n";
  x << "  <worldbody>\n    <light name=\"sun\" pos=\"0 0 4\" dir=\"0 0 -1\" directional=\"true\" diffuse=\"0.6 0.6 "
       "0.6\"/>\n";
  x << "    <geom name=\"floor\" type=\"plane\" size=\"0 0 0.05\" rgba=\"0.55 0.6 0.65 1\"/>\n";
  for (std::size_t i = 0; i < r.terrain.size(); ++i) {
    const TerrainBox& b = r.terrain[i];
    const Eigen::Vector2d c = 0.5 * (b.min + b.max), h = 0.5 * (b.max - b.min);
    x << "    <geom name=\"terrain_" << i << "\" type=\"box\" pos=\"" << num(c.x()) << " " << num(c.y()) << " "
      << num(0.5 * b.top_m) << "\" size=\"" << num(h.x()) << " " << num(h.y()) << " " << num(0.5 * b.top_m)
      << "\" rgba=\"" << (b.seat ? "0.75 0.55 0.35 1" : "0.45 0.55 0.75 1") << "\"/>\n";
  }
  if (r.object) {
    const ObjectModel& o = *r.object;
    // solid box; g1.xml sets inertiafromgeom="false", so the inertia is explicit
    const Eigen::Vector3d d2 = o.size_m.cwiseProduct(o.size_m);
    const Eigen::Vector3d inertia =
        o.mass_kg / 12.0 * Eigen::Vector3d(d2.y() + d2.z(), d2.x() + d2.z(), d2.x() + d2.y());
    x << "    <body name=\"object\" pos=\"" << vec(o.pos_w.front()) << "\" quat=\"" << quat(o.quat_w.front()) << "\">\n"
      << "      <freejoint name=\"object_joint\"/>\n"
      << "      <inertial pos=\"0 0 0\" mass=\"" << num(o.mass_kg) << "\" diaginertia=\"" << vec(inertia)
      << "\"/>\n"
      // the sides grip_m inside each palm: the estimate's extent across the hands plus 2 grip_m
      << "      <geom name=\"object_geom\" type=\"box\" size=\""
      << vec(0.5 * o.size_m + Eigen::Vector3d(0, o.grip_m, 0)) << "\" rgba=\"0.85 0.65 0.3 1\"/>\n"
      << "      <site name=\"object_plate_left\" pos=\"0 " << num(0.5 * o.size_m.y() + o.grip_m)
      << " 0\" size=\"0.02\"/>\n"
      << "      <site name=\"object_plate_right\" pos=\"0 " << num(-0.5 * o.size_m.y() - o.grip_m)
      << " 0\" size=\"0.02\"/>\n"
      << "    </body>\n";
  }
  x << "  </worldbody>\n";
  // the first frame as the keyframe: robot (free joint + 29 joints) then the object
  x << "  <keyframe>\n    <key name=\"default\" qpos=\"" << vec(m.root_pos_w.front()) << " "
    << quat(m.root_quat_w.front());
  for (int j = 0; j < m.joint_pos.front().size(); ++j) x << " " << num(m.joint_pos.front()[j]);
  if (r.object) x << " " << vec(r.object->pos_w.front()) << " " << quat(r.object->quat_w.front());
  x << "\"/>\n  </keyframe>\n</mujoco>\n";
  return x.str();
}

std::string graph_json(const Reconstruction& r) {
  nlohmann::json j;
  j["fps"] = r.fps;
  j["frames"] = r.frames;
  j["robot_nodes"] = nlohmann::json::array();
  for (int l = 0; l < kNumLinks; ++l) j["robot_nodes"].push_back(link_name(l));
  j["scene_nodes"] = {"terrain", "object"};
  j["edges"] = nlohmann::json::array();
  for (const Edge& e : r.edges) {
    nlohmann::json je{{"link", link_name(e.link)},
                      {"scene", e.scene == kTerrain ? "terrain" : "object"},
                      {"begin_frame", e.begin},
                      {"end_frame", e.end},
                      {"still_begin_frame", e.still_begin},
                      {"still_end_frame", e.still_end},
                      {"begin_s", e.begin / r.fps},
                      {"end_s", e.end / r.fps},
                      {"position_w", {e.position_w.x(), e.position_w.y(), e.position_w.z()}},
                      {"pruned", e.pruned}};
    if (e.support >= 0) je["terrain_box"] = e.support;
    if (e.pruned) je["prune_reason"] = e.prune_reason;
    j["edges"].push_back(je);
  }
  j["terrain"] = nlohmann::json::array();
  for (const TerrainBox& b : r.terrain) {
    j["terrain"].push_back({{"min_xy", {b.min.x(), b.min.y()}},
                            {"max_xy", {b.max.x(), b.max.y()}},
                            {"top_m", b.top_m},
                            {"seat", b.seat},
                            {"edges", b.edges}});
  }
  if (r.object) {
    const ObjectModel& o = *r.object;
    j["object"] = {{"size_m", {o.size_m.x(), o.size_m.y(), o.size_m.z()}},
                   {"grip_m", o.grip_m},
                   {"mass_kg", o.mass_kg},
                   {"grasp_begin_frame", o.grasp_begin},
                   {"grasp_end_frame", o.grasp_end}};
  }
  return j.dump(2) + "\n";
}

std::string object_csv(const Reconstruction& r) {
  std::ostringstream x;
  x << "# frame,time_s,x,y,z,qw,qx,qy,qz,grasped\n";
  const ObjectModel& o = *r.object;
  for (std::size_t f = 0; f < o.pos_w.size(); ++f) {
    const int fi = static_cast<int>(f);
    x << f << "," << num(fi / r.fps) << "," << num(o.pos_w[f].x()) << "," << num(o.pos_w[f].y()) << ","
      << num(o.pos_w[f].z()) << "," << num(o.quat_w[f].w()) << "," << num(o.quat_w[f].x()) << ","
      << num(o.quat_w[f].y()) << "," << num(o.quat_w[f].z()) << "," << (fi >= o.grasp_begin && fi < o.grasp_end ? 1 : 0)
      << "\n";
  }
  return x.str();
}

// The frame a picture shows: the middle of the first terrain contact above the floor, else of
// the grasp, else the middle of the clip.
int picture_frame(const Reconstruction& r) {
  for (const Edge& e : r.edges) {
    if (!e.pruned && e.scene == kTerrain) return (e.begin + e.end) / 2;
  }
  if (r.object) return (r.object->grasp_begin + r.object->grasp_end) / 2;
  return r.frames / 2;
}

// elevation.png, contacts.png and render.png; rendering needs EGL, the two plots do not.
std::vector<std::string> write_pictures(const Reconstruction& r, const motion::RobotMotion& m, const fs::path& dir,
                                        std::string& note) {
  std::vector<std::string> written;
  std::vector<core::MapMarker> markers;
  for (const Edge& e : r.edges) {
    if (e.pruned) continue;
    markers.push_back({e.position_w.x(), e.position_w.y(),
                       e.scene == kTerrain ? core::Rgb{230, 120, 30} : core::Rgb{40, 110, 220}, 3,
                       e.scene == kTerrain ? "terrain contact" : "object contact"});
  }
  const ElevationMap& em = r.elevation;
  core::write_png(core::plot_heightmap(em.height_m, em.nx, em.ny, em.resolution_m, em.origin.x(), em.origin.y(),
                                       "Reconstructed terrain (elevation, m)", markers),
                  (dir / "elevation.png").string());
  written.push_back((dir / "elevation.png").string());

  std::vector<std::string> rows;
  std::vector<std::vector<std::uint8_t>> timeline(kNumLinks, std::vector<std::uint8_t>(r.labels.size(), 0));
  for (int l = 0; l < kNumLinks; ++l) {
    rows.emplace_back(link_name(l));
    for (std::size_t f = 0; f < r.labels.size(); ++f) {
      if (r.labels[f][control::contact::label_index(static_cast<Link>(l), kObject)]) {
        timeline[static_cast<std::size_t>(l)][f] = 2;
      } else if (r.labels[f][control::contact::label_index(static_cast<Link>(l), kTerrain)]) {
        timeline[static_cast<std::size_t>(l)][f] = 1;
      }
    }
  }
  core::write_png(core::plot_timeline(rows, timeline, r.fps, "Contact labels"), (dir / "contacts.png").string());
  written.push_back((dir / "contacts.png").string());

  try {
    const auto scene = sim::load_model((dir / "scene.xml").string());
    auto data = sim::make_data(scene.get());
    const int f = std::clamp(picture_frame(r), 0, r.frames - 1);
    sim::set_qpos(scene.get(), data.get(), m, f);
    if (r.object) {
      const int adr = scene->jnt_qposadr[sim::require_id(scene.get(), mjOBJ_JOINT, "object_joint")];
      const auto ff = static_cast<std::size_t>(f);
      for (int k = 0; k < 3; ++k) data->qpos[adr + k] = r.object->pos_w[ff][k];
      data->qpos[adr + 3] = r.object->quat_w[ff].w();
      data->qpos[adr + 4] = r.object->quat_w[ff].x();
      data->qpos[adr + 5] = r.object->quat_w[ff].y();
      data->qpos[adr + 6] = r.object->quat_w[ff].z();
    }
    mj_forward(scene.get(), data.get());
    std::vector<sim::Marker> spheres;
    for (int l = 0; l < kNumLinks; ++l) {
      const auto& lab = r.labels[static_cast<std::size_t>(f)];
      const std::size_t on_terrain = control::contact::label_index(static_cast<Link>(l), kTerrain),
                        on_object = control::contact::label_index(static_cast<Link>(l), kObject);
      if (!lab[on_terrain] && !lab[on_object]) continue;
      const Eigen::Vector3d& q = r.link_points[static_cast<std::size_t>(f)][static_cast<std::size_t>(l)];
      spheres.push_back({{q.x(), q.y(), q.z()},
                         0.035,
                         lab[on_object] ? std::array<float, 4>{0.15f, 0.45f, 0.9f, 1.0f}
                                        : std::array<float, 4>{0.95f, 0.5f, 0.1f, 1.0f}});
    }
    sim::OffscreenRenderer renderer(scene.get(), 800, 600);
    std::vector<std::uint8_t> rgb;
    const auto& root = m.root_pos_w[static_cast<std::size_t>(f)];
    renderer.render(data.get(), sim::RenderCamera::framing({root.x(), root.y(), root.z()}, 1.6), spheres, rgb);
    core::write_png(core::Image::from_rgb(renderer.width(), renderer.height(), std::move(rgb)),
                    (dir / "render.png").string());
    written.push_back((dir / "render.png").string());
  } catch (const std::runtime_error& e) {
    note = std::string("render.png skipped: ") + e.what();
  }
  return written;
}

}  // namespace

std::vector<std::string> export_scene(const Reconstruction& r, const motion::RobotMotion& m, const std::string& dir,
                                      const SceneConfig&) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw std::runtime_error(dir + ": cannot create the folder (" + ec.message() + ")");
  std::vector<std::string> written;
  auto put = [&](const std::string& name, const std::string& text) {
    const fs::path path = fs::path(dir) / name;
    write_text(path, text);
    written.push_back(path.string());
  };
  put("g1.xml", g1_without_keyframe());
  put("scene.xml", scene_xml(r, m));
  put("labels.csv", motion::format_labels_csv(r.labels, r.fps));
  put("graph.json", graph_json(r));
  if (r.object) put("object_trajectory.csv", object_csv(r));
  const std::string motion_path = (fs::path(dir) / "motion.csv").string();
  motion::write_g1_csv(m, motion_path);
  written.push_back(motion_path);
  std::string note;
  for (auto& f : write_pictures(r, m, dir, note)) written.push_back(std::move(f));
  if (!note.empty()) std::fprintf(stderr, "%s\n", note.c_str());
  return written;
}

SceneConfig load_scene_config(const std::string& path) {
  const YAML::Node root = config::load_yaml_file(path);
  SceneConfig c;
  const YAML::Node node = config::yaml_section(root, "scene", path);
  if (!node) return c;
  const std::pair<const char*, double*> fields[] = {{"contact_speed_m_s", &c.contact_speed_m_s},
                                                    {"release_speed_m_s", &c.release_speed_m_s},
                                                    {"contact_accel_m_s2", &c.contact_accel_m_s2},
                                                    {"min_contact_s", &c.min_contact_s},
                                                    {"ground_height_m", &c.ground_height_m},
                                                    {"support_window_s", &c.support_window_s},
                                                    {"support_tolerance_m", &c.support_tolerance_m},
                                                    {"seat_max_pelvis_over_feet_m", &c.seat_max_pelvis_over_feet_m},
                                                    {"seat_min_height_m", &c.seat_min_height_m},
                                                    {"hand_support_body_travel_m", &c.hand_support_body_travel_m},
                                                    {"foot_patch_m", &c.foot_patch_m},
                                                    {"hand_patch_m", &c.hand_patch_m},
                                                    {"seat_patch_m", &c.seat_patch_m},
                                                    {"merge_height_m", &c.merge_height_m},
                                                    {"merge_gap_m", &c.merge_gap_m},
                                                    {"carve_margin_m", &c.carve_margin_m},
                                                    {"limb_radius_m", &c.limb_radius_m},
                                                    {"approach_s", &c.approach_s},
                                                    {"approach_depth_m", &c.approach_depth_m},
                                                    {"grasp_min_lift_m", &c.grasp_min_lift_m},
                                                    {"resolution_m", &c.resolution_m},
                                                    {"grasp_min_s", &c.grasp_min_s},
                                                    {"grasp_separation_min_m", &c.grasp_separation_min_m},
                                                    {"grasp_separation_max_m", &c.grasp_separation_max_m},
                                                    {"grasp_separation_tolerance_m", &c.grasp_separation_tolerance_m},
                                                    {"grasp_min_travel_m", &c.grasp_min_travel_m},
                                                    {"friction", &c.friction},
                                                    {"seat_min_pelvis_behind_feet_m", &c.seat_min_pelvis_behind_feet_m},
                                                    {"seat_min_com_off_feet_m", &c.seat_min_com_off_feet_m},
                                                    {"object_mass_kg", &c.object_mass_kg},
                                                    {"object_depth_m", &c.object_depth_m},
                                                    {"object_grip_m", &c.object_grip_m},
                                                    {"object_min_aspect", &c.object_min_aspect},
                                                    {"object_max_height_m", &c.object_max_height_m}};
  config::Fields f(node, path, "scene");
  for (const auto& [name, ptr] : fields) f.get<double>(name, *ptr, config::non_negative, "must be >= 0");
  f.finish();
  if (c.resolution_m < 0.005) {
    throw config::ConfigError((node["resolution_m"] ? f.where(node["resolution_m"]) : path) +
                              ": field 'scene.resolution_m': below 5 mm");
  }
  return c;
}

}  // namespace scenebot::scene
