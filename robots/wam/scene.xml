<mujoco model="wam7_scene">
  <compiler angle="radian" autolimits="true"/>
  <!-- WAM on a floor. World z = 0 is the floor; the shoulder (frame 0) is at (0, 0, 0.346).
       Scene geoms have priority 1, so their friction/solref/solimp define the contact. -->
  <include file="wam.xml"/>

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
  </worldbody>
</mujoco>
