<mujoco model="wam7_scene_wall">
  <compiler angle="radian" autolimits="true"/>
  <!-- WAM on a floor, facing a vertical wall. World z = 0 is the floor; the shoulder (frame 0) is
       at (0, 0, 0.346). The wall's face (normal -x, towards the robot) is at x = 0.70 m from the J1
       (shoulder) axis, spanning y in [-0.5, 0.5] and z from the floor to 1.5 m.
       Scene geoms have priority 1, so their friction/solref/solimp define the contact.

       The wall's face is a compliant, low-friction pad (think of a PTFE-faced foam panel), a
       physical choice made for the sliding push (scenarios/wam_wall_push.yaml):
       - friction 0.1 (PTFE on steel/plastic, 0.05-0.15) instead of 0.5;
       - solimp 0.3 0.3 (constant impedance, i.e. a linear spring) with solref 0.02 1 (time constant
         20 ms, critically damped). MuJoCo scales a soft contact by the effective mass at the
         contact, so the stiffness in N/m depends on the arm's configuration: at the push pose
         (tool sphere on the face, 10 N) the penetration is 2.85 mm, i.e. ~3.5e3 N/m, a soft foam
         pad (the default solimp 0.9 0.95 gave 0.07 mm, ~1.4e5 N/m). While sliding at 10 N it
         falls to ~1.4 mm (the lift below) and the contact stays closed;
       - elliptic friction cones (option below; the WAM file's timestep and integrator are kept).
       Why: MuJoCo's convex contact model pushes sliding surfaces apart. Our reading (consistent
       with sweeps on a bare slider: the lift grows with mu, with a stiffer solref and with a higher
       impedance): sliding at v_t, the friction constraint asks for ~2 m_eff v_t / timeconst (its
       velocity damping), far more than mu f_n; projecting that onto the friction cone raises the
       normal force by roughly mu times the excess, so at constant push the penetration shrinks
       and the contact opens. With the
       default contact, mu = 0.5 and the 0.2 m slide (0.375 m/s peak), the 10 N contact chattered
       (4.8 N RMS error, open on 397 steps); a 3 kg slider on a 10 N push in a bare MuJoCo model does
       the same. Pyramidal cones are worse than elliptic ones here, and a larger margin only shifts
       the surface (the force starts at the margin), so it does not help. -->
  <include file="wam.xml"/>
  <option cone="elliptic"/>

  <visual>
    <headlight ambient="0.3 0.3 0.3" diffuse="0.6 0.6 0.6"/>
  </visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.2 0.3 0.4" rgb2="0.1 0.2 0.3" width="512" height="512"/>
    <material name="grid" texture="grid" texrepeat="8 8" reflectance="0.1"/>
  </asset>
  <worldbody>
    <light name="top" pos="0 0 3" dir="0 0 -1" directional="true"/>
    <light name="side" pos="1.5 -1.5 2" dir="-1 1 -1"/>
    <geom name="floor" type="plane" size="3 3 0.05" material="grid"
          contype="1" conaffinity="1" condim="3" friction="0.5 0.005 0.0001" priority="1"/>
    <geom name="wall" type="box" pos="0.75 0 0.75" size="0.05 0.5 0.75" rgba="0.7 0.7 0.6 0.6"
          contype="1" conaffinity="1" condim="3" friction="0.1 0.005 0.0001" priority="1"
          solref="0.02 1" solimp="0.3 0.3 0.001 0.5 2"/>
  </worldbody>
</mujoco>
