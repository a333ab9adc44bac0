#include "scenebot/rl/eval.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <stdexcept>

#include "yaml_fields.hpp"

namespace scenebot::rl {
namespace {

std::string fixed(double v, int decimals) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

// the CSV's trials and trial_success_rate columns (empty without trials)
std::string trial_columns(int trials, double rate) {
  return trials > 0 ? std::to_string(trials) + "," + fixed(rate, 4) : std::string(",");
}

/// A CSV field (RFC 4180): quoted where it holds a comma, a quote or a line break.
std::string csv_field(const std::string& v) {
  if (v.find_first_of(",\"\n\r") == std::string::npos) return v;
  std::string out = "\"";
  for (char ch : v) out += ch == '"' ? std::string("\"\"") : std::string(1, ch);
  return out + "\"";
}

}  // namespace

const char* category_name(Category c) {
  switch (c) {
    case Category::kFree:
      return "free";
    case Category::kTerrain:
      return "terrain";
    case Category::kObject:
      return "object";
    case Category::kSit:
      return "sit";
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
    f.get<std::string>(
        "category", category,
        [](const std::string& c) { return c == "free" || c == "terrain" || c == "object" || c == "sit"; },
        "expected free, terrain, object or sit");
    if (category.empty()) throw ConfigError(f.where(seqs[i]) + ": field '" + prefix + ".category': missing");
    s.category = category == "free"      ? Category::kFree
                 : category == "terrain" ? Category::kTerrain
                 : category == "object"  ? Category::kObject
                                         : Category::kSit;
    s.clip = read_clip(f, seqs[i], base, prefix);
    suite.sequences.push_back(std::move(s));
  }
  return suite;
}

std::vector<EvalClip> prepare_suite(const EvalSuite& suite, const std::string& work_dir,
                                    const std::function<void(const std::string&)>& log) {
  TrainConfig loader;
  loader.source = suite.source;
  for (const EvalSequence& s : suite.sequences) loader.motions.push_back(s.clip);
  std::vector<Clip> clips = load_clips(loader, (std::filesystem::path(work_dir) / "scenes").string());
  std::vector<EvalClip> out;
  std::size_t next = 0;
  for (const EvalSequence& s : suite.sequences) {  // one clip a sequence, two with `mirror` (the clip, its mirror)
    for (int k = 0; k < (s.clip.mirror ? 2 : 1); ++k, ++next) {
      if (log && (s.clip.reconstruct || !s.clip.generate.empty())) log(clips[next].name + ": " + clips[next].origin);
      out.push_back({s.category, std::move(clips[next])});
    }
  }
  return out;
}

bool success(Category category, const PlayResult& r) {
  if (r.fell) return false;
  switch (category) {
    case Category::kFree:
      return true;
    case Category::kTerrain:
      return r.max_root_height_error_m < 0.2;
    case Category::kObject:
      return r.object_held;
    case Category::kSit:
      return r.seat_touched;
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
  c.trials += r.trials;
  c.trial_successes += r.trial_successes;
  sequences.push_back(std::move(r));
}

MethodResult evaluate(const std::string& method, const Player& player, const std::vector<EvalClip>& clips,
                      const std::function<void(const SequenceResult&)>& progress, const Trials& trials) {
  if (trials.count < 0) throw std::invalid_argument("eval: trials " + std::to_string(trials.count) + " (at least 0)");
  MethodResult m;
  m.method = method;
  for (const EvalClip& c : clips) {
    SequenceResult r;
    r.name = c.clip.name;
    r.category = c.category;
    r.play = player(c.clip, {});
    r.success = success(c.category, r.play);
    for (int k = 1; k <= trials.count; ++k) {
      const Perturbation start{trials.start_noise, trials.seed + static_cast<std::uint64_t>(k - 1)};
      ++r.trials;
      r.trial_successes += success(c.category, player(c.clip, start));
    }
    if (progress) progress(r);
    m.add(std::move(r));
  }
  return m;
}

MethodResult evaluate(const std::string& method, const control::Policy& policy, const std::vector<EvalClip>& clips,
                      const EnvConfig& env, const std::function<void(const SequenceResult&)>& progress,
                      const Trials& trials) {
  return evaluate(
      method, [&](const Clip& clip, const Perturbation& start) { return play(clip, policy, env, 0, {}, start); }, clips,
      progress, trials);
}

std::string table_markdown(const std::vector<MethodResult>& methods, bool paper) {
  std::ostringstream out;
  out << "| method |";
  for (int c = 0; c < kNumCategories; ++c)
    out << " " << category_name(static_cast<Category>(c)) << " succ. | E_root (m) | E_ori (rad) | E_joint (rad) |";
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
      out << " " << fixed(100 * c.success_rate(), 0) << " % (" << c.successes << "/" << c.sequences << ")";
      if (c.trials > 0)
        out << ", " << fixed(100 * c.trial_success_rate(), 0) << " % (" << c.trial_successes << "/" << c.trials
            << ") perturbed";
      out << " | " << fixed(c.root_position_error_m, 3) << " | " << fixed(c.root_orientation_error_rad, 3) << " | "
          << fixed(c.joint_error_rad, 3) << " |";
    }
    out << "\n";
  }
  return out.str();
}

std::string table_csv(const std::vector<MethodResult>& methods) {
  std::ostringstream out;
  out << "kind,method,category,sequence,sequences,success_rate,root_position_error_m,root_orientation_error_rad,"
         "joint_error_rad,survived_s,duration_s,ended_by,trials,trial_success_rate\n";
  for (const MethodResult& m : methods) {
    for (int c = 0; c < kNumCategories; ++c) {
      const auto& cell = m.cells[static_cast<std::size_t>(c)];
      if (cell.sequences == 0) continue;
      out << "category," << csv_field(m.method) << "," << category_name(static_cast<Category>(c)) << ",,"
          << cell.sequences << "," << fixed(cell.success_rate(), 4) << "," << fixed(cell.root_position_error_m, 5)
          << "," << fixed(cell.root_orientation_error_rad, 5) << "," << fixed(cell.joint_error_rad, 5) << ",,,,"
          << trial_columns(cell.trials, cell.trial_success_rate()) << "\n";
    }
    for (const SequenceResult& s : m.sequences) {
      out << "sequence," << csv_field(m.method) << "," << category_name(s.category) << "," << csv_field(s.name) << ",1,"
          << (s.success ? 1 : 0) << "," << fixed(s.play.root_error_m, 5) << ","
          << fixed(s.play.root_orientation_error_rad, 5) << "," << fixed(s.play.joint_error_rad, 5) << ","
          << fixed(s.play.survived_s, 3) << "," << fixed(s.play.duration_s, 3) << "," << s.play.ended_by << ","
          << trial_columns(s.trials, s.trials ? static_cast<double>(s.trial_successes) / s.trials : 0.0) << "\n";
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
    if (any)
      for (int k = 0; k < 3; ++k) axes.push_back({c, k});
  }
  core::Image img(720, 640);
  core::draw_text(img, img.width / 2, 12, title, core::colors::kBlack, 2, core::HAlign::kCenter);
  const int cx = 330, cy = 340, radius = 220;
  if (axes.size() < 3) {
    core::draw_text(img, cx, cy, "no categories to plot", core::colors::kGrey, 2, core::HAlign::kCenter,
                    core::VAlign::kMiddle);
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
    const std::string label =
        std::string(category_name(static_cast<Category>(axes[i].category))) + " " + kMetric[axes[i].metric];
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
    core::draw_text(img, 38, img.height - 24 - 16 * static_cast<int>(methods.size() - k), methods[k].method,
                    core::colors::kBlack);
  }
  core::draw_text(img, img.width - 10, img.height - 20,
                  "outward is better: success; errors as 1 - err/worst (worst 1 m, 0.5 rad)", core::colors::kGrey, 1,
                  core::HAlign::kRight);
  return img;
}

}  // namespace scenebot::rl
