# sim_service/: MuJoCo, in three libraries and the service (headers in include/scenebot/sim/):
#   robot/    scenebot_sim_robot  the simulated G1 (model loading, motion kinematics, SimRobot with the
#                                 elastic band and IMUs, the balance-PD stand controller, the ray
#                                 caster and the LiDAR pattern)
#   render/   scenebot_render     offscreen pictures and videos (EGL, OpenGL), the reference ghost
#   env/      scenebot_env        the training environment (TrackingEnv: reference, rewards, resets,
#                                 start sampling, object assist; VectorEnv; the sampling MPC)
#   service/  scenebot-sim        the simulation service: the G1 on its own wire (docs/SIM_SERVICE.md);
#                                 it links the robot library only
# scenebot::sim is the three.
add_library(scenebot_sim_robot STATIC robot/mujoco.cpp robot/motion_kinematics.cpp robot/sim_robot.cpp
                                      robot/stand_controller.cpp robot/ray_caster.cpp robot/lidar.cpp)
target_include_directories(scenebot_sim_robot PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(scenebot_sim_robot PUBLIC scenebot::common mujoco::mujoco)

# Offscreen pictures: EGL's surfaceless Mesa platform, desktop OpenGL through glvnd.
find_package(OpenGL REQUIRED COMPONENTS EGL OpenGL)
add_library(scenebot_render STATIC render/render.cpp)
target_link_libraries(scenebot_render PUBLIC scenebot_sim_robot PRIVATE OpenGL::EGL OpenGL::OpenGL)

add_library(scenebot_env STATIC env/tracking_env.cpp env/vector_env.cpp env/tracking_mpc.cpp env/start_sampler.cpp
                                env/object_assist.cpp)
target_link_libraries(scenebot_env PUBLIC scenebot_sim_robot)

add_library(scenebot_sim INTERFACE)
add_library(scenebot::sim ALIAS scenebot_sim)
target_link_libraries(scenebot_sim INTERFACE scenebot_env scenebot_render scenebot_sim_robot)

add_executable(scenebot-sim service/sim_main.cpp)
target_link_libraries(scenebot-sim PRIVATE scenebot_sim_robot CLI11::CLI11)
