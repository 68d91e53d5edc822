<!--
  Universal Robots UR10e (e-Series), rigid arm, for vphri_mj.

  Kinematics: UR's standard DH ("DH parameters for calculations of kinematics and dynamics"); each
  body is attached to its link at its joint, with z along the joint (the modified-DH frame built
  from UR's standard DH), so every joint is a hinge about its body's z axis. The world frame is
  UR's base frame; joint signs and zero configuration are UR's (all joints at 0: arm straight out
  along -x, horizontal). Every number is sourced in README.md beside this file; the inertials come
  from scripts/derive_robot_models.py. Minimum MuJoCo version: 3.2 (tested on 4.0.1).
-->
<mujoco model="ur10e">
  <compiler angle="radian" autolimits="true"/>

  <option integrator="implicitfast"/>

  <default>
    <default class="ur10e">
      <material specular="0.5" shininess="0.25"/>
      <!-- damping and friction 0: the rigid model of the paper's Eq. 1 has neither. Joint range:
           +-360 deg on every joint (UR's datasheet). -->
      <joint axis="0 0 1" range="-6.28319 6.28319" damping="0" frictionloss="0"/>
      <!-- Joint sizes: rated torque of each joint (UR, via Universal_Robots_ROS2_Description
           config/ur10e/joint_limits.yaml) as forcerange and ctrlrange. Armature = reflected rotor
           inertia J_rotor * N^2, N = 101 (harmonic drive, not official), J_rotor scaled with the
           torque class from the UR3's estimates; an estimate (README.md). -->
      <default class="size4">
        <joint armature="0.88"/>
        <general forcerange="-330 330" ctrlrange="-330 330"/>
      </default>
      <default class="size3">
        <joint armature="0.4"/>
        <general forcerange="-150 150" ctrlrange="-150 150"/>
      </default>
      <default class="size2">
        <joint armature="0.15"/>
        <general forcerange="-54 54" ctrlrange="-54 54"/>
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
    <material class="ur10e" name="link_grey" rgba="0.78 0.79 0.80 1"/>
    <material class="ur10e" name="cap_blue" rgba="0.45 0.62 0.75 1"/>
    <material class="ur10e" name="joint_dark" rgba="0.25 0.26 0.28 1"/>
  </asset>

  <worldbody>
    <!-- base: UR's base frame (standard-DH frame 0), z up. Fixed: its inertial does not enter the dynamics. -->
    <body name="base" childclass="ur10e">
      <inertial mass="4.0" pos="0 0 0.06381" diaginertia="0.01445 0.01445 0.01804"/>
      <geom class="visual" type="cylinder" size="0.09498 0.06381" pos="0 0 0.06381" material="link_grey"/>
      <geom class="collision" type="cylinder" size="0.09498 0.06381" pos="0 0 0.06381"/>

      <!-- joint 1: d1 = 0.1807 -->
      <body name="shoulder_link" pos="0 0 0.1807">
        <inertial mass="7.369" pos="0.021 -0.027 0" fullinertia="0.03041400615 0.03041400615 0.0207253125 0 0 0"/>
        <joint name="shoulder_pan_joint" class="size4"/>
        <geom class="visual" type="cylinder" size="0.08904 0.02654" pos="0 0 -0.02654" material="link_grey"/>
        <geom class="visual" type="cylinder" size="0.09052 0.0089" pos="0 0 -0.05308" material="joint_dark"/>
        <geom class="visual" type="cylinder" size="0.08904 0.0881" pos="0 -0.0881 0" quat="0.7071067811865476 0.7071067811865476 0 0" material="cap_blue"/>
        <geom class="collision" fromto="0 0 -0.05308 0 0 0" size="0.08904"/>
        <geom class="collision" fromto="0 0 0 0 -0.1762 0" size="0.08904"/>

        <!-- joint 2: alpha1 = pi/2; its axis is -y of shoulder_link -->
        <body name="upper_arm_link" quat="0.7071067811865476 0.7071067811865476 0 0">
          <inertial mass="13.051" pos="-0.2327 0 0.158" fullinertia="0.0367059375 0.4266331551 0.4266331551 0 0 0"/>
          <joint name="shoulder_lift_joint" class="size4"/>
          <geom class="visual" type="cylinder" size="0.06678 0.27667" pos="-0.30635 0 0.1762" quat="0.7071067811865476 0 0.7071067811865476 0" material="link_grey"/>
          <geom class="visual" type="cylinder" size="0.06975 0.08329" pos="-0.6127 0 0.10775" material="cap_blue"/>
          <geom class="collision" fromto="0 0 0.1762 -0.6127 0 0.1762" size="0.07123"/>

          <!-- joint 3: a2 = -0.6127 -->
          <body name="forearm_link" pos="-0.6127 0 0">
            <inertial mass="3.989" pos="-0.33155 0 0.068" fullinertia="0.0112190625 0.1141998851 0.1141998851 0 0 0"/>
            <joint name="elbow_joint" class="size3"/>
            <geom class="visual" type="cylinder" size="0.05342 0.2561" pos="-0.28578 0 0.0393" quat="0.7071067811865476 0 0.7071067811865476 0" material="link_grey"/>
            <geom class="visual" type="cylinder" size="0.05491 0.01484" pos="0 0 0.0393" material="joint_dark"/>
            <geom class="collision" fromto="0 0 0.0393 -0.57155 0 0.0393" size="0.05936"/>

            <!-- joint 4: a3 = -0.57155, d4 = 0.17415 -->
            <body name="wrist_1_link" pos="-0.57155 0 0.17415">
              <inertial mass="2.1" pos="0 -0.018 0.007" fullinertia="0.008260563938 0.00590625 0.008260563938 0 0 0"/>
              <joint name="wrist_1_joint" class="size2"/>
              <geom class="visual" type="cylinder" size="0.04749 0.06742" pos="0 0 -0.06742" material="cap_blue"/>
              <geom class="visual" type="cylinder" size="0.046 0.03767" pos="0 -0.03767 0" quat="0.7071067811865476 0.7071067811865476 0 0" material="link_grey"/>
              <geom class="collision" fromto="0 0 -0.13485 0 0 0" size="0.05046"/>
              <geom class="collision" fromto="0 0 0 0 -0.08275 0" size="0.04749"/>

              <!-- joint 5: alpha4 = pi/2, d5 = 0.11985; its axis is -y of wrist_1_link -->
              <body name="wrist_2_link" pos="0 -0.11985 0" quat="0.7071067811865476 0.7071067811865476 0 0">
                <inertial mass="1.98" pos="0 0.018 -0.007" fullinertia="0.005154438712 0.00556875 0.005154438712 0 0 0"/>
                <joint name="wrist_2_joint" class="size2"/>
                <geom class="visual" type="cylinder" size="0.04749 0.04452" material="cap_blue"/>
                <geom class="visual" type="cylinder" size="0.046 0.03602" pos="0 0.03602 0" quat="0.7071067811865476 0.7071067811865476 0 0" material="link_grey"/>
                <geom class="collision" fromto="0 0 -0.04452 0 0 0.04452" size="0.04897"/>
                <geom class="collision" fromto="0 0 0 0 0.0839 0" size="0.04749"/>

                <!-- joint 6: alpha5 = -pi/2, d6 = 0.11655; its axis is +y of wrist_2_link -->
                <body name="wrist_3_link" pos="0 0.11655 0" quat="0.7071067811865476 -0.7071067811865476 0 0">
                  <inertial mass="0.615" pos="0 0 -0.026" fullinertia="0.001561018753 0.001561018753 0.0017296875 0 0 0"/>
                  <joint name="wrist_3_joint" class="size2"/>
                  <geom class="visual" type="cylinder" size="0.04749 0.02374" pos="0 0 -0.02671" material="cap_blue"/>
                  <geom class="visual" type="cylinder" size="0.02968 0.002" pos="0 0 -0.001" material="joint_dark"/>
                  <geom class="collision" fromto="0 0 -0.05194 0 0 0" size="0.04897"/>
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
    <motor class="size4" name="shoulder_pan_joint" joint="shoulder_pan_joint"/>
    <motor class="size4" name="shoulder_lift_joint" joint="shoulder_lift_joint"/>
    <motor class="size3" name="elbow_joint" joint="elbow_joint"/>
    <motor class="size2" name="wrist_1_joint" joint="wrist_1_joint"/>
    <motor class="size2" name="wrist_2_joint" joint="wrist_2_joint"/>
    <motor class="size2" name="wrist_3_joint" joint="wrist_3_joint"/>
  </actuator>

  <custom>
    <!-- Rated joint speeds [rad/s] in joint order: 120, 120, 180, 180, 180, 180 deg/s (UR, via
         Universal_Robots_ROS2_Description config/ur10e/joint_limits.yaml).
         Written to 16-17 significant digits (deg x pi/180 to double precision).
         MuJoCo does not enforce them; vphri_mj checks every run against them and times a
         task's segments with them. -->
    <numeric name="max_joint_speed" data="2.0943951023931953 2.0943951023931953 3.141592653589793 3.141592653589793 3.141592653589793 3.141592653589793"/>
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
