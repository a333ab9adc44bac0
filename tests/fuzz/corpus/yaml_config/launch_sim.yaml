# The whole deployment loop against the simulator on one machine (loopback DDS):
#   build/bin/scenebot-launch deploy/launch/sim.yaml
# scenebot-sim plays the robot (rt/lowstate, rt/lowcmd, the head LiDAR); everything else is what
# runs on the robot and the laptop. The robot bridge arms itself and goes ACTIVE on the first
# policy targets (--auto-active: simulation only; on hardware the operator arms).
name: sim
transport: {domain_id: 0}
services:
  - name: sim
    # on the elastic band (a real first start hangs in a gantry), released at 12 s of sim time,
    # after the bridge has ramped (2 s), held and gone ACTIVE on the policy's targets
    command: [scenebot-sim, --band, --band-release-s, "12"]
  - name: robot
    command: [scenebot-robot, --arm, --auto-active]
  - name: odometry
    # the sim holds the sensor pose for a whole scan: no deskew (docs/ODOMETRY.md)
    command: [scenebot-odometry, --config, "${LAUNCH_DIR}/../../services/odometry/config/odometry_sim.yaml"]
  - name: fusion
    command: [scenebot-fusion]
  - name: reference
    command: [scenebot-reference, "${LAUNCH_DIR}/../motions/stand.csv", --fps, "30"]
  - name: policy
    command: [scenebot-policy, "${LAUNCH_DIR}/../../trainer/policies/stand/policy.safetensors"]
