# sim_service/: the MuJoCo environment library (robot + scene + sensors + rewards) and, later,
# the simulation service. Today: the stand controller (balance-PD hold).
add_library(scenebot_sim STATIC src/stand_controller.cpp src/mujoco.cpp src/motion_kinematics.cpp)
add_library(scenebot::sim ALIAS scenebot_sim)
target_include_directories(scenebot_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(scenebot_sim PUBLIC scenebot::common mujoco::mujoco)
