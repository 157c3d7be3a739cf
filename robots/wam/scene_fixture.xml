<mujoco model="wam7_scene_fixture">
  <compiler angle="radian" autolimits="true"/>
  <!-- WAM with its tool rigidly attached to a fixture (wam_wrench): a static body `fixture` at the
       pose wam_tool has at keyframe `ready` (computed with mj_forward: position
       (0.5658188313111917, 0, 0.5002665080665015), quaternion (0.02079482780309258, 0,
       0.9997837641893575, 0), i.e. tool z pointing down), and a weld equality holding wam_tool at
       the identity pose relative to it. The fixture has no colliding geom (the tool sphere would
       otherwise touch it); the floor stays. Start the arm at `ready`: the weld is then satisfied
       and its constraint force is the wrench the robot applies to the fixture (reaction).
       solref 0.005: a stiff weld (the tool moves < 1 mm under 10 N). -->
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
    <geom name="floor" type="plane" size="3 3 0.05" material="grid"
          contype="1" conaffinity="1" condim="3" friction="0.5 0.005 0.0001" priority="1"/>
    <body name="fixture" pos="0.5658188313111917 0 0.5002665080665015"
          quat="0.02079482780309258 0 0.9997837641893575 0">
      <geom name="fixture_block" type="box" pos="0 0 0.09" size="0.03 0.03 0.02"
            contype="0" conaffinity="0" rgba="0.5 0.5 0.2 0.8"/>
    </body>
  </worldbody>
  <equality>
    <weld name="tool_weld" body1="wam_tool" body2="fixture" relpose="0 0 0 1 0 0 0"
          solref="0.005 1"/>
  </equality>
</mujoco>
