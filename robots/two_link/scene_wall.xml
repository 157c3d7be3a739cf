<mujoco model="two_link_scene_wall">
  <compiler angle="radian" autolimits="true"/>
  <!-- Two-link arm (horizontal plane z = 0) and a wall whose face, normal -x (towards the arm), is at
       x = l1 cos(0.3) + l2 cos(1.5) + 0.01 = 0.5230368453966544: at keyframe `wall` (q = 0.3, 1.2)
       the tip sphere (radius 0.01) just touches it. The wall has priority 1 (its friction wins).
       The floor at z = -0.1 is visual only (contype = conaffinity = 0). -->
  <include file="two_link.xml"/>

  <visual>
    <headlight ambient="0.3 0.3 0.3" diffuse="0.6 0.6 0.6"/>
  </visual>
  <worldbody>
    <light name="top" pos="0 0 3" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" pos="0 0 -0.1" size="2 2 0.05" rgba="0.25 0.3 0.35 1"
          contype="0" conaffinity="0"/>
    <geom name="wall" type="box" pos="0.5730368453966544 0.5 0" size="0.05 0.6 0.1"
          rgba="0.7 0.7 0.6 0.6" contype="1" conaffinity="1" condim="3"
          friction="0.5 0.005 0.0001" priority="1"/>
  </worldbody>
</mujoco>
