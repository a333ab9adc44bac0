#pragma once
// The reference the policy tracks, frame by frame at 50 Hz: a clip's frames (motion and label
// track), which a teleop or planner can steer with ContactCommand_ (override the labels, release
// the override, or send whole frames). Every switch of source is blended over `blend_s` (joint
// angles, root and link poses interpolated, rotations slerped); at the clip's end the last frame is
// held with zero velocities. No DDS here: scenebot-reference moves the messages.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "scenebot/msg/scenebot.hpp"

namespace scenebot::services {

/// Moves a clip so that its first frame's root is above the world origin facing +x (the odometry's
/// world frame starts under the robot, DESIGN.md): x, y and yaw of the whole clip change.
void anchor_at_origin(std::vector<msg::ReferenceFrame>& frames);

/// a + t (b - a) for every pose and joint field; rotations slerped; labels and indices from b.
msg::ReferenceFrame blend(const msg::ReferenceFrame& a, const msg::ReferenceFrame& b, double t);

class ReferenceStreamer final {
 public:
  ReferenceStreamer(std::vector<msg::ReferenceFrame> clip, std::string name, double blend_s = 0.5);

  /// The frame for the next 50 Hz tick.
  msg::ReferenceFrame next();
  /// Applies a teleop/planner command (mode 0 override labels, 1 release, 2 whole frame).
  /// Returns false for an unknown mode.
  bool command(const msg::ContactCommand& cmd);

  bool finished() const { return index_ + 1 >= static_cast<int>(clip_.size()); }
  int index() const { return index_; }
  bool overriding_labels() const { return labels_.has_value(); }
  bool external_frame() const { return external_.has_value(); }

 private:
  void start_blend();
  std::vector<msg::ReferenceFrame> clip_;
  std::string name_;
  int blend_ticks_;
  int index_ = -1;  ///< the clip frame last used
  std::optional<std::array<std::uint8_t, 10>> labels_;
  std::optional<msg::ReferenceFrame> external_;
  msg::ReferenceFrame last_{};
  bool started_ = false;
  std::optional<msg::ReferenceFrame> blend_from_;
  int blend_tick_ = 0;
};

}  // namespace scenebot::services
