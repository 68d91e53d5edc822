<!--
  Universal Robots UR3e (e-Series), rigid arm, for vphri_mj.

  Kinematics: UR's standard DH ("DH parameters for calculations of kinematics and dynamics"); each
  body is attached to its link at its joint, with z along the joint (the modified-DH frame built
  from UR's standard DH), so every joint is a hinge about its body's z axis. The world frame is
  UR's base frame; joint signs and zero configuration are UR's (all joints at 0: arm straight out
  along -x, horizontal). Every number is sourced in README.md beside this file; the inertials come
  from scripts/derive_robot_models.py. Minimum MuJoCo version: 3.2 (tested on 4.0.1).
-->
<mujoco model="ur3e">
  <compiler angle="radian" autolimits="true"/>

  <option integrator="implicitfast"/>

  <default>
    <default class="ur3e">
      <material specular="0.5" shininess="0.25"/>
      <!-- damping and friction 0: the rigid model of the paper's Eq. 1 has neither. Joint range:
           +-360 deg on every joint (UR's datasheet). -->
      <joint axis="0 0 1" range="-6.28319 6.28319" damping="0" frictionloss="0"/>
      <!-- Joint sizes: rated torque of each joint (UR, via Universal_Robots_ROS2_Description
           config/ur3e/joint_limits.yaml) as forcerange and ctrlrange. Armature = reflected rotor
           inertia J_rotor * N^2, N = 101 (harmonic drive, not official), J_rotor scaled with the
           torque class from the UR3's estimates; an estimate (README.md). -->
      <default class="size2">
        <joint armature="0.15"/>
        <general forcerange="-54 54" ctrlrange="-54 54"/>
      </default>
      <default class="size1">
        <joint armature="0.1"/>
        <general forcerange="-28 28" ctrlrange="-28 28"/>
      </default>
      <default class="size0">
        <joint armature="0.03"/>
        <general forcerange="-9 9" ctrlrange="-9 9"/>
      </default>
      <default class="visual">
        <geom type="capsule" contype="0" conaffinity="0" group="2" density="0"/>
      </default>
      <!-- Arm collision geoms collide with the world (floor, wall), never with each other:
           contype 1, conaffinity 0 (MuJoCo's contype/conaffinity rule). -->
      <default class="collision">
        <geom type="capsule" contype="1" conaffinity="0" group="3" density="0" rgba="0.8 0.3 0.3 0.3"/>
      </default>
    </default>
  </default>

  <asset>
    <material class="ur3e" name="link_grey" rgba="0.78 0.79 0.80 1"/>
    <material class="ur3e" name="cap_blue" rgba="0.45 0.62 0.75 1"/>
    <material class="ur3e" name="joint_dark" rgba="0.25 0.26 0.28 1"/>
  </asset>

  <worldbody>
    <!-- base: UR's base frame (standard-DH frame 0), z up. Fixed: its inertial does not enter the dynamics. -->
    <body name="base" childclass="ur3e">
      <inertial mass="2.0" pos="0 0 0.043" diaginertia="0.00328 0.00328 0.0041"/>
      <geom class="visual" type="cylinder" size="0.064 0.043" pos="0 0 0.043" material="link_grey"/>
      <geom class="collision" type="cylinder" size="0.064 0.043" pos="0 0 0.043"/>

      <!-- joint 1: d1 = 0.15185 -->
      <body name="shoulder_link" pos="0 0 0.15185">
        <inertial mass="1.98" pos="0 0 -0.02" fullinertia="0.006589014713 0.006589014713 0.00556875 0 0 0"/>
        <joint name="shoulder_pan_joint" class="size2"/>
        <geom class="visual" type="cylinder" size="0.06 0.03293" pos="0 0 -0.03293" material="link_grey"/>
        <geom class="visual" type="cylinder" size="0.061 0.006" pos="0 0 -0.06585" material="joint_dark"/>
        <geom class="visual" type="cylinder" size="0.06 0.06" pos="0 -0.06 0" quat="0.7071067811865476 0.7071067811865476 0 0" material="cap_blue"/>
        <geom class="collision" fromto="0 0 -0.06585 0 0 0" size="0.06"/>
        <geom class="collision" fromto="0 0 0 0 -0.12 0" size="0.06"/>

        <!-- joint 2: alpha1 = pi/2; its axis is -y of shoulder_link -->
        <body name="upper_arm_link" quat="0.7071067811865476 0.7071067811865476 0 0">
          <inertial mass="3.4445" pos="-0.11355 0 0.1157" fullinertia="0.00968765625 0.02187016457 0.02187016457 0 0 0"/>
          <joint name="shoulder_lift_joint" class="size2"/>
          <geom class="visual" type="cylinder" size="0.045 0.10177" pos="-0.12177 0 0.12" quat="0.7071067811865476 0 0.7071067811865476 0" material="link_grey"/>
          <geom class="visual" type="cylinder" size="0.047 0.0565" pos="-0.24355 0 0.0735" material="cap_blue"/>
          <geom class="collision" fromto="0 0 0.12 -0.24355 0 0.12" size="0.048"/>

          <!-- joint 3: a2 = -0.24355 -->
          <body name="forearm_link" pos="-0.24355 0 0">
            <inertial mass="1.437" pos="-0.1632 0 0.0238" fullinertia="0.0040415625 0.00746392649 0.00746392649 0 0 0"/>
            <joint name="elbow_joint" class="size1"/>
            <geom class="visual" type="cylinder" size="0.036 0.0866" pos="-0.1066 0 0.027" quat="0.7071067811865476 0 0.7071067811865476 0" material="link_grey"/>
            <geom class="visual" type="cylinder" size="0.037 0.01" pos="0 0 0.027" material="joint_dark"/>
            <geom class="collision" fromto="0 0 0.027 -0.2132 0 0.027" size="0.04"/>

            <!-- joint 4: a3 = -0.2132, d4 = 0.13105 -->
            <body name="wrist_1_link" pos="-0.2132 0 0.13105">
              <inertial mass="0.871" pos="0 -0.01 0" fullinertia="0.002471397356 0.0024496875 0.002471397356 0 0 0"/>
              <joint name="wrist_1_joint" class="size0"/>
              <geom class="visual" type="cylinder" size="0.032 0.05203" pos="0 0 -0.05203" material="cap_blue"/>
              <geom class="visual" type="cylinder" size="0.031 0.02767" pos="0 -0.02767 0" quat="0.7071067811865476 0.7071067811865476 0 0" material="link_grey"/>
              <geom class="collision" fromto="0 0 -0.10405 0 0 0" size="0.034"/>
              <geom class="collision" fromto="0 0 0 0 -0.06035 0" size="0.032"/>

              <!-- joint 5: alpha4 = pi/2, d5 = 0.08535; its axis is -y of wrist_1_link -->
              <body name="wrist_2_link" pos="0 -0.08535 0" quat="0.7071067811865476 0.7071067811865476 0 0">
                <inertial mass="0.805" pos="0 0.01 0" fullinertia="0.001620708009 0.0022640625 0.001620708009 0 0 0"/>
                <joint name="wrist_2_joint" class="size0"/>
                <geom class="visual" type="cylinder" size="0.032 0.03" material="cap_blue"/>
                <geom class="visual" type="cylinder" size="0.031 0.03105" pos="0 0.03105 0" quat="0.7071067811865476 0.7071067811865476 0 0" material="link_grey"/>
                <geom class="collision" fromto="0 0 -0.03 0 0 0.03" size="0.033"/>
                <geom class="collision" fromto="0 0 0 0 0.0701 0" size="0.032"/>

                <!-- joint 6: alpha5 = -pi/2, d6 = 0.0921; its axis is +y of wrist_2_link -->
                <body name="wrist_3_link" pos="0 0.0921 0" quat="0.7071067811865476 -0.7071067811865476 0 0">
                  <inertial mass="0.261" pos="0 0 -0.02" fullinertia="0.0005515236675 0.0005515236675 0.0007340625 0 0 0"/>
                  <!-- the UR3e's end joint turns without limit (UR3e datasheet) -->
                  <joint name="wrist_3_joint" class="size0" limited="false"/>
                  <geom class="visual" type="cylinder" size="0.032 0.016" pos="0 0 -0.018" material="cap_blue"/>
                  <geom class="visual" type="cylinder" size="0.02 0.002" pos="0 0 -0.001" material="joint_dark"/>
                  <geom class="collision" fromto="0 0 -0.035 0 0 0" size="0.033"/>
                  <!-- the tool flange: UR's standard-DH frame 6 (tool0) -->
                  <site name="attachment_site" size="0.005" rgba="0.9 0.1 0.1 1" group="4"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <!-- Torque (motor) actuators, gear 1: ctrl is the joint torque [Nm]. -->
    <motor class="size2" name="shoulder_pan_joint" joint="shoulder_pan_joint"/>
    <motor class="size2" name="shoulder_lift_joint" joint="shoulder_lift_joint"/>
    <motor class="size1" name="elbow_joint" joint="elbow_joint"/>
    <motor class="size0" name="wrist_1_joint" joint="wrist_1_joint"/>
    <motor class="size0" name="wrist_2_joint" joint="wrist_2_joint"/>
    <motor class="size0" name="wrist_3_joint" joint="wrist_3_joint"/>
  </actuator>

  <custom>
    <!-- Rated joint speeds [rad/s] in joint order: 180, 180, 180, 360, 360, 360 deg/s (UR, via
         Universal_Robots_ROS2_Description config/ur3e/joint_limits.yaml).
         Written to 16-17 significant digits (deg x pi/180 to double precision).
         MuJoCo does not enforce them; vphri_mj checks every run against them and times a
         task's segments with them. -->
    <numeric name="max_joint_speed" data="3.141592653589793 3.141592653589793 3.141592653589793 6.283185307179586 6.283185307179586 6.283185307179586"/>
    <!-- Joint acceleration limits [rad/s^2]: 5 on every joint (Universal_Robots_ROS2_Driver,
         ur_moveit_config/config/joint_limits.yaml; UR: the robot has no joint acceleration
         limits of its own, only torque limits, and these were "chosen conservatively" for time
         parameterisation). vphri_mj times a task's segments with them. -->
    <numeric name="max_joint_acceleration" data="5 5 5 5 5 5"/>
  </custom>

  <keyframe>
    <!-- home: upper arm up, forearm out, tool pointing down, UR's usual working pose. -->
    <key name="home" qpos="0 -1.5707963 1.5707963 -1.5707963 -1.5707963 0"/>
  </keyframe>
</mujoco>
