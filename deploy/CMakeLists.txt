# deploy/: what runs on the laptop and the robot around the services: the launcher and its launch
# files (launch/), systemd units (systemd/), configs (config/), the standing clip (motions/), and the
# operator's teleop library (the `scenebot teleop` command itself is in trainer/cli/).
# the teleop's keys and its view of the robot bridge: its own library (DDS only), so its tests link it
# without the trainer
add_library(scenebot_teleop STATIC src/teleop.cpp)
target_include_directories(scenebot_teleop PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(scenebot_teleop PUBLIC scenebot::common)

# scenebot-launch: starts, watches and restarts the services of a launch file (deploy/launch/); the
# launch-file reader is its own library so the tests and the fuzz target call it in process.
add_library(scenebot_launch_file STATIC src/launch_file.cpp)
target_include_directories(scenebot_launch_file PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(scenebot_launch_file PUBLIC scenebot::common)
add_executable(scenebot-launch src/launch_main.cpp)
target_link_libraries(scenebot-launch PRIVATE scenebot_launch_file CLI11::CLI11)
