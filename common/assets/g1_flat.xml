<!--
  SceneBot: the G1 (g1.xml, included by a path relative to this file) on a flat floor.
  The floor uses MuJoCo's default contype=1 conaffinity=1, so every robot collision geom
  (contype=1 conaffinity=0) collides with it; see the contact scheme in g1.xml.
  No skybox or textures: plain colours only, cheap to render offscreen.
-->
<mujoco model="scenebot_g1_flat">
  <include file="g1.xml"/>

  <visual>
    <headlight ambient="0.4 0.4 0.4" diffuse="0.6 0.6 0.6" specular="0 0 0"/>
    <rgba haze="0.15 0.25 0.35 1"/>
    <global azimuth="150" elevation="-20" offwidth="1280" offheight="720"/>
    <quality shadowsize="2048"/>
  </visual>

  <worldbody>
    <light name="sun" pos="0 0 4" dir="0 0 -1" directional="true" diffuse="0.6 0.6 0.6"
           specular="0.1 0.1 0.1" castshadow="true"/>
    <geom name="floor" type="plane" size="0 0 0.05" rgba="0.55 0.6 0.65 1" condim="3"
          friction="1 0.005 0.0001"/>
  </worldbody>
</mujoco>
