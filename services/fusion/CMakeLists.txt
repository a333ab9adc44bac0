# scenebot-fusion: root state from the pelvis IMU and the odometry; MRPT holds the SE(3) poses.
find_package(MRPT 2.5 REQUIRED COMPONENTS poses)
add_library(scenebot_state_fusion STATIC src/state_fusion.cpp)
target_include_directories(scenebot_state_fusion PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(scenebot_state_fusion PUBLIC scenebot::common PRIVATE mrpt::poses)
add_executable(scenebot-fusion src/fusion_main.cpp)
target_link_libraries(scenebot-fusion PRIVATE scenebot_state_fusion CLI11::CLI11)
