<!-- SceneBot hindsight scene reconstruction: the G1, the terrain its motion needs (static boxes),
     and the object it carries (a free body; reference trajectory in object_trajectory.csv). -->
<mujoco model="scenebot_scene">
  <include file="g1.xml"/>
  <visual>
    <headlight ambient="0.4 0.4 0.4" diffuse="0.6 0.6 0.6" specular="0 0 0"/>
    <global azimuth="150" elevation="-20" offwidth="1280" offheight="720"/>
  </visual>
  <worldbody>
    <light name="sun" pos="0 0 4" dir="0 0 -1" directional="true" diffuse="0.6 0.6 0.6"/>
    <geom name="floor" type="plane" size="0 0 0.05" rgba="0.55 0.6 0.65 1"/>
    <geom name="terrain_0" type="box" pos="-0.180893 0.164296 0.164139" size="0.213647 0.237733 0.164139" rgba="0.45 0.55 0.75 1"/>
    <geom name="terrain_1" type="box" pos="-0.127191 -0.452152 0.349867" size="0.206014 0.186973 0.349867" rgba="0.45 0.55 0.75 1"/>
  </worldbody>
  <keyframe>
    <key name="default" qpos="0.818721 0.279517 0.789312 -0.0186322 -0.0225524 -0.00710682 0.999547 -0.012679 -0.02131 0.211568 0.140537 -0.183424 0.0634889 -0.108225 0.0157811 -0.178153 0.341685 -0.282808 -0.0436859 0.000561036 -0.00658168 0.049051 0.068025 0.739459 -0.255693 1.2452 0 0 0 0.0593494 -0.618992 0.299756 1.27808 0 0 0"/>
  </keyframe>
</mujoco>
