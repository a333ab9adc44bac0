# scenebot-robot (docs/ROBOT_SERVICE.md): `scenebot-robot --config deploy/config/robot.yaml`.
# Every key optional; these are the defaults. --dds, --domain and --auto-active override the file.
transport:
  vendor: cyclonedds
  domain_id: 0
safety:
  control_period_ms: 20       # the policy's period (50 Hz)
  watchdog_periods: 3         # ACTIVE without a fresh target for 3 periods (60 ms) -> DAMPING
  lowstate_timeout_ms: 60     # RAMP/HOLD/ACTIVE without a LowState this long -> DAMPING
  ramp_s: 2                   # RAMP: measured pose -> default pose, hold gains
  soft_limit_factor: 0.95     # targets clamped to 95 % of each joint range about its middle
  damping_kd: 8               # DAMPING: kp 0, kd 8 on every joint
  max_tilt_rad: 1.0           # pelvis tilt (from the IMU's projected gravity) beyond this -> DAMPING
  joint_velocity_factor: 1.0  # |dq| beyond this x the joint's velocity limit -> DAMPING
  gain_limit_factor: 2.0      # target kp, kd clamped to [0, 2 x max(hold, training) gain]
  auto_active: false          # true: every arm also arms "active" (tests only)
