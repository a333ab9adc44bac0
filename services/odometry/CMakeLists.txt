# services/odometry/: LiDAR-inertial odometry (docs/ODOMETRY.md). The library holds the estimator
# (no DDS, no MuJoCo, no PCL: Eigen only) so tests and benchmarks drive it in process; the executable
# `scenebot-odometry` moves it onto the wire.
add_library(scenebot_odometry STATIC src/g1_sensors.cpp src/voxel_map.cpp src/lio_estimator.cpp
                                     src/odometry_config.cpp)
add_library(scenebot::odometry ALIAS scenebot_odometry)
target_include_directories(scenebot_odometry PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(scenebot_odometry PUBLIC scenebot::common Eigen3::Eigen yaml-cpp)

add_executable(scenebot-odometry src/odometry_main.cpp)
target_link_libraries(scenebot-odometry PRIVATE scenebot::odometry CLI11::CLI11)
