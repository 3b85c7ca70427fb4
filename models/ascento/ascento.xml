<!--
  Ascento-class wheeled biped: the project's robot twin (MuJoCo MJCF).

  This file is the single source of truth for the robot's joint names, joint order (= actuator
  order), joint limits, default pose (keyframe "home"), PD gains (actuator kp/kv), torque limits
  (actuator forcerange) and motor speed limits (custom numeric "motor_speed_limit_rad_s").
  ascento_core.robot parses it without importing MuJoCo; test/core/test_robot_model.py checks that
  parse against MuJoCo's compiled model. Every figure is explained in docs/robot_model.md.

  Frames: x forward, y left, z up. The base origin lies on the hip axis. A positive hip or knee
  angle swings the link below it backward; a positive wheel speed rolls the robot forward.
-->
<mujoco model="ascento">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" integrator="implicitfast" cone="pyramidal" iterations="20" ls_iterations="10"/>

  <default>
    <geom contype="1" conaffinity="0" condim="3" friction="0.8 0.005 0.0001" solref="0.01 1"/>
    <default class="leg_joint">
      <joint type="hinge" axis="0 1 0" damping="0.1" armature="0.012" frictionloss="0.05"/>
    </default>
    <default class="wheel_joint">
      <joint type="hinge" axis="0 1 0" damping="0.02" armature="0.004" frictionloss="0.01"/>
    </default>
    <default class="terrain">
      <geom contype="0" conaffinity="1" condim="3" friction="0.8 0.005 0.0001" rgba="0.55 0.55 0.5 1"/>
    </default>
  </default>

  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.32 0.34 0.36" rgb2="0.42 0.44 0.46" width="512" height="512"/>
    <material name="grid" texture="grid" texrepeat="8 8" reflectance="0.05"/>
  </asset>

  <worldbody>
    <light name="sun" pos="0 0 6" dir="0 0.2 -1" directional="true"/>
    <body name="base" pos="0 0 0.463">
      <freejoint name="root"/>
      <camera name="track" pos="-1.6 -1.6 0.7" xyaxes="0.707 -0.707 0 0.2 0.2 0.96" mode="trackcom"/>
      <geom name="base_box" type="box" size="0.10 0.13 0.07" pos="0 0 0.03" mass="10.0" rgba="0.85 0.45 0.1 1"/>
      <site name="imu" pos="0 0 0.02" size="0.01"/>
      <body name="left_thigh" pos="0 0.16 0">
        <joint name="left_hip" class="leg_joint" range="-1.6 0.8"/>
        <geom name="left_thigh" type="capsule" fromto="0 0 0 0 0 -0.22" size="0.025" mass="0.8" rgba="0.2 0.2 0.22 1"/>
        <body name="left_shank" pos="0 0 -0.22">
          <joint name="left_knee" class="leg_joint" range="0.0 2.7"/>
          <geom name="left_shank" type="capsule" fromto="0 0 0 0 0 -0.22" size="0.02" mass="0.5" rgba="0.25 0.25 0.27 1"/>
          <body name="left_wheel" pos="0 0.04 -0.22">
            <joint name="left_wheel" class="wheel_joint"/>
            <geom name="left_wheel" type="cylinder" size="0.1 0.02" zaxis="0 1 0" mass="1.2" rgba="0.1 0.1 0.1 1"/>
            <site name="left_wheel_center" size="0.01"/>
          </body>
        </body>
      </body>
      <body name="right_thigh" pos="0 -0.16 0">
        <joint name="right_hip" class="leg_joint" range="-1.6 0.8"/>
        <geom name="right_thigh" type="capsule" fromto="0 0 0 0 0 -0.22" size="0.025" mass="0.8" rgba="0.2 0.2 0.22 1"/>
        <body name="right_shank" pos="0 0 -0.22">
          <joint name="right_knee" class="leg_joint" range="0.0 2.7"/>
          <geom name="right_shank" type="capsule" fromto="0 0 0 0 0 -0.22" size="0.02" mass="0.5" rgba="0.25 0.25 0.27 1"/>
          <body name="right_wheel" pos="0 -0.04 -0.22">
            <joint name="right_wheel" class="wheel_joint"/>
            <geom name="right_wheel" type="cylinder" size="0.1 0.02" zaxis="0 1 0" mass="1.2" rgba="0.1 0.1 0.1 1"/>
            <site name="right_wheel_center" size="0.01"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <!-- Actuator order is the joint order of every interface: observation, action, commands. -->
  <actuator>
    <position name="left_hip" joint="left_hip" kp="40" kv="1.0" forcerange="-40 40" ctrlrange="-1.6 0.8"/>
    <position name="left_knee" joint="left_knee" kp="40" kv="1.0" forcerange="-40 40" ctrlrange="0.0 2.7"/>
    <position name="right_hip" joint="right_hip" kp="40" kv="1.0" forcerange="-40 40" ctrlrange="-1.6 0.8"/>
    <position name="right_knee" joint="right_knee" kp="40" kv="1.0" forcerange="-40 40" ctrlrange="0.0 2.7"/>
    <velocity name="left_wheel" joint="left_wheel" kv="1.0" forcerange="-10 10" ctrlrange="-30 30"/>
    <velocity name="right_wheel" joint="right_wheel" kv="1.0" forcerange="-10 10" ctrlrange="-30 30"/>
  </actuator>

  <sensor>
    <gyro name="imu_gyro" site="imu"/>
    <accelerometer name="imu_accel" site="imu"/>
    <framequat name="imu_quat" objtype="site" objname="imu"/>
  </sensor>

  <custom>
    <!-- In actuator order. No-load speed of each motor class; the motor emulation caps speed. -->
    <numeric name="motor_speed_limit_rad_s" data="20 20 20 20 30 30"/>
    <!-- Velocity gain the motors fall back to when commands stop (damping, not limp). -->
    <numeric name="damping_kd" data="2.0 2.0 2.0 2.0 0.5 0.5"/>
    <!-- Base height range the height command may ask for, m (base origin above ground). -->
    <numeric name="height_command_range_m" data="0.30 0.50"/>
  </custom>

  <keyframe>
    <!-- Default pose: wheels under the hips, base origin 0.463 m above flat ground. -->
    <key name="home" qpos="0 0 0.463 1 0 0 0  -0.6 1.2 0  -0.6 1.2 0" ctrl="-0.6 1.2 -0.6 1.2 0 0"/>
  </keyframe>
</mujoco>
