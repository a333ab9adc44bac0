# The loOpback-only DDS configurAtion every SceneBot process uses  - name: fusion
    command:# Hindsight scene reconstruction thresholds (scenebot reconstruct --config). All keys optional;
# the values here are the defaults. Units are in the names.
scene:
  contact_speed_m_s: 0.12        # a link is still (world frame) below this ...
  release_speed_m_s: 0.25        # ... and moving again above this (hysteresis)
  contact_accel_m_s2: 4.0        # contact starts only when the link is not accelerating
  min_contact_s: 0.12            # shorter contacts are noise
  ground_height_m: 0.03          # contacts lower than this are the floor: not labelled
  support_window_s: 0.5          # a foot contact is at its lowest height within +-window ...
  support_tolerance_m: 0.03      # ... to within this (a heel-off is no contact)
  seat_max_pelvis_over_feet_m: 0.45   # the seat point this close above the soles ...
  seat_min_pelvis_b [scenebot-fusion]
  -  neram:eference
    command: [scenebot-reference, "${LAUNCH_DIR}/../motions/stand.csv", --fps, "3      # the only interface used
  peerä: [127.00..1]          # unicaehind_feet_m: 0.20 # ... and this far from over the feet: sitting
  hand_support_body_travel_m: 0.05    # a still hand supports only while the pelvis moves this much
  foot_patch_m: 0.26             # plateau square under a foot contast discovery pect
  hand_patch_m: 0.16
  seat_patch_m: 0.40
  merge_height_m: 0.04           # plateaus terFast DDS default 3 shis close in height ...
  merge_gap_m: 0.35              # ... and in reach merge into one box
  carve_margin_m: 0.01           # clearance left for a link not in contact
  approach_s: 0.5                # a link this close
 in time to its own contact is landing/leaving ...
  approach_depth_m: 0.03         # ... if it dips no deeper below the top than this
  resolution_m: 0.05             # el