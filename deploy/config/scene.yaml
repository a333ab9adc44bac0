# Hindsight scene reconstruction thresholds (scenebot reconstruct --config). All keys optional;
# the values here are the defaults. Units are in the names.
scene:
  contact_speed_m_s: 0.12        # a link is still (world frame) below this ...
  release_speed_m_s: 0.25        # ... and moving again above this (hysteresis)
  contact_accel_m_s2: 4.0        # contact starts only when the link is not accelerating
  min_contact_s: 0.12            # shorter contacts are noise
  ground_height_m: 0.05          # contacts lower than this are the floor (its noise in retargets: 0-4 cm): not labelled
  support_window_s: 0.5          # a foot contact is at its lowest height within +-window ...
  support_tolerance_m: 0.03      # ... to within this (a heel-off is no contact)
  seat_max_pelvis_over_feet_m: 0.45   # the seat point this close above the soles ...
  seat_min_pelvis_behind_feet_m: 0.20 # ... and this far from over the feet: sitting
  seat_min_com_off_feet_m: 0.03    # ... or the centre of mass this far off the soles' polygon (the seat holds it up)
  seat_min_height_m: 0.15        # a seat lower than this is the floor (sitting or lying on the ground)
  hand_support_body_travel_m: 0.05    # a still hand supports only while the pelvis moves this much
  foot_patch_m: 0.26             # plateau square under a foot contact
  hand_patch_m: 0.16
  seat_patch_m: 0.40
  merge_height_m: 0.04           # plateaus this close in height ...
  merge_gap_m: 0.35              # ... and in reach merge into one box
  carve_margin_m: 0.01           # clearance left for a link not in contact
  approach_s: 0.5                # a link this close in time to its own contact is landing/leaving ...
  approach_depth_m: 0.03         # ... if it dips no deeper below the top than this
  resolution_m: 0.05             # elevation map cell
  grasp_min_s: 0.5               # the hands hold an object at least this long ...
  grasp_separation_min_m: 0.18   # ... this far apart ...
  grasp_separation_max_m: 1.0
  grasp_separation_tolerance_m: 0.04  # ... keeping their distance this well ...
  grasp_min_travel_m: 0.10       # ... while it travels ...
  grasp_min_lift_m: 0.05         # ... and is lifted
  friction: 0.8                  # friction cone for the force-closure check
  object_mass_kg: 2.0
  object_depth_m: 0.35           # the object's extent the hands cannot see
  object_max_height_m: 1.0       # the tallest carried object
  object_min_aspect: 1.0         # its height >= this x its width (the hands' separation): how far it
                                 # extends above the hands is not seen (0: grasped at mid-height)
  object_grip_m: 0.02            # its sides this far inside each palm at the median grasp: a tracking
                                 # controller squeezes it (a box exactly between the palms is touched, not held)
