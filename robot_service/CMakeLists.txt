# robot_service: see docs/STATUS.md
