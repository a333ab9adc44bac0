# The laptop side on hardware: state estimation, the reference and the policy. The robot runs
# deploy/launch/robot.yaml; both share the DDS domain over the robot's Ethernet, discovering each
# other by multicast on that interface as the G1's firmware (Unitree's SDK, Cyclone DDS defaults)
# does. Give this machine's address on that network (README "Running on two machines"):
#   SCENEBOT_INTERFACE=192.168.123.222 SCENEBOT_POLICY=trainer/policies/stand/policy.safetensors \
#     build/bin/scenebot-launch deploy/launch/laptop.yaml
# (or `interface: 192.168.123.222` below). Without an address the launcher stops: multicast on lo.
# Tested as is between two network namespaces: e2e.TwoHosts.* (tests/e2e/two_hosts_test.cpp).
# DDS-Security for rt/scenebot/* (docs/SECURITY.md): SCENEBOT_SECURITY_DIR=DIR from
# scripts/security/make_ca.sh, or transport: {domain_id: 0, security: {dir: DIR}}; each service uses
# its own identity. Secured services that read Unitree's rt/lowstate must stay on Cyclone DDS.
name: laptop
transport: {domain_id: 0, multicast: true}
services:
  - name: odometry
    # deskewing the LiDAR by the IMU, as a real scan needs; against scenebot-sim standing in for the
    # robot: SCENEBOT_ODOMETRY_CONFIG=services/odometry/config/odometry_sim.yaml (no deskew)
    command: [scenebot-odometry, --config, "${SCENEBOT_ODOMETRY_CONFIG:-${LAUNCH_DIR}/../../services/odometry/config/odometry.yaml}"]
  - name: fusion
    command: [scenebot-fusion]
  - name: reference
    command: [scenebot-reference, "${LAUNCH_DIR}/../motions/stand.csv", --fps, "30"]
  - name: policy
    command: [scenebot-policy, "${SCENEBOT_POLICY}"]
