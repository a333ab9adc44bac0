// scenebot: the project's command-line entry point. Every stage is a subcommand.
#include <CLI/CLI.hpp>

#include <iostream>

#include "commands.hpp"
#include "scenebot/core/config.hpp"
#include "scenebot/motion/motion.hpp"

int main(int argc, char** argv) {
  CLI::App app{"SceneBot: one learned controller for the Unitree G1 across free space, terrain and objects"};
  app.require_subcommand(1);
  int exit_code = 0;
  scenebot::cli::add_demo_command(app, exit_code);
  scenebot::cli::add_retarget_command(app, exit_code);
  scenebot::cli::add_reconstruct_command(app, exit_code);
  scenebot::cli::add_train_command(app, exit_code);
  scenebot::cli::add_play_command(app, exit_code);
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
