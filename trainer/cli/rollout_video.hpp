#pragma once
// A rollout as an MP4 (offscreen MuJoCo, frames piped to ffmpeg): the reference as a translucent
// blue ghost over the robot, the active contact labels drawn on their links, the camera following
// the pelvis: `scenebot render` and the demo.
#include <string>

#include "scenebot/rl/eval.hpp"

namespace scenebot::cli {

struct VideoOptions {
  std::string out = "rollout.mp4";
  int width = 640, height = 480;  ///< even; at most the scene's offscreen buffer
  bool ghost = true;              ///< draw the reference pose
  std::string still;              ///< if set, a PNG of the frame at 1 s (or the last, if shorter)
};

struct VideoResult {
  rl::PlayResult play;
  int frames = 0;  ///< at 25 fps
};

/// Plays `policy` on the clip (rl::play) and writes the video atomically (a partial file is removed).
/// Throws std::runtime_error when ffmpeg is missing or fails, std::invalid_argument for odd sizes.
VideoResult render_rollout(const rl::EvalClip& clip, const control::Policy& policy, const rl::EnvConfig& env,
                           const VideoOptions& options);

}  // namespace scenebot::cli
