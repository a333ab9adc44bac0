<!--
  SceneBot: the G1 (g1.xml) in a closed 6 x 6 x 3 m room: floor, four walls and a ceiling, so
  every LiDAR ray returns (a full 20,000-point scan, as indoors; the flat scene returns only the
  floor's 10-25 %). For the tests of large scans over a lossy link (e2e.TwoHosts.LinkFaults).
-->
<mujoco model="scenebot_g1_room">
  <include file="g1.xml"/>

  <visual>
    <headlight ambient="0.4 0.4 0.4" diffuse="0.6 0.6 0.6" specular="0 0 0"/>
    <global azimuth="150" elevation="-20" offwidth="1280" offheight="720"/>
  </visual>

  <worldbody>
    <light name="lamp" pos="0 0 2.8" dir="0 0 -1" directional="true" diffuse="0.6 0.6 0.6" specular="0.1 0.1 0.1"/>
    <geom name="floor" type="plane" size="0 0 0.05" rgba="0.55 0.6 0.65 1" condim="3" friction="1 0.005 0.0001"/>
    <geom name="ceiling" type="box" pos="0 0 3.05" size="3.1 3.1 0.05" rgba="0.8 0.8 0.8 1"/>
    <geom name="wall_px" type="box" pos="3.05 0 1.5" size="0.05 3.1 1.5" rgba="0.7 0.7 0.75 1"/>
    <geom name="wall_nx" type="box" pos="-3.05 0 1.5" size="0.05 3.1 1.5" rgba="0.7 0.7 0.75 1"/>
    <geom name="wall_py" type="box" pos="0 3.05 1.5" size="3.1 0.05 1.5" rgba="0.7 0.75 0.7 1"/>
    <geom name="wall_ny" type="box" pos="0 -3.05 1.5" size="3.1 0.05 1.5" rgba="0.7 0.75 0.7 1"/>
  </worldbody>
</mujoco>
