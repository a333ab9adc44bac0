#pragma once
// The contact-label table (DESIGN.md "The controller's interface"): which of five key links should
// touch the terrain or an object. Its one owner: the reconstruction that writes the labels, the
// simulator that measures contacts, the observation and the wire all index through here.
//
//   index = 2 * link + scene
//   links  [left wrist, right wrist, left foot, right foot, pelvis]   (the G1 bodies: g1::kLeftWrist,
//          g1::kRightWrist, g1::kLeftFoot, g1::kRightFoot, g1::kPelvis)
//   scenes [terrain (welded to the world), object (the one movable body)]
//   all zeros = free-space tracking

#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <tuple>

#include "scenebot/msg/scenebot.hpp"
#include "scenebot/robot/g1.hpp"

namespace scenebot::control::contact {

/// The five robot nodes, in label order. Unscoped so that indices and loops over links stay plain ints.
enum Link : int { kLeftWrist = 0, kRightWrist, kLeftFoot, kRightFoot, kPelvis, kNumLinks };
/// The two scene nodes.
enum Scene : int { kTerrain = 0, kObject, kNumScenes };

inline constexpr std::size_t kNumLabels = static_cast<std::size_t>(kNumLinks) * kNumScenes;

/// One frame's labels, 0 or 1 each, in label order.
using Labels = std::array<std::uint8_t, kNumLabels>;

constexpr std::size_t label_index(Link link, Scene scene) {
  return static_cast<std::size_t>(kNumScenes) * static_cast<std::size_t>(link) + static_cast<std::size_t>(scene);
}
constexpr Link link_of(std::size_t index) { return static_cast<Link>(index / kNumScenes); }
constexpr Scene scene_of(std::size_t index) { return static_cast<Scene>(index % kNumScenes); }

inline constexpr std::array<Link, 2> kFeet{kLeftFoot, kRightFoot};
inline constexpr std::array<Link, 2> kHands{kLeftWrist, kRightWrist};
constexpr bool is_foot(Link link) { return link == kLeftFoot || link == kRightFoot; }
constexpr bool is_hand(Link link) { return link == kLeftWrist || link == kRightWrist; }

/// The link on the other side (the pelvis is its own mirror).
constexpr Link mirrored(Link link) {
  constexpr std::array<Link, kNumLinks> kMirror{kRightWrist, kLeftWrist, kRightFoot, kLeftFoot, kPelvis};
  return kMirror[static_cast<std::size_t>(link)];
}

/// The labels of a left/right-mirrored motion: each link's labels move to its mirror.
constexpr Labels mirrored(const Labels& labels) {
  Labels out{};
  for (std::size_t i = 0; i < kNumLabels; ++i) out[label_index(mirrored(link_of(i)), scene_of(i))] = labels[i];
  return out;
}

/// "left_wrist", ..., "pelvis": the names in labels.csv headers and graph.json.
constexpr std::string_view link_name(Link link) {
  constexpr std::array<std::string_view, kNumLinks> kNames{"left_wrist", "right_wrist", "left_foot", "right_foot",
                                                           "pelvis"};
  return link >= 0 && link < kNumLinks ? kNames[static_cast<std::size_t>(link)] : std::string_view("?");
}
constexpr std::string_view scene_name(Scene scene) { return scene == kTerrain ? "terrain" : "object"; }

/// The G1 body each link stands for (the simulator's contact bodies, the reference's key links).
constexpr std::string_view body_name(Link link) {
  constexpr std::array<std::string_view, kNumLinks> kBodies{
      robot::g1::kLeftWrist, robot::g1::kRightWrist, robot::g1::kLeftFoot, robot::g1::kRightFoot, robot::g1::kPelvis};
  return kBodies[static_cast<std::size_t>(link)];
}

// The wire carries the labels as fixed arrays (idl/scenebot.idl `octet contact_labels[10]`,
// `octet contacts[10]`): the table and the IDL must change together.
static_assert(std::tuple_size_v<decltype(msg::ReferenceFrame::contact_labels)> == kNumLabels);
static_assert(std::tuple_size_v<decltype(msg::ContactCommand::contact_labels)> == kNumLabels);
static_assert(std::tuple_size_v<decltype(msg::GroundTruth::contacts)> == kNumLabels);
static_assert(label_index(kPelvis, kObject) == kNumLabels - 1);
static_assert(mirrored(mirrored(Labels{1, 0, 0, 1, 1, 0, 0, 0, 0, 1})) == Labels{1, 0, 0, 1, 1, 0, 0, 0, 0, 1});

}  // namespace scenebot::control::contact

namespace scenebot::control {
/// The observation's label segment size (observation.hpp): the table's.
inline constexpr std::size_t kNumLabels = contact::kNumLabels;
}  // namespace scenebot::control
