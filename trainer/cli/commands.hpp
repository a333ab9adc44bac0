#pragma once
// The `scenebot` subcommands. Each registers itself on the app; its callback stores the exit code.

#include <CLI/CLI.hpp>

#include <filesystem>
#include <functional>
#include <string>
#include <system_error>
#include <utility>

namespace scenebot::sim {
struct MpcOptions;
struct MpcStats;
class TrackingEnv;
}  // namespace scenebot::sim
namespace scenebot::rl {
struct Clip;
struct EnvConfig;
struct PlayResult;
}  // namespace scenebot::rl

namespace scenebot::cli {

/// Removes a scratch folder when it goes out of scope, also when the work in it throws; an empty
/// path removes nothing (the user named the folder: it stays).
class ScratchFolder final {
 public:
  explicit ScratchFolder(std::filesystem::path dir) : dir_(std::move(dir)) {}
  ScratchFolder(const ScratchFolder&) = delete;
  ScratchFolder& operator=(const ScratchFolder&) = delete;
  ~ScratchFolder() {
    std::error_code ignored;
    if (!dir_.empty()) std::filesystem::remove_all(dir_, ignored);
  }
  const std::filesystem::path& dir() const { return dir_; }

 private:
  std::filesystem::path dir_;
};

/// The sampling MPC's options as flags of `cmd`, each named `prefix` + its name: "--" for
/// `scenebot mpc` (--rollouts), "--mpc-" where the MPC runs beside other work (--mpc-rollouts).
void add_mpc_options(CLI::App* cmd, sim::MpcOptions& options, const std::string& prefix);

/// The labelled contacts a run showed, and what its category's success asks for: "74 % of
/// labelled, seat touched" ("-" for a clip without labels).
std::string contacts_summary(const rl::PlayResult& r);

/// rl::play_mpc with a progress bar on the terminal ("mpc CLIP"); `observer` is rl::StepObserver.
rl::PlayResult play_mpc_with_progress(const rl::Clip& clip, const sim::MpcOptions& options, const rl::EnvConfig& env,
                                      sim::MpcStats* stats = nullptr,
                                      const std::function<void(const sim::TrackingEnv&)>& observer = {});

void add_demo_command(CLI::App& app, int& exit_code);
void add_retarget_command(CLI::App& app, int& exit_code);
void add_reconstruct_command(CLI::App& app, int& exit_code);
void add_check_command(CLI::App& app, int& exit_code);
void add_reference_file_command(CLI::App& app, int& exit_code);
void add_train_command(CLI::App& app, int& exit_code);
void add_play_command(CLI::App& app, int& exit_code);
void add_mpc_command(CLI::App& app, int& exit_code);
void add_teleop_command(CLI::App& app, int& exit_code);
void add_eval_command(CLI::App& app, int& exit_code);
void add_render_command(CLI::App& app, int& exit_code);

}  // namespace scenebot::cli
