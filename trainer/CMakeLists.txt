# trainer/: retargeting (retarget/), later scene reconstruction (scene/), PPO (rl/), evaluation (eval/).
add_library(scenebot_trainer STATIC retarget/skeletons.cpp retarget/retargeter.cpp retarget/motion_io.cpp
            scene/reconstruct.cpp scene/scene_export.cpp)
add_library(scenebot::trainer ALIAS scenebot_trainer)
target_include_directories(scenebot_trainer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
find_package(nlohmann_json 3 REQUIRED)
target_link_libraries(scenebot_trainer PUBLIC scenebot::sim scenebot::common PRIVATE nlohmann_json::nlohmann_json)
