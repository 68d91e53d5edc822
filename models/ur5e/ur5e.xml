<!--
  Universal Robots UR5e (e-Series), rigid arm, for vphri_mj.

  Kinematics: UR's standard DH ("DH parameters for calculations of kinematics and dynamics"); each
  body is attached to its link at its joint, with z along the joint (the modified-DH frame built
  from UR's standard DH), so every joint is a hinge about its body's z axis. The world frame is
  UR's base frame; joint signs and zero configuration are UR's (all joints at 0: arm straight out
  along -x, horizontal). Every number is sourced in README.md beside this file; the inertials come
  from scripts/derive_robot_models.py. Minimum MuJoCo version: 3.2 (tested on 4.0.1).
-->
<mujoco model="ur5e">
  <compiler angle="radian" autolimits="true"/>

  <option integrator="implicitfast"/>

  <default>
    <default class="ur5e">
      <material specular="0.5" shininess="0.25"/>
      <!-- damping and friction 0: the rigid model of the paper's Eq. 1 has neither. Joint range:
           +-360 deg on every joint (UR's datasheet). -->
      <joint axis="0 0 1" range="-6.28319 6.28319" damping="0" frictionloss="0"/>
      <!-- Joint sizes: rated torque of each joint (UR, via Universal_Robots_ROS2_Description
           config/ur5e/joint_limits.yaml) as forcerange and ctrlrange. Armature = reflected rotor
           inertia J_rotor * N^2, N = 101 (harmonic drive, not official), J_rotor scaled with the
           torque class from the UR3's estimates; an estimate (README.md). -->
      <default class="size3">
        <joint armature="0.4"/>
        <general forcerange="-150 150" ctrlrange="-150 150"/>
      </default>
      <default class="size1">
        <joint armature="0.1"/>
        <general forcerange="-28 28" ctrlrange="-28 28"/>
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
    <material class="ur5e" name="link_grey" rgba="0.78 0.79 0.80 1"/>
    <material class="ur5e" name="cap_blue" rgba="0.45 0.62 0.75 1"/>
    <material class="ur5e" name="joint_dark" rgba="0.25 0.26 0.28 1"/>
  </asset>

  <worldbody>
    <!-- base: UR's base frame (standard-DH frame 0), z up. Fixed: its inertial does not enter the dynamics. -->
    <body name="base" childclass="ur5e">
      <inertial mass="4.0" pos="0 0 0.05005" diaginertia="0.00889 0.00889 0.0111"/>
      <geom class="visual" type="cylinder" size="0.0745 0.05005" pos="0 0 0.05005" material="link_grey"/>
      <geom class="collision" type="cylinder" size="0.0745 0.05005" pos="0 0 0.05005"/>

      <!-- joint 1: d1 = 0.1625 -->
      <body name="shoulder_link" pos="0 0 0.1625">
        <inertial mass="3.761" pos="0 -0.00193 -0.02561" fullinertia="0.01166105885 0.01166105885 0.0067698 0 0 0"/>
        <joint name="shoulder_pan_joint" class="size3"/>
        <geom class="visual" type="cylinder" size="0.06984 0.0312" pos="0 0 -0.0312" material="link_grey"/>
        <geom class="visual" type="cylinder" size="0.071 0.00698" pos="0 0 -0.0624" material="joint_dark"/>
        <geom class="visual" type="cylinder" size="0.06984 0.069" pos="0 -0.069 0" quat="0.7071067811865476 0.7071067811865476 0 0" material="cap_blue"/>
        <geom class="collision" fromto="0 0 -0.0624 0 0 0" size="0.06984"/>
        <geom class="collision" fromto="0 0 0 0 -0.138 0" size="0.06984"/>

        <!-- joint 2: alpha1 = pi/2; its axis is -y of shoulder_link -->
        <body name="upper_arm_link" quat="0.7071067811865476 0.7071067811865476 0 0">
          <inertial mass="8.058" pos="-0.2125 0 0.11336" fullinertia="0.0145044 0.1285418875 0.1285418875 0 0 0"/>
          <joint name="shoulder_lift_joint" class="size3"/>
          <geom class="visual" type="cylinder" size="0.05238 0.18922" pos="-0.2125 0 0.138" quat="0.7071067811865476 0 0.7071067811865476 0" material="link_grey"/>
          <geom class="visual" type="cylinder" size="0.05471 0.07714" pos="-0.425 0 0.0725" material="cap_blue"/>
          <geom class="collision" fromto="0 0 0.138 -0.425 0 0.138" size="0.05587"/>

          <!-- joint 3: a2 = -0.425 -->
          <body name="forearm_link" pos="-0.425 0 0">
            <inertial mass="2.846" pos="-0.2422 0 0.0265" fullinertia="0.0051228 0.03904257589 0.03904257589 0 0 0"/>
            <joint name="elbow_joint" class="size3"/>
            <geom class="visual" type="cylinder" size="0.0419 0.17282" pos="-0.1961 0 0.007" quat="0.7071067811865476 0 0.7071067811865476 0" material="link_grey"/>
            <geom class="visual" type="cylinder" size="0.04307 0.01164" pos="0 0 0.007" material="joint_dark"/>
            <geom class="collision" fromto="0 0 0.007 -0.3922 0 0.007" size="0.04656"/>

            <!-- joint 4: a3 = -0.3922, d4 = 0.1333 -->
            <body name="wrist_1_link" pos="-0.3922 0 0.1333">
              <inertial mass="1.37" pos="0 -0.01634 -0.0018" fullinertia="0.003261614942 0.002466 0.003261614942 0 0 0"/>
              <joint name="wrist_1_joint" class="size1"/>
              <geom class="visual" type="cylinder" size="0.03725 0.06315" pos="0 0 -0.06315" material="cap_blue"/>
              <geom class="visual" type="cylinder" size="0.03608 0.03239" pos="0 -0.03239 0" quat="0.7071067811865476 0.7071067811865476 0 0" material="link_grey"/>
              <geom class="collision" fromto="0 0 -0.1263 0 0 0" size="0.03958"/>
              <geom class="collision" fromto="0 0 0 0 -0.0706 0" size="0.03725"/>

              <!-- joint 5: alpha4 = pi/2, d5 = 0.0997; its axis is -y of wrist_1_link -->
              <body name="wrist_2_link" pos="0 -0.0997 0" quat="0.7071067811865476 0.7071067811865476 0 0">
                <inertial mass="1.3" pos="0 0.01634 -0.0018" fullinertia="0.002246843083 0.00234 0.002246843083 0 0 0"/>
                <joint name="wrist_2_joint" class="size1"/>
                <geom class="visual" type="cylinder" size="0.03725 0.03492" material="cap_blue"/>
                <geom class="visual" type="cylinder" size="0.03608 0.03234" pos="0 0.03234 0" quat="0.7071067811865476 0.7071067811865476 0 0" material="link_grey"/>
                <geom class="collision" fromto="0 0 -0.03492 0 0 0.03492" size="0.03841"/>
                <geom class="collision" fromto="0 0 0 0 0.07399 0" size="0.03725"/>

                <!-- joint 6: alpha5 = -pi/2, d6 = 0.0996; its axis is +y of wrist_2_link -->
                <body name="wrist_3_link" pos="0 0.0996 0" quat="0.7071067811865476 -0.7071067811865476 0 0">
                  <inertial mass="0.365" pos="0 0 -0.001159" fullinertia="0.0006302382 0.0006302382 0.000657 0 0 0"/>
                  <joint name="wrist_3_joint" class="size1"/>
                  <geom class="visual" type="cylinder" size="0.03725 0.01862" pos="0 0 -0.02095" material="cap_blue"/>
                  <geom class="visual" type="cylinder" size="0.02328 0.002" pos="0 0 -0.001" material="joint_dark"/>
                  <geom class="collision" fromto="0 0 -0.04074 0 0 0" size="0.03841"/>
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
    <motor class="size3" name="shoulder_pan_joint" joint="shoulder_pan_joint"/>
    <motor class="size3" name="shoulder_lift_joint" joint="shoulder_lift_joint"/>
    <motor class="size3" name="elbow_joint" joint="elbow_joint"/>
    <motor class="size1" name="wrist_1_joint" joint="wrist_1_joint"/>
    <motor class="size1" name="wrist_2_joint" joint="wrist_2_joint"/>
    <motor class="size1" name="wrist_3_joint" joint="wrist_3_joint"/>
  </actuator>

  <custom>
    <!-- Rated joint speeds [rad/s] in joint order: 180 deg/s on every joint (UR, via
         Universal_Robots_ROS2_Description config/ur5e/joint_limits.yaml).
         Written to 16-17 significant digits (deg x pi/180 to double precision).
         MuJoCo does not enforce them; vphri_mj checks every run against them and times a
         task's segments with them. -->
    <numeric name="max_joint_speed" data="3.141592653589793 3.141592653589793 3.141592653589793 3.141592653589793 3.141592653589793 3.141592653589793"/>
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
