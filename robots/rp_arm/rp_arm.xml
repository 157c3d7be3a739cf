<mujoco model="rp_arm">
  <compiler angle="radian" autolimits="true"/>
  <!--
    Revolute-prismatic (RP) arm of the seeds (/work/shared/seeds/000_*.txt, worked example after
    Khatib's CS223A notes), in the VERTICAL x-z plane with gravity (0 0 -9.81):
      theta1: hinge about -y through the origin, so theta1 is measured from +x toward +z (up);
      d2:     slide along link 1's x axis (the link direction); d2 = distance from the joint-1 axis
              to link 2's COM (the slide's zero puts link 2's COM on the joint-1 axis); range 0.1..1.0.
    Parameters (also in params.yaml), seed names in brackets:
      m1 = 2.0 kg [m1], l1 = 0.25 m [l1: joint-1 axis to link-1 COM], I1 = 0.04 kg m^2 [I_zz1: link-1
      inertia about its COM, about the rotation axis], m2 = 1.0 kg [m2], I2 = 0.02 kg m^2 [I_zz2],
      g = 9.81.  (The seed's z axis = rotation axis = -y here, so Izz of the seed is Iyy here.)
    Closed forms (seed): M = [[m1 l1^2 + I1 + m2 d2^2 + I2, 0], [0, m2]],
      V = [2 m2 d2 dtheta1 dd2, -m2 d2 dtheta1^2],  G = [(m1 l1 + m2 d2) g cos theta1, m2 g sin theta1].
    Joint damping/friction 0 (not in Pinocchio). Geoms are visual only (no collisions).
  -->
  <option timestep="0.001" integrator="implicitfast"/>

  <default>
    <default class="visual">
      <geom type="capsule" contype="0" conaffinity="0" group="1"/>
    </default>
  </default>

  <worldbody>
    <body name="link1" pos="0 0 0">
      <joint name="theta1" type="hinge" axis="0 -1 0"/>
      <inertial pos="0.25 0 0" mass="2.0" diaginertia="0.002 0.04 0.04"/>
      <geom name="hub_geom" class="visual" type="cylinder" fromto="0 -0.04 0 0 0.04 0" size="0.05" rgba="0.5 0.5 0.55 1"/>
      <geom name="link1_geom" class="visual" fromto="0 0 0 0.5 0 0" size="0.03" rgba="0.7 0.7 0.75 0.5"/>
      <body name="link2" pos="0 0 0">
        <joint name="d2" type="slide" axis="1 0 0" range="0.1 1.0"/>
        <inertial pos="0 0 0" mass="1.0" diaginertia="0.001 0.02 0.02"/>
        <geom name="link2_geom" class="visual" fromto="-0.24 0 0 0.24 0 0" size="0.018" rgba="0.9 0.5 0.2 1"/>
        <site name="com2" pos="0 0 0" size="0.01" rgba="0 1 0 1"/>
        <site name="ee" pos="0.24 0 0" size="0.01" rgba="1 0 0 1"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor name="theta1" joint="theta1" gear="1" ctrllimited="true" ctrlrange="-50 50"/>
    <motor name="d2" joint="d2" gear="1" ctrllimited="true" ctrlrange="-50 50"/>
  </actuator>

  <sensor>
    <jointactuatorfrc name="tau_theta1" joint="theta1"/>
    <jointactuatorfrc name="tau_d2" joint="d2"/>
  </sensor>

  <keyframe>
    <key name="home" qpos="0.5 0.5"/>
  </keyframe>
</mujoco>
