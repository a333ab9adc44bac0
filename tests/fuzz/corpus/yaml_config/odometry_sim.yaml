# scenebot-odometry against scenebot-sim: the sim casts each LiDAR scan from the sensor pose at the
# scan's stamp (docs/SIM_SERVICE.md), so its points carry time offsets but no motion: deskewing them
# by the robot's (and the limp waist's) real motion would distort them. Everything else as default.
odometry:
  deskew: false
