# scenebot-policy: the exported policy on Eigen (no libtorch, no MuJoCo), 50 Hz joint targets.
add_library(scenebot_policy_runner STATIC src/policy_runner.cpp)
target_include_directories(scenebot_policy_runner PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(scenebot_policy_runner PUBLIC scenebot::common)
add_executable(scenebot-policy src/policy_main.cpp)
target_link_libraries(scenebot-policy PRIVATE scenebot_policy_runner CLI11::CLI11)
