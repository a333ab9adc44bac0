# bench/: benchmarks (not run by ctest). See bench/README.md.

# Round-trip latency of a LowState-sized sample for every vendor pair, beside ddsperf.
add_executable(scenebot-bench-transport transport_latency.cpp transport_local_hop.cpp)
target_link_libraries(scenebot-bench-transport PRIVATE scenebot::common CLI11::CLI11 Threads::Threads)
# transport_local_hop.cpp: one hop in one process, ours against the vendors' own API and generated types
target_include_directories(scenebot-bench-transport PRIVATE ${CMAKE_BINARY_DIR}/idl/gen)
if(SCENEBOT_WITH_CYCLONEDDS)
  target_link_libraries(scenebot-bench-transport PRIVATE CycloneDDS::ddsc)
endif()
if(SCENEBOT_WITH_FASTDDS)
  target_link_libraries(scenebot-bench-transport PRIVATE fastrtps fastcdr)
endif()
# Its like-for-like baselines, spawned by it: a bare ping-pong of the same LowState_ per vendor, on the
# vendor's own generated type (idlc's C, fastddsgen's class; their objects come from scenebot_msgs)
# and API, with no SceneBot transport code.
if(SCENEBOT_WITH_CYCLONEDDS)
  add_executable(scenebot-bench-bare-cyclonedds bare_pingpong_cyclonedds.cpp)
  target_include_directories(scenebot-bench-bare-cyclonedds PRIVATE ${CMAKE_BINARY_DIR}/idl/gen)
  target_link_libraries(scenebot-bench-bare-cyclonedds PRIVATE scenebot_msgs CycloneDDS::ddsc Threads::Threads)
  add_dependencies(scenebot-bench-transport scenebot-bench-bare-cyclonedds)
endif()
if(SCENEBOT_WITH_FASTDDS)
  add_executable(scenebot-bench-bare-fastdds bare_pingpong_fastdds.cpp)
  target_include_directories(scenebot-bench-bare-fastdds PRIVATE ${CMAKE_BINARY_DIR}/idl/gen)
  target_link_libraries(scenebot-bench-bare-fastdds PRIVATE scenebot_msgs fastrtps fastcdr Threads::Threads)
  add_dependencies(scenebot-bench-transport scenebot-bench-bare-fastdds)
endif()

# Retargeted frames per second on one thread, beside the bare MuJoCo cost of one IK iteration.
add_executable(scenebot-bench-retarget retarget_speed.cpp)
target_link_libraries(scenebot-bench-retarget PRIVATE scenebot::trainer CLI11::CLI11)

# Scene reconstruction time against clip duration, beside one forward-kinematics pass.
add_executable(scenebot-bench-reconstruct reconstruct_speed.cpp)
target_link_libraries(scenebot-bench-reconstruct PRIVATE scenebot::trainer CLI11::CLI11)

# Training environment steps/s beside a bare mj_step loop; vector env on 1 and 2 threads.
add_executable(scenebot-bench-env env_speed.cpp)
target_link_libraries(scenebot-bench-env PRIVATE scenebot::sim CLI11::CLI11)

# Our LiDAR ray caster against mj_ray on the same rays.
add_executable(scenebot-bench-raycast ray_caster_speed.cpp)
target_link_libraries(scenebot-bench-raycast PRIVATE scenebot::sim CLI11::CLI11)

# Terrain as static boxes vs a heightfield vs a plain floor (MuJoCo steps/s, same run).
add_executable(scenebot-bench-terrain terrain_speed.cpp)
target_link_libraries(scenebot-bench-terrain PRIVATE scenebot::sim)

# PPO update against a bare libtorch forward+backward of the same networks; rollout engine on 1 and
# 2 threads (bench/worker_scaling.sh measures DDS rollout workers).
find_package(Torch REQUIRED)
add_executable(scenebot-bench-ppo ppo_speed.cpp)
target_link_libraries(scenebot-bench-ppo PRIVATE scenebot::learner ${TORCH_LIBRARIES} CLI11::CLI11)
target_include_directories(scenebot-bench-ppo PRIVATE ${CMAKE_SOURCE_DIR}/trainer/rl)

# LiDAR-inertial odometry: ms per 20,000-point scan on one core, beside PCL on the same scans and map
# (a kd-tree build over the local map, and GICP). PCL stays in this one file (DESIGN.md: its headers
# cost ~30 s and 1.3 GB to compile); find_package(PCL) needs C and MPI first on Debian 12.
find_package(MPI COMPONENTS C)
find_package(PCL 1.13 COMPONENTS common kdtree registration)
if(PCL_FOUND)
  add_executable(scenebot-bench-odometry odometry_speed.cpp ${CMAKE_SOURCE_DIR}/tests/odometry/walk_sequence.cpp)
  target_include_directories(scenebot-bench-odometry SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  target_link_libraries(scenebot-bench-odometry PRIVATE scenebot::odometry scenebot::sim CLI11::CLI11 ${PCL_LIBRARIES})
else()
  message(STATUS "PCL not found: scenebot-bench-odometry is not built")
endif()

# The deployed policy's step against the bare actor forward pass (scenebot-policy's latency).
add_executable(scenebot-bench-policy policy_latency.cpp)
target_link_libraries(scenebot-bench-policy PRIVATE scenebot_policy_runner)
target_compile_definitions(scenebot-bench-policy PRIVATE SCENEBOT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

# The sampling MPC's time per replan against a bare batch of the same MuJoCo rollouts.
add_executable(scenebot-bench-mpc mpc_speed.cpp)
target_link_libraries(scenebot-bench-mpc PRIVATE scenebot::sim CLI11::CLI11)
