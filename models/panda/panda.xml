<!--
  Franka Emika Panda, rigid 7-joint arm without hand, for vphri_mj.

  Kinematics: Franka's modified DH (Craig) from its "Robot and interface specifications"; body i is
  Franka's frame i, so every joint is a hinge about its body's z axis, and the flange is 0.107 m
  beyond frame 7 along its z. The world frame is Franka's frame 0 (base, z up). Dynamics: the
  feasible parameters p-hat of C. Gaz et al., IEEE RA-L 4(4) 2019 (supplementary Tables VIII and
  IX), which are given in these same link frames. Every number is sourced in README.md beside this
  file. Minimum MuJoCo version: 3.2 (tested on 4.0.1).
-->
<mujoco model="panda">
  <compiler angle="radian" autolimits="true"/>

  <option integrator="implicitfast"/>

  <default>
    <default class="panda">
      <material specular="0.5" shininess="0.25"/>
      <!-- damping and friction 0: the rigid model of the paper's Eq. 1 has neither (Gaz et al.
           identify friction separately; README.md). Ranges are set per joint below. -->
      <joint axis="0 0 1" damping="0" frictionloss="0"/>
      <!-- Joint sizes: Franka's torque limits (87 Nm joints 1-4, 12 Nm joints 5-7) as forcerange and
           ctrlrange. Armature = reflected rotor inertia, scaled with the torque class from the UR3's
           estimates; Franka publishes no rotor inertia or gear ratio, so this is an estimate (README.md). -->
      <default class="size_large">
        <joint armature="0.23"/>
        <general forcerange="-87 87" ctrlrange="-87 87"/>
      </default>
      <default class="size_small">
        <joint armature="0.03"/>
        <general forcerange="-12 12" ctrlrange="-12 12"/>
      </default>
      <default class="visual">
        <geom type="capsule" contype="0" conaffinity="0" group="2" density="0" material="white"/>
      </default>
      <!-- Arm collision geoms collide with the world (floor, wall), never with each other:
           contype 1, conaffinity 0 (MuJoCo's contype/conaffinity rule). -->
      <default class="collision">
        <geom type="capsule" contype="1" conaffinity="0" group="3" density="0" rgba="0.8 0.3 0.3 0.3"/>
      </default>
    </default>
  </default>

  <asset>
    <material class="panda" name="white" rgba="0.95 0.95 0.95 1"/>
    <material class="panda" name="dark" rgba="0.2 0.2 0.22 1"/>
  </asset>

  <worldbody>
    <!-- base: Franka's link 0 (frame 0), z up. Fixed: its inertial does not enter the dynamics;
         the mass is Franka's arm mass (about 18 kg) less the identified links, rounded. -->
    <body name="base" childclass="panda">
      <inertial mass="2.0" pos="0 0 0.07" diaginertia="0.0064 0.0064 0.0064"/>
      <geom class="visual" type="cylinder" size="0.07 0.07" pos="0 0 0.07"/>
      <geom class="visual" type="cylinder" size="0.071 0.005" pos="0 0 0.137" material="dark"/>
      <geom class="collision" type="cylinder" size="0.07 0.07" pos="0 0 0.07"/>

      <!-- frame 1: a0 = 0, d1 = 0.333, alpha0 = 0 -->
      <body name="link1" pos="0 0 0.333">
        <inertial mass="4.970684" pos="0.003875 0.002081 0" fullinertia="0.70337 0.70661 0.009117 -0.000139 0.006772 0.019169"/>
        <joint name="joint1" class="size_large" range="-2.8973 2.8973"/>
        <geom class="visual" fromto="0 0 -0.19 0 0 -0.06" size="0.06"/>
        <geom class="visual" type="cylinder" fromto="0 -0.065 0 0 0.065 0" size="0.06"/>
        <geom class="collision" fromto="0 0 -0.19 0 0 -0.06" size="0.06"/>
        <geom class="collision" fromto="0 -0.06 0 0 0.06 0" size="0.06"/>

        <!-- frame 2: a1 = 0, d2 = 0, alpha1 = -pi/2; its axis is +y of link1 -->
        <body name="link2" quat="0.7071067811865476 -0.7071067811865476 0 0">
          <inertial mass="0.646926" pos="-0.003141 -0.02872 0.003495" fullinertia="0.007962 0.02811 0.025995 -0.003925 0.010254 0.000704"/>
          <joint name="joint2" class="size_large" range="-1.7628 1.7628"/>
          <geom class="visual" fromto="0 -0.06 0 0 -0.2 0" size="0.06"/>
          <geom class="collision" fromto="0 -0.06 0 0 -0.2 0" size="0.06"/>

          <!-- frame 3: a2 = 0, d3 = 0.316, alpha2 = pi/2 -->
          <body name="link3" pos="0 -0.316 0" quat="0.7071067811865476 0.7071067811865476 0 0">
            <inertial mass="3.228604" pos="0.027518 0.039252 -0.066502" fullinertia="0.037242 0.036155 0.01083 -0.004761 -0.011396 -0.012805"/>
            <joint name="joint3" class="size_large" range="-2.8973 2.8973"/>
            <geom class="visual" fromto="0 0 -0.12 0 0 -0.04" size="0.06"/>
            <geom class="visual" fromto="0 0 -0.04 0.0825 0 -0.01" size="0.055"/>
            <geom class="visual" type="cylinder" fromto="0.0825 0.06 0 0.0825 -0.06 0" size="0.055" material="dark"/>
            <geom class="collision" fromto="0 0 -0.12 0 0 -0.04" size="0.06"/>
            <geom class="collision" fromto="0 0 -0.04 0.0825 0 -0.01" size="0.055"/>
            <geom class="collision" fromto="0.0825 0.055 0 0.0825 -0.055 0" size="0.055"/>

            <!-- frame 4: a3 = 0.0825, d4 = 0, alpha3 = pi/2; its axis is -y of link3 -->
            <body name="link4" pos="0.0825 0 0" quat="0.7071067811865476 0.7071067811865476 0 0">
              <inertial mass="3.587895" pos="-0.05317 0.104419 0.027454" fullinertia="0.025853 0.019552 0.028323 0.007796 -0.001332 0.008641"/>
              <joint name="joint4" class="size_large" range="-3.0718 -0.0698"/>
              <geom class="visual" fromto="0 0.06 0 -0.0825 0.15 0" size="0.055"/>
              <geom class="collision" fromto="0 0.06 0 -0.0825 0.15 0" size="0.055"/>

              <!-- frame 5: a4 = -0.0825, d5 = 0.384, alpha4 = -pi/2; its axis runs along the forearm -->
              <body name="link5" pos="-0.0825 0.384 0" quat="0.7071067811865476 -0.7071067811865476 0 0">
                <inertial mass="1.225946" pos="-0.011953 0.041065 -0.038437" fullinertia="0.035549 0.029474 0.008627 -0.002117 -0.004037 0.000229"/>
                <joint name="joint5" class="size_small" range="-2.8973 2.8973"/>
                <geom class="visual" fromto="0 0 -0.234 0 0 -0.06" size="0.055"/>
                <geom class="visual" fromto="0 0.04 -0.2 0 0.04 -0.05" size="0.04"/>
                <geom class="collision" fromto="0 0 -0.234 0 0 -0.06" size="0.055"/>
                <geom class="collision" fromto="0 0.04 -0.2 0 0.04 -0.05" size="0.04"/>

                <!-- frame 6: a5 = 0, d6 = 0, alpha5 = pi/2; its axis is -y of link5 -->
                <body name="link6" quat="0.7071067811865476 0.7071067811865476 0 0">
                  <inertial mass="1.666555" pos="0.060149 -0.014117 -0.010517" fullinertia="0.001964 0.004354 0.005433 0.000109 -0.001158 0.000341"/>
                  <joint name="joint6" class="size_small" range="-0.0175 3.7525"/>
                  <geom class="visual" type="cylinder" fromto="0 0 -0.055 0 0 0.025" size="0.05" material="dark"/>
                  <geom class="visual" fromto="0 0 0 0.088 0 0" size="0.045"/>
                  <geom class="collision" fromto="0 0 -0.045 0 0 0.015" size="0.05"/>
                  <geom class="collision" fromto="0 0 0 0.088 0 0" size="0.045"/>

                  <!-- frame 7: a6 = 0.088, d7 = 0, alpha6 = pi/2; its axis is -y of link6 -->
                  <body name="link7" pos="0.088 0 0" quat="0.7071067811865476 0.7071067811865476 0 0">
                    <inertial mass="0.735522" pos="0.010517 -0.004252 0.061597" fullinertia="0.012516 0.010027 0.004815 -0.000428 -0.001196 -0.000741"/>
                    <joint name="joint7" class="size_small" range="-2.8973 2.8973"/>
                    <geom class="visual" type="cylinder" fromto="0 0 -0.03 0 0 0.08" size="0.045"/>
                    <geom class="visual" type="cylinder" fromto="0 0 0.08 0 0 0.107" size="0.031" material="dark"/>
                    <geom class="collision" fromto="0 0 -0.03 0 0 0.08" size="0.045"/>
                    <geom class="collision" type="cylinder" fromto="0 0 0.08 0 0 0.107" size="0.031"/>
                    <!-- the flange: Franka's frame F, 0.107 m along z7 -->
                    <site name="attachment_site" pos="0 0 0.107" size="0.005" rgba="0.9 0.1 0.1 1" group="4"/>
                  </body>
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
    <motor class="size_large" name="joint1" joint="joint1"/>
    <motor class="size_large" name="joint2" joint="joint2"/>
    <motor class="size_large" name="joint3" joint="joint3"/>
    <motor class="size_large" name="joint4" joint="joint4"/>
    <motor class="size_small" name="joint5" joint="joint5"/>
    <motor class="size_small" name="joint6" joint="joint6"/>
    <motor class="size_small" name="joint7" joint="joint7"/>
  </actuator>

  <custom>
    <!-- Rated joint speeds [rad/s] in joint order: 2.175, 2.175, 2.175, 2.175, 2.61, 2.61,
         2.61 rad/s (Franka's documentation, "Robot and interface specifications", limits in the
         joint space).
         MuJoCo does not enforce them; vphri_mj checks every run against them and times a
         task's segments with them. -->
    <numeric name="max_joint_speed" data="2.175 2.175 2.175 2.175 2.61 2.61 2.61"/>
    <!-- Joint acceleration limits [rad/s^2]: 15, 7.5, 10, 12.5, 15, 20, 20 (the same page of
         Franka's documentation). vphri_mj times a task's segments with them. -->
    <numeric name="max_joint_acceleration" data="15 7.5 10 12.5 15 20 20"/>
  </custom>

  <keyframe>
    <!-- home: Franka's usual "ready" pose, flange pointing down in front of the base. -->
    <key name="home" qpos="0 -0.78539816 0 -2.3561945 0 1.5707963 0.78539816"/>
  </keyframe>
</mujoco>
