#pragma once
// Machine-readable figures for bench/run_all: each benchmark prints its own table for people and,
// for every ratio against its in-run baseline, calls report_ratio(). When SCENEBOT_BENCH_JSON names
// a file, the ratio is appended to it as one JSON object per line:
//   {"bench": "env", "metric": "TrackingEnv vs bare mj_step", "ratio": 0.92, "baseline": "bare mj_step + PD",
//    "goal": ">= 0.85", "met": true}
// `goal_min` / `goal_max` (NaN: none) say which ratios meet the target.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace scenebot::bench {

inline std::string json_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    if (static_cast<unsigned char>(c) >= 0x20) out += c;
  }
  return out;
}

inline void report_ratio(const std::string& bench, const std::string& metric, double ratio, const std::string& baseline,
                         double goal_min = NAN, double goal_max = NAN) {
  const char* path = std::getenv("SCENEBOT_BENCH_JSON");
  if (path == nullptr || *path == '\0') return;
  std::FILE* f = std::fopen(path, "a");
  if (f == nullptr) {
    std::fprintf(stderr, "SCENEBOT_BENCH_JSON: cannot append to %s\n", path);
    return;
  }
  std::string goal;
  char buf[64];
  if (!std::isnan(goal_min)) std::snprintf(buf, sizeof buf, ">= %g", goal_min), goal = buf;
  if (!std::isnan(goal_max)) std::snprintf(buf, sizeof buf, "%s<= %g", goal.empty() ? "" : ", ", goal_max), goal += buf;
  const bool met = (std::isnan(goal_min) || ratio >= goal_min) && (std::isnan(goal_max) || ratio <= goal_max);
  std::fprintf(f, "{\"bench\": \"%s\", \"metric\": \"%s\", \"ratio\": %s, \"baseline\": \"%s\", \"goal\": \"%s\", \"met\": %s}\n",
               json_escape(bench).c_str(), json_escape(metric).c_str(),
               std::isfinite(ratio) ? std::to_string(ratio).c_str() : "null", json_escape(baseline).c_str(),
               goal.c_str(), goal.empty() ? "null" : met ? "true" : "false");
  std::fclose(f);
}

}  // namespace scenebot::bench
