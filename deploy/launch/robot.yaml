# The robot side on hardware: only the bridge (DDS and Eigen; no MuJoCo, PCL or libtorch). It starts
# in ZERO_TORQUE and waits for the operator's arm command on rt/scenebot/arm (docs/ROBOT_SERVICE.md).
# DDS-Security (docs/SECURITY.md): SCENEBOT_SECURITY_DIR=DIR with the robot identity's files copied
# from scripts/security/make_ca.sh's output (identity_ca.pem, permissions_ca.pem, governance.p7s, robot/).
# The network: this computer's address on the robot's Ethernet, multicast discovery there (the
# firmware's way; README "Running on two machines"):
#   SCENEBOT_INTERFACE=192.168.123.164 build/bin/scenebot-launch deploy/launch/robot.yaml
name: robot
transport: {domain_id: 0, multicast: true}
services:
  - name: robot
    command: [scenebot-robot, --config, "${LAUNCH_DIR}/../config/robot.yaml"]
    max_restarts: 0   # a crashed bridge stays down: the motors are in damping by Unitree's own watchdog
