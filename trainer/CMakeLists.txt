# trainer/: retargeting (retarget/), later scene reconstruction (scene/), PPO (rl/), evaluation (eval/).
add_library(scenebot_trainer STATIC retarget/skeletons.cpp retarget/retargeter.cpp retarget/motion_io.cpp)
add_library(scenebot::trainer ALIAS scenebot_trainer)
target_include_directories(scenebot_trainer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(scenebot_trainer PUBLIC scenebot::sim scenebot::common)
