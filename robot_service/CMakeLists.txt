# robot_service/: the G1 bridge (docs/ROBOT_SERVICE.md). The safety state machine and the wire helpers
# are the library `scenebot_robot` (pure, no clock, tested in process); `scenebot-robot` puts them on
# rt/lowcmd / rt/lowstate. Lean on purpose: DDS (scenebot::common's transport) and Eigen only, no MuJoCo,
# PCL or libtorch, so it builds for the robot's arm64 computer.
add_library(scenebot_robot STATIC src/safety.cpp src/wire.cpp)
add_library(scenebot::robot ALIAS scenebot_robot)
target_include_directories(scenebot_robot PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(scenebot_robot PUBLIC scenebot::common Eigen3::Eigen)

add_executable(scenebot-robot src/robot_main.cpp)
target_link_libraries(scenebot-robot PRIVATE scenebot::robot CLI11::CLI11)
