<!--
  SceneBot: Unitree G1 29-DoF humanoid, primitive-geom model for MuJoCo 2.2.

  Written for this project from the public figures in shared/reference/ (g1_body_tree.txt: body
  offsets, masses, centres of mass, principal inertias; g1_joints.md: joint ranges, armature, effort
  limits). Principal-axis orientations of the link inertias are taken from Unitree's published
  numbers where the link's mass/CoM/inertia agree with the body tree; waist_yaw, waist_roll and
  torso use body-aligned axes (the reference gives no orientation; Unitree's own torso axes are
  within ~2 degrees of the body frame). No meshes: the links are capsules, spheres and boxes.

  Conventions
  - Joint order = Unitree motor order 0..28 (= LowCmd_.motor_cmd index = motion CSV column order).
    The free joint `floating_base_joint` on the pelvis comes first: qpos = [xyz, quat wxyz, q0..q28].
  - One <motor> per joint in the same order, named like the joint without "_joint", gear 1,
    ctrlrange = +-tau_max (UM column of g1_joints.md): ctrl is the joint torque in N m. The PD law
    tau = kp (q* - q) - kd qdot is computed by the controller, not by MuJoCo.
  - Masses come only from <inertial> elements; geoms carry no mass. Total 33.34 kg.
  - The robot has no floor: g1_flat.xml includes this file and adds floor, light and visuals.

  Contact scheme (contype / conaffinity; MuJoCo collides two geoms A, B when
  (A.contype & B.conaffinity) || (B.contype & A.conaffinity)):
  - robot collision geoms (class g1): contype=1 conaffinity=0. Two robot geoms never collide
    (1&0 = 0 both ways), so neighbouring links (hip/pelvis, thigh/shin, arm/torso) cannot fight.
  - scene geoms (floor, terrain boxes, objects): MuJoCo's default contype=1 conaffinity=1, so every
    robot collision geom collides with them.
  - robot visual-only geoms (class g1_visual, group 1): contype=0 conaffinity=0, never collide.
  Self-collision is therefore off. To enable it later, give chosen robot geoms conaffinity=2 and
  contype=3 (bit 1 = "robot"), and add <exclude> pairs for adjacent links.

  Feet: one box per foot, flat sole 0.035 m below the ankle-roll axis, x in [-0.055, 0.135],
  y in [-0.035, 0.035] of the ankle_roll_link frame. Sites on the sole centre: *_foot_site.
-->
<mujoco model="scenebot_g1_29dof">
  <compiler angle="radian" inertiafromgeom="false"/>
  <option timestep="0.005" gravity="0 0 -9.81" integrator="Euler" cone="pyramidal"/>
  <!-- The sizes are per environment (training holds ~2,000): njmax 500 and the stack MuJoCo sized
       for it took 15 MB each (2.7 MB now). A robot lying on the floor needs 64 constraint rows, 15 contacts
       and 4,400 stack numbers, the box carry 5,700 (SimRobot.AFallenRobotUsesAFractionOfTheStack);
       SimRobot stops with an error should a scene ever need more (MuJoCo would drop them). -->
  <size njmax="250" nconmax="100" nstack="200000"/>

  <default>
    <default class="g1">
      <joint type="hinge" limited="true" damping="0" frictionloss="0"/>
      <geom contype="1" conaffinity="0" condim="3" group="0" density="0" friction="1 0.005 0.0001"
            rgba="0.75 0.75 0.78 1"/>
      <site group="3" size="0.01" rgba="1 0.2 0.2 1"/>
      <motor ctrllimited="true" gear="1"/>
      <!-- armature per motor type (g1_joints.md) -->
      <default class="m7520_14">
        <joint armature="0.010178"/>
      </default>
      <default class="m7520_22">
        <joint armature="0.025102"/>
      </default>
      <default class="m5020x2">
        <joint armature="0.007219"/>
      </default>
      <default class="m5020">
        <joint armature="0.003610"/>
      </default>
      <default class="m4010">
        <joint armature="0.004250"/>
      </default>
      <default class="g1_visual">
        <geom contype="0" conaffinity="0" group="1" rgba="0.2 0.2 0.22 1"/>
      </default>
      <default class="g1_foot">
        <geom type="box" size="0.095 0.035 0.01" pos="0.04 0 -0.025" rgba="0.15 0.15 0.15 1"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="pelvis" pos="0 0 0.793" childclass="g1">
      <freejoint name="floating_base_joint"/>
      <inertial pos="0 0 -0.07605" quat="1 0 -0.000399148 0" mass="3.813"
                diaginertia="0.010549 0.0093089 0.0079184"/>
      <geom name="pelvis_collision" type="sphere" size="0.07" pos="0 0 -0.08"/>
      <geom class="g1_visual" type="box" size="0.05 0.09 0.03" pos="0 0 -0.1"/>
      <site name="imu_pelvis" pos="0.04525 0 -0.08339"/>

      <!-- ============================== left leg ============================== -->
      <body name="left_hip_pitch_link" pos="0 0.064452 -0.1027">
        <inertial pos="0.002741 0.047791 -0.02606" quat="0.954862 0.293964 0.0302556 0.030122"
                  mass="1.35" diaginertia="0.00181517 0.00153422 0.00116212"/>
        <joint name="left_hip_pitch_joint" class="m7520_14" axis="0 1 0" range="-2.5307 2.8798"/>
        <geom class="g1_visual" type="cylinder" size="0.045 0.025" pos="0 0.03 -0.02"
              quat="0.707107 0.707107 0 0"/>
        <body name="left_hip_roll_link" pos="0 0.052 -0.030465" quat="0.996179 0 -0.0873386 0">
          <inertial pos="0.029812 -0.001045 -0.087934"
                    quat="0.977808 -1.97119e-05 0.205576 -0.0403793" mass="1.52"
                    diaginertia="0.00254986 0.00241169 0.00148755"/>
          <joint name="left_hip_roll_joint" class="m7520_22" axis="1 0 0" range="-0.5236 2.9671"/>
          <geom name="left_hip_collision" type="capsule" size="0.06" fromto="0.02 0 0 0.02 0 -0.08"/>
          <body name="left_hip_yaw_link" pos="0.025001 0 -0.12412">
            <inertial pos="-0.057709 -0.010981 -0.15078" quat="0.600598 0.15832 0.223482 0.751181"
                      mass="1.702" diaginertia="0.00776166 0.00717575 0.00160139"/>
            <joint name="left_hip_yaw_joint" class="m7520_14" axis="0 0 1" range="-2.7576 2.7576"/>
            <geom name="left_thigh_collision" type="capsule" size="0.055"
                  fromto="0 0 -0.03 -0.06 0 -0.17"/>
            <body name="left_knee_link" pos="-0.078273 0.0021489 -0.17734"
                  quat="0.996179 0 0.0873386 0">
              <inertial pos="0.005457 0.003964 -0.12074"
                        quat="0.923418 -0.0327699 0.0158246 0.382067" mass="1.932"
                        diaginertia="0.0113804 0.0112778 0.00146458"/>
              <joint name="left_knee_joint" class="m7520_22" axis="0 1 0" range="-0.087267 2.8798"/>
              <geom name="left_shin_collision" type="capsule" size="0.045"
                    fromto="0.01 0 0 0.01 0 -0.15"/>
              <geom name="left_linkage_brace_collision" type="capsule" size="0.03"
                    fromto="0.01 0 -0.2 0.01 0 -0.28"/>
              <body name="left_ankle_pitch_link" pos="0 -9.4445e-05 -0.30001">
                <inertial pos="-0.007269 0 0.011137" quat="0.603053 0.369225 0.369225 0.603053"
                          mass="0.074" diaginertia="1.89e-05 1.40805e-05 6.9195e-06"/>
                <joint name="left_ankle_pitch_joint" class="m5020x2" axis="0 1 0"
                       range="-0.87267 0.5236"/>
                <geom class="g1_visual" type="sphere" size="0.02"/>
                <body name="left_ankle_roll_link" pos="0 0 -0.017558">
                  <inertial pos="0.026505 0 -0.016425"
                            quat="-0.000481092 0.728482 -0.000618967 0.685065" mass="0.608"
                            diaginertia="0.00167218 0.0016161 0.000217621"/>
                  <joint name="left_ankle_roll_joint" class="m5020x2" axis="1 0 0"
                         range="-0.2618 0.2618"/>
                  <geom name="left_foot_collision" class="g1_foot"/>
                  <site name="left_foot_site" pos="0.04 0 -0.035"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>

      <!-- ============================== right leg ============================= -->
      <body name="right_hip_pitch_link" pos="0 -0.064452 -0.1027">
        <inertial pos="0.002741 -0.047791 -0.02606" quat="0.954862 -0.293964 0.0302556 -0.030122"
                  mass="1.35" diaginertia="0.00181517 0.00153422 0.00116212"/>
        <joint name="right_hip_pitch_joint" class="m7520_14" axis="0 1 0" range="-2.5307 2.8798"/>
        <geom class="g1_visual" type="cylinder" size="0.045 0.025" pos="0 -0.03 -0.02"
              quat="0.707107 0.707107 0 0"/>
        <body name="right_hip_roll_link" pos="0 -0.052 -0.030465" quat="0.996179 0 -0.0873386 0">
          <inertial pos="0.029812 0.001045 -0.087934"
                    quat="0.977808 1.97119e-05 0.205576 0.0403793" mass="1.52"
                    diaginertia="0.00254986 0.00241169 0.00148755"/>
          <joint name="right_hip_roll_joint" class="m7520_22" axis="1 0 0" range="-2.9671 0.5236"/>
          <geom name="right_hip_collision" type="capsule" size="0.06" fromto="0.02 0 0 0.02 0 -0.08"/>
          <body name="right_hip_yaw_link" pos="0.025001 0 -0.12412">
            <inertial pos="-0.057709 0.010981 -0.15078" quat="0.751181 0.223482 0.15832 0.600598"
                      mass="1.702" diaginertia="0.00776166 0.00717575 0.00160139"/>
            <joint name="right_hip_yaw_joint" class="m7520_14" axis="0 0 1" range="-2.7576 2.7576"/>
            <geom name="right_thigh_collision" type="capsule" size="0.055"
                  fromto="0 0 -0.03 -0.06 0 -0.17"/>
            <body name="right_knee_link" pos="-0.078273 -0.0021489 -0.17734"
                  quat="0.996179 0 0.0873386 0">
              <inertial pos="0.005457 -0.003964 -0.12074"
                        quat="0.923439 0.0345276 0.0116333 -0.382012" mass="1.932"
                        diaginertia="0.011374 0.0112843 0.00146452"/>
              <joint name="right_knee_joint" class="m7520_22" axis="0 1 0" range="-0.087267 2.8798"/>
              <geom name="right_shin_collision" type="capsule" size="0.045"
                    fromto="0.01 0 0 0.01 0 -0.15"/>
              <geom name="right_linkage_brace_collision" type="capsule" size="0.03"
                    fromto="0.01 0 -0.2 0.01 0 -0.28"/>
              <body name="right_ankle_pitch_link" pos="0 9.4445e-05 -0.30001">
                <inertial pos="-0.007269 0 0.011137" quat="0.603053 0.369225 0.369225 0.603053"
                          mass="0.074" diaginertia="1.89e-05 1.40805e-05 6.9195e-06"/>
                <joint name="right_ankle_pitch_joint" class="m5020x2" axis="0 1 0"
                       range="-0.87267 0.5236"/>
                <geom class="g1_visual" type="sphere" size="0.02"/>
                <body name="right_ankle_roll_link" pos="0 0 -0.017558">
                  <inertial pos="0.026505 0 -0.016425"
                            quat="0.000481092 0.728482 0.000618967 0.685065" mass="0.608"
                            diaginertia="0.00167218 0.0016161 0.000217621"/>
                  <joint name="right_ankle_roll_joint" class="m5020x2" axis="1 0 0"
                         range="-0.2618 0.2618"/>
                  <geom name="right_foot_collision" class="g1_foot"/>
                  <site name="right_foot_site" pos="0.04 0 -0.035"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>

      <!-- ============================ waist and torso ========================= -->
      <body name="waist_yaw_link">
        <inertial pos="0.003494 0.000233 0.018034" mass="0.214"
                  diaginertia="0.000163531 0.000107714 0.000102205"/>
        <joint name="waist_yaw_joint" class="m7520_14" axis="0 0 1" range="-2.618 2.618"/>
        <geom class="g1_visual" type="cylinder" size="0.04 0.015" pos="0 0 0.02"/>
        <body name="waist_roll_link" pos="-0.0039635 0 0.044">
          <inertial pos="0 2.3e-05 0" mass="0.086" diaginertia="8.245e-06 7.079e-06 6.339e-06"/>
          <joint name="waist_roll_joint" class="m5020x2" axis="1 0 0" range="-0.52 0.52"/>
          <body name="torso_link">
            <inertial pos="0.00203158 0.000339683 0.184568" mass="7.818"
                      diaginertia="0.121847 0.109825 0.0273735"/>
            <joint name="waist_pitch_joint" class="m5020x2" axis="0 1 0" range="-0.52 0.52"/>
            <geom name="torso_collision" type="capsule" size="0.09" fromto="0.01 0 0.08 0.01 0 0.2"/>
            <geom name="head_collision" type="sphere" size="0.06" pos="0 0 0.43"/>
            <geom class="g1_visual" type="box" size="0.06 0.1 0.05" pos="0.005 0 0.25"/>
            <geom class="g1_visual" type="capsule" size="0.025" fromto="0 0 0.3 0 0 0.37"/>
            <site name="imu_torso" pos="-0.03959 -0.00224 0.14792"/>
            <!-- Livox MID-360 in the head, slightly pitched, as mounted on the G1 -->
            <site name="lidar" pos="0.0002835 0.00003 0.41618" quat="0.999799 0 0.020069 0"/>

            <!-- ============================ left arm ============================ -->
            <body name="left_shoulder_pitch_link" pos="0.0039563 0.10022 0.24778"
                  quat="0.990264 0.139201 1.38722e-05 -9.86868e-05">
              <inertial pos="0 0.035892 -0.011628" quat="0.654152 0.0130458 -0.326267 0.68225"
                        mass="0.718" diaginertia="0.000465864 0.000432842 0.000406394"/>
              <joint name="left_shoulder_pitch_joint" class="m5020" axis="0 1 0"
                     range="-3.0892 2.6704"/>
              <geom class="g1_visual" type="cylinder" size="0.03 0.025" pos="0 0.04 -0.01"
                    quat="0.707107 0.707107 0 0"/>
              <body name="left_shoulder_roll_link" pos="0 0.038 -0.013831"
                    quat="0.990268 -0.139172 0 0">
                <inertial pos="-0.000227 0.00727 -0.063243"
                          quat="0.701256 -0.0196223 -0.00710317 0.712604" mass="0.643"
                          diaginertia="0.000691311 0.000618011 0.000388977"/>
                <joint name="left_shoulder_roll_joint" class="m5020" axis="1 0 0"
                       range="-1.5882 2.2515"/>
                <geom class="g1_visual" type="cylinder" size="0.03 0.015" pos="-0.004 0.006 -0.053"/>
                <body name="left_shoulder_yaw_link" pos="0 0.00624 -0.1032">
                  <inertial pos="0.010773 -0.002949 -0.072009"
                            quat="0.716879 -0.0964829 -0.0679942 0.687134" mass="0.734"
                            diaginertia="0.00106187 0.00103217 0.000400661"/>
                  <joint name="left_shoulder_yaw_joint" class="m5020" axis="0 0 1"
                         range="-2.618 2.618"/>
                  <geom name="left_shoulder_yaw_collision" type="capsule" size="0.035"
                        fromto="0 0 -0.08 0 0 0.05"/>
                  <body name="left_elbow_link" pos="0.015783 0 -0.080518">
                    <inertial pos="0.064956 0.004454 -0.010062"
                              quat="0.541765 0.636132 0.388821 0.388129" mass="0.6"
                              diaginertia="0.000443035 0.000421612 0.000259353"/>
                    <joint name="left_elbow_joint" class="m5020" axis="0 1 0"
                           range="-1.0472 2.0944"/>
                    <geom name="left_elbow_collision" type="capsule" size="0.035"
                          fromto="-0.01 0 -0.01 0.08 0 -0.01"/>
                    <body name="left_wrist_roll_link" pos="0.1 0.00188791 -0.01">
                      <inertial pos="0.0171394 0.000537591 4.8864e-07"
                                quat="0.575338 0.411667 -0.574906 0.411094" mass="0.085445"
                                diaginertia="5.48211e-05 4.96646e-05 3.57798e-05"/>
                      <joint name="left_wrist_roll_joint" class="m5020" axis="1 0 0"
                             range="-1.97222 1.97222"/>
                      <geom class="g1_visual" type="cylinder" size="0.03 0.015" pos="0.015 0 0"
                            quat="0.707107 0 0.707107 0"/>
                      <body name="left_wrist_pitch_link" pos="0.038 0 0">
                        <inertial pos="0.0229999 -0.00111685 -0.00111658"
                                  quat="0.249998 0.661363 0.293036 0.643608" mass="0.48405"
                                  diaginertia="0.000430353 0.000429873 0.000164648"/>
                        <joint name="left_wrist_pitch_joint" class="m4010" axis="0 1 0"
                               range="-1.61443 1.61443"/>
                        <geom name="left_wrist_collision" type="capsule" size="0.035"
                              fromto="-0.01 0 0 0.06 0 0"/>
                        <body name="left_wrist_yaw_link" pos="0.046 0 0">
                          <inertial pos="0.0708244 0.000191745 0.00161742"
                                    quat="0.510571 0.526295 0.468078 0.493188" mass="0.254576"
                                    diaginertia="0.000646113 0.000559993 0.000147566"/>
                          <joint name="left_wrist_yaw_joint" class="m4010" axis="0 0 1"
                                 range="-1.61443 1.61443"/>
                          <geom name="left_hand_collision" type="capsule" size="0.035"
                                fromto="0.07 0 0 0.15 -0.02 0"/>
                          <site name="left_hand_site" pos="0.08 0 0"/>
                        </body>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>

            <!-- ============================ right arm =========================== -->
            <body name="right_shoulder_pitch_link" pos="0.0039563 -0.10021 0.24778"
                  quat="0.990264 -0.139201 1.38722e-05 9.86868e-05">
              <inertial pos="0 -0.035892 -0.011628" quat="0.68225 -0.326267 0.0130458 0.654152"
                        mass="0.718" diaginertia="0.000465864 0.000432842 0.000406394"/>
              <joint name="right_shoulder_pitch_joint" class="m5020" axis="0 1 0"
                     range="-3.0892 2.6704"/>
              <geom class="g1_visual" type="cylinder" size="0.03 0.025" pos="0 -0.04 -0.01"
                    quat="0.707107 0.707107 0 0"/>
              <body name="right_shoulder_roll_link" pos="0 -0.038 -0.013831"
                    quat="0.990268 0.139172 0 0">
                <inertial pos="-0.000227 -0.00727 -0.063243"
                          quat="0.712604 -0.00710317 -0.0196223 0.701256" mass="0.643"
                          diaginertia="0.000691311 0.000618011 0.000388977"/>
                <joint name="right_shoulder_roll_joint" class="m5020" axis="1 0 0"
                       range="-2.2515 1.5882"/>
                <geom class="g1_visual" type="cylinder" size="0.03 0.015"
                      pos="-0.004 -0.006 -0.053"/>
                <body name="right_shoulder_yaw_link" pos="0 -0.00624 -0.1032">
                  <inertial pos="0.010773 0.002949 -0.072009"
                            quat="0.687134 -0.0679942 -0.0964829 0.716879" mass="0.734"
                            diaginertia="0.00106187 0.00103217 0.000400661"/>
                  <joint name="right_shoulder_yaw_joint" class="m5020" axis="0 0 1"
                         range="-2.618 2.618"/>
                  <geom name="right_shoulder_yaw_collision" type="capsule" size="0.035"
                        fromto="0 0 -0.08 0 0 0.05"/>
                  <body name="right_elbow_link" pos="0.015783 0 -0.080518">
                    <inertial pos="0.064956 -0.004454 -0.010062"
                              quat="0.388129 0.388821 0.636132 0.541765" mass="0.6"
                              diaginertia="0.000443035 0.000421612 0.000259353"/>
                    <joint name="right_elbow_joint" class="m5020" axis="0 1 0"
                           range="-1.0472 2.0944"/>
                    <geom name="right_elbow_collision" type="capsule" size="0.035"
                          fromto="-0.01 0 -0.01 0.08 0 -0.01"/>
                    <body name="right_wrist_roll_link" pos="0.1 -0.00188791 -0.01">
                      <inertial pos="0.0171394 -0.000537591 4.8864e-07"
                                quat="0.411667 0.575338 -0.411094 0.574906" mass="0.085445"
                                diaginertia="5.48211e-05 4.96646e-05 3.57798e-05"/>
                      <joint name="right_wrist_roll_joint" class="m5020" axis="1 0 0"
                             range="-1.97222 1.97222"/>
                      <geom class="g1_visual" type="cylinder" size="0.03 0.015" pos="0.015 0 0"
                            quat="0.707107 0 0.707107 0"/>
                      <body name="right_wrist_pitch_link" pos="0.038 0 0">
                        <inertial pos="0.0229999 0.00111685 -0.00111658"
                                  quat="0.643608 0.293036 0.661363 0.249998" mass="0.48405"
                                  diaginertia="0.000430353 0.000429873 0.000164648"/>
                        <joint name="right_wrist_pitch_joint" class="m4010" axis="0 1 0"
                               range="-1.61443 1.61443"/>
                        <geom name="right_wrist_collision" type="capsule" size="0.035"
                              fromto="-0.01 0 0 0.06 0 0"/>
                        <body name="right_wrist_yaw_link" pos="0.046 0 0">
                          <inertial pos="0.0708244 -0.000191745 0.00161742"
                                    quat="0.493188 0.468078 0.526295 0.510571" mass="0.254576"
                                    diaginertia="0.000646113 0.000559993 0.000147566"/>
                          <joint name="right_wrist_yaw_joint" class="m4010" axis="0 0 1"
                                 range="-1.61443 1.61443"/>
                          <geom name="right_hand_collision" type="capsule" size="0.035"
                                fromto="0.07 0 0 0.15 0.02 0"/>
                          <site name="right_hand_site" pos="0.08 0 0"/>
                        </body>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <!-- Torque motors, Unitree motor order 0..28; ctrlrange = +-tau_max (g1_joints.md, UM column). -->
  <actuator>
    <motor class="g1" name="left_hip_pitch" joint="left_hip_pitch_joint" ctrlrange="-88 88"/>
    <motor class="g1" name="left_hip_roll" joint="left_hip_roll_joint" ctrlrange="-88 88"/>
    <motor class="g1" name="left_hip_yaw" joint="left_hip_yaw_joint" ctrlrange="-88 88"/>
    <motor class="g1" name="left_knee" joint="left_knee_joint" ctrlrange="-139 139"/>
    <motor class="g1" name="left_ankle_pitch" joint="left_ankle_pitch_joint" ctrlrange="-50 50"/>
    <motor class="g1" name="left_ankle_roll" joint="left_ankle_roll_joint" ctrlrange="-50 50"/>
    <motor class="g1" name="right_hip_pitch" joint="right_hip_pitch_joint" ctrlrange="-88 88"/>
    <motor class="g1" name="right_hip_roll" joint="right_hip_roll_joint" ctrlrange="-88 88"/>
    <motor class="g1" name="right_hip_yaw" joint="right_hip_yaw_joint" ctrlrange="-88 88"/>
    <motor class="g1" name="right_knee" joint="right_knee_joint" ctrlrange="-139 139"/>
    <motor class="g1" name="right_ankle_pitch" joint="right_ankle_pitch_joint" ctrlrange="-50 50"/>
    <motor class="g1" name="right_ankle_roll" joint="right_ankle_roll_joint" ctrlrange="-50 50"/>
    <motor class="g1" name="waist_yaw" joint="waist_yaw_joint" ctrlrange="-88 88"/>
    <motor class="g1" name="waist_roll" joint="waist_roll_joint" ctrlrange="-50 50"/>
    <motor class="g1" name="waist_pitch" joint="waist_pitch_joint" ctrlrange="-50 50"/>
    <motor class="g1" name="left_shoulder_pitch" joint="left_shoulder_pitch_joint" ctrlrange="-25 25"/>
    <motor class="g1" name="left_shoulder_roll" joint="left_shoulder_roll_joint" ctrlrange="-25 25"/>
    <motor class="g1" name="left_shoulder_yaw" joint="left_shoulder_yaw_joint" ctrlrange="-25 25"/>
    <motor class="g1" name="left_elbow" joint="left_elbow_joint" ctrlrange="-25 25"/>
    <motor class="g1" name="left_wrist_roll" joint="left_wrist_roll_joint" ctrlrange="-25 25"/>
    <motor class="g1" name="left_wrist_pitch" joint="left_wrist_pitch_joint" ctrlrange="-5 5"/>
    <motor class="g1" name="left_wrist_yaw" joint="left_wrist_yaw_joint" ctrlrange="-5 5"/>
    <motor class="g1" name="right_shoulder_pitch" joint="right_shoulder_pitch_joint" ctrlrange="-25 25"/>
    <motor class="g1" name="right_shoulder_roll" joint="right_shoulder_roll_joint" ctrlrange="-25 25"/>
    <motor class="g1" name="right_shoulder_yaw" joint="right_shoulder_yaw_joint" ctrlrange="-25 25"/>
    <motor class="g1" name="right_elbow" joint="right_elbow_joint" ctrlrange="-25 25"/>
    <motor class="g1" name="right_wrist_roll" joint="right_wrist_roll_joint" ctrlrange="-25 25"/>
    <motor class="g1" name="right_wrist_pitch" joint="right_wrist_pitch_joint" ctrlrange="-5 5"/>
    <motor class="g1" name="right_wrist_yaw" joint="right_wrist_yaw_joint" ctrlrange="-5 5"/>
  </actuator>

  <sensor>
    <framequat name="imu_pelvis_quat" objtype="site" objname="imu_pelvis"/>
    <gyro name="imu_pelvis_gyro" site="imu_pelvis"/>
    <accelerometer name="imu_pelvis_acc" site="imu_pelvis"/>
    <framequat name="imu_torso_quat" objtype="site" objname="imu_torso"/>
    <gyro name="imu_torso_gyro" site="imu_torso"/>
    <accelerometer name="imu_torso_acc" site="imu_torso"/>
  </sensor>

  <!-- Default standing pose (Unitree RL deploy): legs {-0.1, 0, 0, 0.3, -0.2, 0}, others 0.
       Root height puts both soles on z = 0. -->
  
</mujoco>
