# deploy/: launch files, the launcher, and the `scenebot` command (demo and every stage).
# the teleop's keys and its view of the robot bridge: its own library (DDS only), so its tests link it
# without the trainer
add_library(scenebot_teleop STATIC src/teleop.cpp)
target_include_directories(scenebot_teleop PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(scenebot_teleop PUBLIC scenebot::common)

add_executable(scenebot src/scenebot_main.cpp src/cmd_demo.cpp src/cmd_retarget.cpp src/cmd_reconstruct.cpp src/cmd_check.cpp src/cmd_reference_file.cpp src/cmd_train.cpp src/cmd_play.cpp src/cmd_teleop.cpp src/cmd_eval.cpp src/eval_dds.cpp src/cmd_render.cpp)
target_link_libraries(scenebot PRIVATE scenebot_teleop scenebot::learner scenebot::trainer scenebot::sim scenebot::common CLI11::CLI11)
target_compile_definitions(scenebot PRIVATE SCENEBOT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

# scenebot-launch: starts, watches and restarts the services of a launch file (deploy/launch/); the
# launch-file reader is its own library so the tests and the fuzz target call it in process.
add_library(scenebot_launch_file STATIC src/launch_file.cpp)
target_include_directories(scenebot_launch_file PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(scenebot_launch_file PUBLIC scenebot::common)
add_executable(scenebot-launch src/launch_main.cpp)
target_link_libraries(scenebot-launch PRIVATE scenebot_launch_file CLI11::CLI11)
