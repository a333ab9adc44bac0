#pragma once
// The `scenebot` subcommands. Each registers itself on the app; its callback stores the exit code.

#include <CLI/CLI.hpp>

#include <filesystem>
#include <system_error>
#include <utility>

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
