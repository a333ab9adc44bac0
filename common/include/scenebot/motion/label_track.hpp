#pragma once
// labels.csv: a clip's contact-label track, one row per motion frame (contact_labels.hpp's table).
//
//   # frame,time_s,left_wrist_terrain,left_wrist_object,...,pelvis_object
//   0,0,0,0,0,0,1,0,1,0,0,0
//
// `scenebot reconstruct` writes it next to its motion.csv; the training clips, `scenebot eval
// --via-dds` and `scenebot reference-file` read it. Lines starting with '#' are comments; the frame
// and time_s columns are for people (rows are taken in file order).

#include <string>
#include <vector>

#include "scenebot/control/contact_labels.hpp"

namespace scenebot::motion {

/// Per frame, in motion order.
using LabelTrack = std::vector<control::contact::Labels>;

/// Reads a labels.csv; throws FormatError "FILE:LINE: why" for a wrong column count, a label other
/// than 0 or 1, or a file without rows.
LabelTrack read_labels_csv(const std::string& path);

/// The file's text for `labels` at `fps` (time_s = frame / fps).
std::string format_labels_csv(const LabelTrack& labels, double fps);

/// Writes format_labels_csv() through a temporary and a rename.
void write_labels_csv(const LabelTrack& labels, double fps, const std::string& path);

}  // namespace scenebot::motion
