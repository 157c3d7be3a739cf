<mujoco model="wam7_scene_wall_stiff">
  <compiler angle="radian" autolimits="true"/>
  <!-- The wall of scene_wall.xml with MuJoCo's default contact (solref 0.02 1, solimp 0.9 0.95:
       ~1.4e5 N/m at the push pose) and mu = 0.5 (steel on wood or painted metal), the honest
       wall of issue 18; scene_wall.xml's compliant low-friction pad is the softened variant.
       MuJoCo's remedies for its convex contact model, each tried (the closed loop:
       wam_wall_push.yaml run with its scene set to this file;
       the plant alone: benchmarks/sliding_contact.py, a 3 kg slider pressed with 10 N):
       - elliptic cones (below): kept, pyramidal ones chatter more (6.0 against 5.4 N RMS on
         the slider at 0.05 m/s);
       - impratio 10: no better (5.6 N on the slider; 4.68 N RMS closed loop, 373 lost steps);
       - the noslip solver (noslip_iterations 10 or 50): no change (4.60 N, 363 lost steps);
       - a timestep of 0.25 ms, or the Newton solver at tolerance 1e-12: no change on the slider.
       Closed loop on this wall: 4.61 N RMS force error at 10 N and contact open on 364 steps
       over t >= 1.5 s as the scenario judges it (2026-12-22), against the goal of 0.5 N and none. The slider alone, with no controller,
       opens the contact on 22 % of its steps at 0.05 m/s and 80 % at 0.375 m/s (the push's
       peak sliding speed): the artefact is the simulator's. -->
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
          contype="1" conaffinity="1" condim="3" friction="0.5 0.005 0.0001" priority="1"/>
  </worldbody>
</mujoco>
