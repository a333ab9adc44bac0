// The contact-label table: the index rule, the mirror of a left/right-swapped motion and the links'
// G1 bodies, pinned to the numbers every stored labels.csv and trained policy was made with.
#include <gtest/gtest.h>

#include <set>

#include "scenebot/control/contact_labels.hpp"

namespace contact = scenebot::control::contact;

TEST(ContactLabels, IndicesAreTwoLinkPlusSceneAndCoverTheWireArray) {
  std::set<std::size_t> seen;
  for (int l = 0; l < contact::kNumLinks; ++l) {
    for (int s = 0; s < contact::kNumScenes; ++s) {
      const std::size_t i = contact::label_index(static_cast<contact::Link>(l), static_cast<contact::Scene>(s));
      EXPECT_EQ(i, static_cast<std::size_t>(2 * l + s));
      EXPECT_EQ(contact::link_of(i), l);
      EXPECT_EQ(contact::scene_of(i), s);
      seen.insert(i);
    }
  }
  EXPECT_EQ(seen.size(), 10u);
  EXPECT_EQ(*seen.rbegin(), scenebot::msg::ReferenceFrame{}.contact_labels.size() - 1);
  // the numbers stored files and trained policies use
  EXPECT_EQ(contact::label_index(contact::kLeftWrist, contact::kObject), 1u);
  EXPECT_EQ(contact::label_index(contact::kRightWrist, contact::kObject), 3u);
  EXPECT_EQ(contact::label_index(contact::kLeftFoot, contact::kTerrain), 4u);
  EXPECT_EQ(contact::label_index(contact::kPelvis, contact::kTerrain), 8u);
}

TEST(ContactLabels, FeetAreLabelsFourToSevenAndHandsTheFirstFour) {
  std::set<std::size_t> feet, hands;
  for (std::size_t i = 0; i < contact::kNumLabels; ++i) {
    if (contact::is_foot(contact::link_of(i))) feet.insert(i);
    if (contact::is_hand(contact::link_of(i))) hands.insert(i);
  }
  EXPECT_EQ(feet, (std::set<std::size_t>{4, 5, 6, 7}));
  EXPECT_EQ(hands, (std::set<std::size_t>{0, 1, 2, 3}));
  for (contact::Link l : contact::kFeet) EXPECT_TRUE(contact::is_foot(l));
  for (contact::Link l : contact::kHands) EXPECT_TRUE(contact::is_hand(l));
  EXPECT_FALSE(contact::is_foot(contact::kPelvis));
  EXPECT_FALSE(contact::is_hand(contact::kPelvis));
}

TEST(ContactLabels, MirrorSwapsLeftAndRightAndKeepsThePelvis) {
  // the permutation load_clips applied to mirrored clips before the table had an owner
  constexpr std::array<std::size_t, 10> kMirrored{2, 3, 0, 1, 6, 7, 4, 5, 8, 9};
  for (std::size_t i = 0; i < contact::kNumLabels; ++i) {
    contact::Labels one{};
    one[kMirrored[i]] = 1;
    const contact::Labels m = contact::mirrored(one);
    for (std::size_t k = 0; k < contact::kNumLabels; ++k) EXPECT_EQ(m[k], k == i ? 1 : 0) << "label " << i;
  }
}

TEST(ContactLabels, LinksNameTheirG1BodiesAndColumns) {
  EXPECT_EQ(contact::body_name(contact::kLeftWrist), "left_wrist_yaw_link");
  EXPECT_EQ(contact::body_name(contact::kRightFoot), "right_ankle_roll_link");
  EXPECT_EQ(contact::body_name(contact::kPelvis), "pelvis");
  EXPECT_EQ(contact::link_name(contact::kLeftFoot), "left_foot");
  EXPECT_EQ(contact::link_name(static_cast<contact::Link>(7)), "?");
  EXPECT_EQ(contact::scene_name(contact::kObject), "object");
}
