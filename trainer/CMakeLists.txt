# trainer/: retargeting (retarget/), scene reconstruction (scene/), rollouts and PPO (rl/),
# evaluation (eval/). scenebot_trainer has no libtorch (rollout workers link it alone);
# scenebot_learner holds PPO and the training loop on libtorch.
add_library(scenebot_trainer STATIC retarget/skeletons.cpp retarget/retargeter.cpp retarget/motion_io.cpp
            scene/tracks.cpp scene/reconstruct.cpp scene/reference_check.cpp scene/scene_export.cpp scene/truth.cpp rl/config.cpp rl/clips.cpp rl/rollout.cpp rl/wire.cpp rl/play.cpp rl/eval.cpp rl/eval_report.cpp)
add_library(scenebot::trainer ALIAS scenebot_trainer)
target_include_directories(scenebot_trainer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
find_package(nlohmann_json 3 REQUIRED)
target_link_libraries(scenebot_trainer PUBLIC scenebot::sim scenebot::common PRIVATE nlohmann_json::nlohmann_json)

# libtorch 1.13 from Debian (libtorch-dev), CPU, on whatever libblas.so.3 provides (OpenBLAS: setup.sh)
find_package(Torch REQUIRED)
add_library(scenebot_learner STATIC rl/ppo.cpp rl/trainer.cpp)
add_library(scenebot::learner ALIAS scenebot_learner)
target_link_libraries(scenebot_learner PUBLIC scenebot::trainer PRIVATE ${TORCH_LIBRARIES})
target_include_directories(scenebot_learner PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/rl)

add_executable(scenebot-worker rl/worker_main.cpp)
target_link_libraries(scenebot-worker PRIVATE scenebot::trainer CLI11::CLI11)
