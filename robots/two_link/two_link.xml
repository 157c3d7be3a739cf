<mujoco model="two_link">
  <compiler angle="radian" autolimits="true"/>
  <!--
    Planar 2-link arm of the seeds (example 1 of /work/shared/seeds/000_*.txt: a 2-link arm pushing
    a wall in x). The arm moves in the HORIZONTAL x-y plane: both hinges (j1, j2) are about +z,
    so gravity (0 0 -9.81) does not act on the joints (g(q) = 0), as in the seeds' example.
    theta1 = j1 is measured from +x toward +y; theta2 = j2 is link 2 relative to link 1.
    l1 = l2 = 0.5 m; m1 = m2 = 1 kg, uniform slender rods: COM at the link midpoint (lc = 0.25),
    Izz = m l^2 / 12 = 1/48 about the COM (Iyy = Izz; the axial Ixx = 1e-4 only keeps the inertia
    positive definite, it does not enter the planar dynamics).
    Closed form: M11 = m1 lc^2 + I1 + m2 (l1^2 + lc^2 + 2 l1 lc cos q2) + I2,
                 M12 = m2 (lc^2 + l1 lc cos q2) + I2,  M22 = m2 lc^2 + I2.
    Site ee and a sphere of radius 0.01 (the only colliding geom: contype=1 conaffinity=0, i.e. it
    touches scene geoms only) at the tip of link 2. Joint damping/friction 0 (not in Pinocchio).
  -->
  <option timestep="0.001" integrator="implicitfast"/>

  <default>
    <default class="visual">
      <geom type="capsule" contype="0" conaffinity="0" group="1" rgba="0.7 0.7 0.75 1"/>
    </default>
  </default>

  <worldbody>
    <body name="link1" pos="0 0 0">
      <joint name="j1" type="hinge" axis="0 0 1"/>
      <inertial pos="0.25 0 0" mass="1" diaginertia="0.0001 0.020833333333333332 0.020833333333333332"/>
      <geom name="link1_geom" class="visual" fromto="0 0 0 0.5 0 0" size="0.02"/>
      <body name="link2" pos="0.5 0 0">
        <joint name="j2" type="hinge" axis="0 0 1"/>
        <inertial pos="0.25 0 0" mass="1" diaginertia="0.0001 0.020833333333333332 0.020833333333333332"/>
        <geom name="link2_geom" class="visual" fromto="0 0 0 0.43 0 0" size="0.012"/>
        <site name="ee" pos="0.5 0 0" size="0.005" rgba="1 0 0 1"/>
        <geom name="tip_geom" type="sphere" pos="0.5 0 0" size="0.01" contype="1" conaffinity="0"
              condim="3" friction="0.5 0.005 0.0001" group="0" rgba="0.9 0.4 0.1 1"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor name="m1" joint="j1" gear="1" ctrllimited="true" ctrlrange="-50 50"/>
    <motor name="m2" joint="j2" gear="1" ctrllimited="true" ctrlrange="-50 50"/>
  </actuator>

  <sensor>
    <jointactuatorfrc name="tau_j1" joint="j1"/>
    <jointactuatorfrc name="tau_j2" joint="j2"/>
  </sensor>

  <keyframe>
    <!-- tip at (0.51304, 0.64651, 0); in scene_wall.xml the tip sphere just touches the wall -->
    <key name="wall" qpos="0.3 1.2"/>
  </keyframe>
</mujoco>
