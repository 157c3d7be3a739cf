<mujoco model="planar_biped">
  <compiler angle="radian" autolimits="true"/>
  <!--
    Planar biped: the Spring Flamingo model of /work/shared/robot-parameters.md section 2.2 (B1,
    IHMC SpringFlamingoRobotDescription), mirrored so that the robot walks toward +x.

    Frames and sign conventions (x forward, y left, z up; all joint axes +y):
      * base: slide base_x (axis x), slide base_z (axis z), hinge base_pitch (axis +y), unactuated.
        They sit on a chain of bodies base_x_link -> base_z_link -> torso so that Pinocchio creates
        three separate joints with the same names and order as MuJoCo (one body with three joints
        becomes a single Pinocchio joint "Composite_base_x"). The two helper bodies carry 1e-8 kg
        (MuJoCo rejects massless moving bodies); identical in both models, negligible otherwise.
        All body origins are at the world origin at q = 0, so qpos = (x, z, pitch) of the hip axis:
        base_z is the hip-axis height, base_pitch > 0 pitches the torso forward (its z axis tilts to +x).
      * positive rotation about +y moves a point below the joint toward -x (backward), hence
          hip   > 0: thigh swings backward (extension),  hip < 0: flexion (thigh forward);
          knee  > 0: flexion (foot moves back, knee ahead of the hip-ankle line, like a human);
                     range 0 (straight, B1's stop) .. 2.6;
          ankle > 0: toe down (plantarflexion), ankle < 0: toe up (dorsiflexion); range +-0.8.
        Foot flat <=> base_pitch + hip + knee + ankle = 0.
        (B1 walks toward -x with the same +y axes; mirroring x flips the hip/knee/ankle signs.)
      * torso origin on the hip axis; legs at y = +0.12 (left_) and -0.12 (right_), only for
        graphics, the model is planar.
      * foot: heel point 0.0575 behind, toe point 0.1725 ahead of the ankle, both 0.04 below it
        (sites <side>_heel, <side>_toe). Contact geometry: a sphere of radius 0.005 centred 0.005
        above each site (in the foot frame), so with the foot flat on the floor the sphere's lowest
        point, i.e. MuJoCo's contact point, is the site itself and the site height is 0.
        Only these four spheres collide (contype=1 conaffinity=0: with scene geoms only, never
        with each other); all other geoms have contype=conaffinity=0.
    Inertias are about each segment COM (B1 values; only Iyy matters in the plane).
    Total mass 14.2248 kg. Torque limits are not published (B1, B2): the motor ctrlranges
    (hip +-50, knee +-60, ankle +-40 N m) are chosen with margin over the static estimates of
    section 2.2 (ankle 24 N m with the COP at the toe, hip 8..23.5 N m for a tilted torso).
    Joint damping/frictionloss are 0 on purpose (not in Pinocchio's model).
    Timestep 0.001 s, implicitfast: standing with a PD controller is stable with the default
    contact solref/solimp (floor friction 1.0 is set in the scene).
  -->
  <option timestep="0.001" integrator="implicitfast"/>

  <default>
    <default class="visual">
      <geom contype="0" conaffinity="0" group="1" rgba="0.7 0.7 0.75 1"/>
    </default>
    <default class="foot_contact">
      <geom type="sphere" size="0.005" contype="1" conaffinity="0" condim="3" group="0"
            friction="1.0 0.005 0.0001" rgba="0.9 0.3 0.1 1"/>
    </default>
  </default>

  <worldbody>
    <body name="base_x_link" pos="0 0 0">
      <inertial pos="0 0 0" mass="1e-8" diaginertia="1e-10 1e-10 1e-10"/>
      <joint name="base_x" type="slide" axis="1 0 0"/>
      <body name="base_z_link" pos="0 0 0">
        <inertial pos="0 0 0" mass="1e-8" diaginertia="1e-10 1e-10 1e-10"/>
        <joint name="base_z" type="slide" axis="0 0 1"/>
        <body name="torso" pos="0 0 0">
          <joint name="base_pitch" type="hinge" axis="0 1 0"/>
          <inertial pos="0 0 0.2" mass="12.0" diaginertia="0.1 0.1 0.1"/>
          <site name="imu" pos="0 0 0" size="0.01" rgba="0 0 1 1"/>
          <geom name="torso_geom" class="visual" type="box" pos="0 0 0.2" size="0.06 0.1 0.1925"/>
          <geom name="pelvis_geom" class="visual" type="capsule" fromto="0 -0.14 0 0 0.14 0" size="0.025"/>

          <!-- left leg (y = +0.12) -->
          <body name="left_thigh" pos="0 0.12 0">
            <joint name="left_hip" type="hinge" axis="0 1 0"/>
            <inertial pos="0 0 -0.3029" mass="0.4598" diaginertia="0.01256 0.01256 0.00013"/>
            <geom name="left_thigh_geom" class="visual" type="capsule" fromto="0 0 0 0 0 -0.42" size="0.02"/>
            <body name="left_shank" pos="0 0 -0.42">
              <joint name="left_knee" type="hinge" axis="0 1 0" range="0 2.6"/>
              <inertial pos="0 0 -0.1818" mass="0.306" diaginertia="0.00952 0.00952 0.0000567"/>
              <geom name="left_shank_geom" class="visual" type="capsule" fromto="0 0 0 0 0 -0.42" size="0.017"/>
              <body name="left_foot" pos="0 0 -0.42">
                <joint name="left_ankle" type="hinge" axis="0 1 0" range="-0.8 0.8"/>
                <inertial pos="0.0458 0 -0.0309" mass="0.3466" diaginertia="0.0000715 0.0015 0.0015"/>
                <geom name="left_foot_geom" class="visual" type="box" pos="0.0575 0 -0.025" size="0.115 0.02 0.015"/>
                <site name="left_heel" pos="-0.0575 0 -0.04" size="0.006" rgba="0 1 0 1"/>
                <site name="left_toe" pos="0.1725 0 -0.04" size="0.006" rgba="0 1 0 1"/>
                <geom name="left_heel_geom" class="foot_contact" pos="-0.0575 0 -0.035"/>
                <geom name="left_toe_geom" class="foot_contact" pos="0.1725 0 -0.035"/>
              </body>
            </body>
          </body>

          <!-- right leg (y = -0.12) -->
          <body name="right_thigh" pos="0 -0.12 0">
            <joint name="right_hip" type="hinge" axis="0 1 0"/>
            <inertial pos="0 0 -0.3029" mass="0.4598" diaginertia="0.01256 0.01256 0.00013"/>
            <geom name="right_thigh_geom" class="visual" type="capsule" fromto="0 0 0 0 0 -0.42" size="0.02"/>
            <body name="right_shank" pos="0 0 -0.42">
              <joint name="right_knee" type="hinge" axis="0 1 0" range="0 2.6"/>
              <inertial pos="0 0 -0.1818" mass="0.306" diaginertia="0.00952 0.00952 0.0000567"/>
              <geom name="right_shank_geom" class="visual" type="capsule" fromto="0 0 0 0 0 -0.42" size="0.017"/>
              <body name="right_foot" pos="0 0 -0.42">
                <joint name="right_ankle" type="hinge" axis="0 1 0" range="-0.8 0.8"/>
                <inertial pos="0.0458 0 -0.0309" mass="0.3466" diaginertia="0.0000715 0.0015 0.0015"/>
                <geom name="right_foot_geom" class="visual" type="box" pos="0.0575 0 -0.025" size="0.115 0.02 0.015"/>
                <site name="right_heel" pos="-0.0575 0 -0.04" size="0.006" rgba="0 1 0 1"/>
                <site name="right_toe" pos="0.1725 0 -0.04" size="0.006" rgba="0 1 0 1"/>
                <geom name="right_heel_geom" class="foot_contact" pos="-0.0575 0 -0.035"/>
                <geom name="right_toe_geom" class="foot_contact" pos="0.1725 0 -0.035"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor name="left_hip" joint="left_hip" gear="1" ctrllimited="true" ctrlrange="-50 50"/>
    <motor name="left_knee" joint="left_knee" gear="1" ctrllimited="true" ctrlrange="-60 60"/>
    <motor name="left_ankle" joint="left_ankle" gear="1" ctrllimited="true" ctrlrange="-40 40"/>
    <motor name="right_hip" joint="right_hip" gear="1" ctrllimited="true" ctrlrange="-50 50"/>
    <motor name="right_knee" joint="right_knee" gear="1" ctrllimited="true" ctrlrange="-60 60"/>
    <motor name="right_ankle" joint="right_ankle" gear="1" ctrllimited="true" ctrlrange="-40 40"/>
  </actuator>

  <sensor>
    <jointactuatorfrc name="tau_left_hip" joint="left_hip"/>
    <jointactuatorfrc name="tau_left_knee" joint="left_knee"/>
    <jointactuatorfrc name="tau_left_ankle" joint="left_ankle"/>
    <jointactuatorfrc name="tau_right_hip" joint="right_hip"/>
    <jointactuatorfrc name="tau_right_knee" joint="right_knee"/>
    <jointactuatorfrc name="tau_right_ankle" joint="right_ankle"/>
    <!-- torso IMU at the torso origin (hip axis) -->
    <framequat name="imu_quat" objtype="site" objname="imu"/>
    <gyro name="imu_gyro" site="imu"/>
    <accelerometer name="imu_acc" site="imu"/>
    <!-- "state estimator": world position and linear velocity of the torso origin -->
    <framepos name="base_pos" objtype="site" objname="imu"/>
    <framelinvel name="base_linvel" objtype="site" objname="imu"/>
  </sensor>

  <keyframe>
    <!-- qpos = base_x base_z base_pitch | left hip knee ankle | right hip knee ankle.
         stand: ankles at x = 0, knees 0.35 rad, torso upright, feet flat, CoM x = 0.0575 (middle of
         the heel-toe support, 0.0575 ahead of the ankles); base_z from forward kinematics so that
         all four contact sites are at z = 0 (|z| < 1e-15). -->
    <key name="stand" qpos="0.0558292573171553 0.865284064501411 0
                            -0.107454377181649 0.35 -0.242545622818352
                            -0.107454377181649 0.35 -0.242545622818352"/>
    <!-- stagger: left ankle at x = +0.10, right ankle at x = -0.10, torso upright, feet flat, CoM x
         = 0.0575 (middle of the support polygon from the right heel at -0.1575 to the left toe at
         0.2725); rear (right) knee 0.35 rad, front (left) knee 0.5004 rad; contact sites at z = 0. -->
    <key name="stagger" qpos="0.0546520224225792 0.852584423338991 0
                              -0.30593025208339 0.500361966115481 -0.194431714032091
                              0.0130719130259388 0.35 -0.36307191302594"/>
  </keyframe>
</mujoco>
