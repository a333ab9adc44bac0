#pragma once
// The `scenebot` subcommands. Each registers itself on the app; its callback stores the exit code.

#include <CLI/CLI.hpp>

namespace scenebot::cli {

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
