#pragma once
// `scenebot eval --via-dds`: each sequence through the deployment services over loopback DDS, so
// the evaluation's numbers hold on the deployment path too. Per sequence, a launch file starts
// scenebot-sim (the sequence's scene, the robot standing at the reference's first pose, on the
// elastic band), scenebot-robot (armed, auto-active), scenebot-odometry + scenebot-fusion (the root
// state the policy sees), scenebot-reference (the clip, anchored at the origin, holding its first
// frame) and scenebot-policy. One second after the bridge goes ACTIVE, the band is released and the reference
// starts (SIGUSR1 to both); the metrics come from the sim's ground truth and rt/lowstate against
// the frame the reference streamed at that moment, with the in-process run's rules.
//
// Differences from the in-process run: the sim service has no magic force, so an object counts as
// held when it stays within 0.2 m of its trajectory over the whole grasp; the policy sees the
// fused state (odometry + IMU), not the simulator's.

#include <functional>
#include <string>
#include <vector>

#include "scenebot/rl/eval.hpp"

namespace scenebot::cli {

struct DdsEvalOptions {
  std::string dds = "cyclonedds";
  int domain = 60;
  std::string work_dir = "eval_out/dds";  ///< launch files, clips, service logs
  double start_timeout_s = 60;            ///< until the bridge is ACTIVE
};

/// `policy_path` runs in scenebot-policy (its file's ablation switches apply there); `env.ablation.
/// no_labels` zeroes the labels the way an operator would, with a label-override contact command.
/// Throws std::runtime_error naming the sequence and its log folder when the services never go ACTIVE.
rl::MethodResult evaluate_via_dds(const std::string& method, const std::string& policy_path,
                                  const std::vector<rl::EvalClip>& clips, const rl::EnvConfig& env,
                                  const DdsEvalOptions& options,
                                  const std::function<void(const rl::SequenceResult&)>& progress = {});

}  // namespace scenebot::cli
