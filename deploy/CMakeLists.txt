# deploy/: launch files, the launcher, and the `scenebot` command (demo and, later, every stage).
add_executable(scenebot src/scenebot_main.cpp)
target_link_libraries(scenebot PRIVATE scenebot::sim scenebot::common CLI11::CLI11)
