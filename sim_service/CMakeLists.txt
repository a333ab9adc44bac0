# sim_service/: the MuJoCo environment library (robot + scene + sensors + rewards) and the simulation
# service `scenebot-sim`, which stands in for the G1 on its own wire (docs/SIM_SERVICE.md).
add_library(scenebot_sim STATIC src/stand_controller.cpp src/mujoco.cpp src/motion_kinematics.cpp src/sim_robot.cpp
                             src/render.cpp src/tracking_env.cpp src/vector_env.cpp
                             src/ray_caster.cpp src/lidar.cpp src/object_assist.cpp
                             src/start_sampler.cpp src/tracking_mpc.cpp)
add_library(scenebot::sim ALIAS scenebot_sim)
target_include_directories(scenebot_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(scenebot_sim PUBLIC scenebot::common mujoco::mujoco)
# Offscreen pictures (src/render.cpp): EGL's surfaceless Mesa platform, desktop OpenGL through glvnd.
find_package(OpenGL REQUIRED COMPONENTS EGL OpenGL)
target_link_libraries(scenebot_sim PRIVATE OpenGL::EGL OpenGL::OpenGL)

add_executable(scenebot-sim src/sim_main.cpp)
target_link_libraries(scenebot-sim PRIVATE scenebot::sim CLI11::CLI11)
