#pragma once
// Reference files: a clip as the policy tracks it, one ReferenceFrame_ per 50 Hz tick, computed
// offline (forward kinematics needs MuJoCo, which the deployment services do not link) and
// streamed by scenebot-reference as they are. `scenebot reference-file` writes one for any motion;
// `scenebot reconstruct` writes one into its folder.
//
//   # scenebot reference file 1
//   # clip: stand                          the ReferenceFrame_.clip the service sends
//   # fps: 50                              always control::kPolicyHz
//   # source: stand.csv                    what it was computed from (optional: file names only,
//   # source_fps: 30                       so that the service can check a motion's options
//   # start_s: 0                           against the reference file beside it)
//   # end_s: 0
//   # labels:
//   frame_index,joint_pos.left_hip_pitch,...,contact_labels.pelvis_object
//   0,-0.1,...,0
//
// Columns are the ReferenceFrame_ fields (idl/scenebot.idl) but stamp_ns and clip, each array
// element its own column: joints by name, vectors x y z, quaternions w x y z, labels by link and
// scene (contact_labels.hpp). Numbers are the shortest text that reads back to the same float, so a
// write -> read round trip is exact.

#include <string>
#include <vector>

#include "scenebot/msg/scenebot.hpp"

namespace scenebot::motion {

/// The options a reference file was computed with (`scenebot reference-file`'s, the service's).
struct ReferenceSource {
  std::string motion;  ///< the motion's file name (no folder); empty: unknown
  double fps = 0;      ///< the rate the motion was read at (its own, or CSV's 30 or --fps)
  double start_s = 0;  ///< the clip's cut
  double end_s = 0;    ///< 0: to the end
  std::string labels;  ///< the label track's file name; empty: all zeros
  bool operator==(const ReferenceSource&) const = default;
};

struct ReferenceClip {
  std::string clip;  ///< sent as ReferenceFrame_.clip; not empty, one line
  ReferenceSource source;
  std::vector<msg::ReferenceFrame> frames;  ///< 50 Hz; frame_index = position, stamp_ns unused (0)
};

/// The column names, in file order (the header line).
const std::vector<std::string>& reference_columns();

/// Writes the file through a temporary and a rename. Throws std::invalid_argument for a clip
/// with no frames, a clip name that is empty, a name with a line break, frame indices out of
/// order, or a value that is not finite.
void write_reference_file(const ReferenceClip& clip, const std::string& path);

/// Reads a reference file; throws FormatError "FILE:LINE: why" naming the column for a missing or
/// unknown header entry, a column that is not the expected one, a wrong cell count, a number that
/// does not parse or is not finite, a quaternion off unit norm, a label other than 0 or 1, or a
/// frame index out of order; frame_index and every field are filled, stamp_ns is 0.
ReferenceClip read_reference_file(const std::string& path);

/// Whether `path` starts with the reference-file magic line (false for any other or unreadable file).
bool is_reference_file(const std::string& path);

/// Where `scenebot reference-file MOTION` writes by default: MOTION's folder, MOTION's stem +
/// ".reference.csv" (deploy/motions/stand.csv -> deploy/motions/stand.reference.csv).
std::string reference_file_beside(const std::string& motion_path);

}  // namespace scenebot::motion
