// scenebot: the project's command-line entry point. Every stage is a subcommand.
#include <CLI/CLI.hpp>

#include <unistd.h>

#include <cstdlib>
#include <iostream>

#include "commands.hpp"
#include "scenebot/core/config.hpp"
#include "scenebot/motion/motion.hpp"

namespace {

// libtorch's OpenMP workers spin after every parallel region (libgomp's default wait policy), and
// in `scenebot train` they spin on the two cores the rollout threads then need: measured on the
// walk_many recipe, 2 cores, 78 iterations each, PASSIVE gave 5,139 rollout samples/s vs 4,428
// (update time unchanged). libgomp reads the variable when it is loaded, before main, so the
// process re-executes itself once with it set; a value the user sets is kept.
void passive_openmp(char** argv) {
  if (std::getenv("OMP_WAIT_POLICY") != nullptr) return;
  ::setenv("OMP_WAIT_POLICY", "PASSIVE", 1);
  ::execv("/proc/self/exe", argv);  // returns only on failure: then run on as we are
}

}  // namespace

int main(int argc, char** argv) {
  passive_openmp(argv);
  CLI::App app{"SceneBot: one learned controller for the Unitree G1 across free space, terrain and objects"};
  app.require_subcommand(1);
  int exit_code = 0;
  scenebot::cli::add_demo_command(app, exit_code);
  scenebot::cli::add_retarget_command(app, exit_code);
  scenebot::cli::add_reconstruct_command(app, exit_code);
  scenebot::cli::add_check_command(app, exit_code);
  scenebot::cli::add_reference_file_command(app, exit_code);
  scenebot::cli::add_train_command(app, exit_code);
  scenebot::cli::add_play_command(app, exit_code);
  scenebot::cli::add_mpc_command(app, exit_code);
  scenebot::cli::add_teleop_command(app, exit_code);
  scenebot::cli::add_eval_command(app, exit_code);
  scenebot::cli::add_render_command(app, exit_code);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const scenebot::config::ConfigError& e) {
    std::cerr << "scenebot: " << e.what() << std::endl;
    return 2;
  } catch (const scenebot::motion::FormatError& e) {
    std::cerr << "scenebot: " << e.what() << std::endl;
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "scenebot: " << e.what() << std::endl;
    return 1;
  }
  return exit_code;
}
