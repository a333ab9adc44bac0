# trainer/: the offline stages in pipeline order, each its own library over sim_service and common
# (headers in include/scenebot/<stage>/):
#   retarget/  human motion -> G1 motion (IK retargeting, motion I/O)      scenebot_retarget
#   scene/     hindsight scene reconstruction, the reference check         scenebot_scene
#   rl/        clips, rollouts on Eigen, evaluation, scenebot-worker      scenebot_rl (no libtorch:
#              rollout workers link it alone); PPO and the training loop  scenebot_learner (libtorch)
#   cli/       the offline `scenebot` command driving them all (demo, retarget, reconstruct, check,
#              reference-file, train, play, eval, render, teleop)
# scenebot::trainer is the three without libtorch.
add_library(scenebot_retarget STATIC retarget/skeletons.cpp retarget/retargeter.cpp retarget/motion_io.cpp)
target_include_directories(scenebot_retarget PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(scenebot_retarget PUBLIC scenebot::sim scenebot::common)

find_package(nlohmann_json 3 REQUIRED)
add_library(scenebot_scene STATIC scene/tracks.cpp scene/contact_edges.cpp scene/plateaus.cpp scene/grasp.cpp
  scene/carving.cpp scene/labels.cpp scene/reconstruct.cpp scene/reference_check.cpp scene/scene_export.cpp
            scene/truth.cpp)
target_include_directories(scenebot_scene PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(scenebot_scene PUBLIC scenebot::sim scenebot::common PRIVATE nlohmann_json::nlohmann_json)

add_library(scenebot_rl STATIC rl/config.cpp rl/clips.cpp rl/rollout.cpp rl/wire.cpp rl/play.cpp rl/eval.cpp rl/eval_report.cpp)
target_link_libraries(scenebot_rl PUBLIC scenebot_retarget scenebot_scene)

add_library(scenebot_trainer INTERFACE)
add_library(scenebot::trainer ALIAS scenebot_trainer)
target_link_libraries(scenebot_trainer INTERFACE scenebot_rl scenebot_scene scenebot_retarget)

# libtorch 1.13 from Debian (libtorch-dev), CPU, on whatever libblas.so.3 provides (OpenBLAS: setup.sh)
find_package(Torch REQUIRED)
add_library(scenebot_learner STATIC rl/ppo.cpp rl/trainer.cpp)
add_library(scenebot::learner ALIAS scenebot_learner)
target_link_libraries(scenebot_learner PUBLIC scenebot::trainer PRIVATE ${TORCH_LIBRARIES})
target_include_directories(scenebot_learner PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/rl)

add_executable(scenebot-worker rl/worker_main.cpp)
target_link_libraries(scenebot-worker PRIVATE scenebot::trainer CLI11::CLI11)

add_executable(scenebot cli/scenebot_main.cpp cli/cmd_demo.cpp cli/cmd_retarget.cpp cli/cmd_reconstruct.cpp cli/cmd_check.cpp
               cli/cmd_reference_file.cpp cli/cmd_train.cpp cli/cmd_play.cpp cli/cmd_teleop.cpp cli/cmd_eval.cpp
               cli/eval_dds.cpp cli/cmd_render.cpp)
target_link_libraries(scenebot PRIVATE scenebot_teleop scenebot::learner scenebot::trainer scenebot::sim scenebot::common
                      CLI11::CLI11)
target_compile_definitions(scenebot PRIVATE SCENEBOT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
