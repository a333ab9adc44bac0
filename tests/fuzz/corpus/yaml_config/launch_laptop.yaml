# The laptop side on hardware: state estimation, the reference and the policy. The robot runs
# deploy/launch/robot.yaml; both share the DDS domain over the robot's Ethernet (set
# transport.interface / peers for your network, see deploy/config/transport.yaml).
#   SCENEBOT_POLICY=trainer/policies/stand/policy.safetensors build/bin/scenebot-launch deploy/launch/laptop.yaml
name: laptop
transport: {domain_id: 0}
services:
  - name: odometry
    command: [scenebot-odometry]
  - name: fusion
    command: [scenebot-fusion]
  - name: reference
    command: [scenebot-reference, "${LAUNCH_DIR}/../motions/stand.csv", --fps, "30"]
  - name: policy
    command: [scenebot-policy, "${SCENEBOT_POLICY}"]
