<mujoco model="wam7">
  <compiler angle="radian" autolimits="true"/>
  <!--
    Barrett WAM 7-DOF arm (no hand), fixed base. Parameters: /work/shared/robot-parameters.md.

    Body tree (section 1.7): body k sits in body k-1 at pos (a(k-1), 0, d(k-1)) with orientation
    Rx(alpha(k-1)) of the standard DH table (1.3); joint k is a hinge about body-local +z through the
    body origin, so body k's frame is DH frame k-1 rotated by q_k.  Frame 0 (shoulder, J1/J2 axes
    intersection) is the origin of body wam_link1, 0.346 m above the floor (world z = 0 is the floor).

    Inertial data set: libbarrett (S5, config/wam7w.conf, "inertial specifications Sept 2008"),
    re-expressed in the body frames (table 1.7, recomputed from 1.5/1.6 at full precision), products
    of inertia used as tensor entries as libbarrett does. d7 = 0.0609 (S5), consistent with that set.
    Joint ranges: Barrett manual D1001 Table 6 (S2, section 1.8).
    Armature: joint-space reflected rotor/drive inertia (section 1.11, derived); the small J5/J6
    off-diagonal rotor coupling (~5.6e-5 kg m^2) is not representable and is omitted.
    Torque limits: peak torques (S10 column of 1.10) as motor ctrlrange, gear 1.
    Damping / frictionloss are 0 on purpose (Pinocchio does not carry them).
    Contacts: only the tool sphere (wam_tool_sphere, contype=1 conaffinity=0) collides, and only with
    scene geoms (contype=conaffinity=1); all link geoms have contype=conaffinity=0.
    Note: keyframe `home` (libbarrett zerocal) has q2 = -2.0 exactly on its lower limit and
    q4 = 3.13, i.e. 0.03 rad beyond the S2 upper limit 3.1 (the arm rests against its stops there).
  -->
  <option timestep="0.001" integrator="implicitfast"/>

  <default>
    <default class="wam_link">
      <geom type="capsule" contype="0" conaffinity="0" group="1" rgba="0.75 0.75 0.78 1"/>
    </default>
  </default>

  <worldbody>
    <!-- base link: fixed to the world; its inertia has no dynamic effect (AC-02 mass, COM/inertia placeholders) -->
    <body name="wam_base" pos="0 0 0">
      <inertial pos="0 0 0.15" mass="9.97059584" diaginertia="0.1 0.1 0.1"/>
      <geom name="wam_base_geom" class="wam_link" type="cylinder" pos="0 0 0.13" size="0.08 0.13"/>
      <!-- J1: base yaw; body frame = DH frame 0 (shoulder) at 0.346 m -->
      <body name="wam_link1" pos="0 0 0.346">
        <inertial pos="-0.00443 -0.00066 -0.12189" mass="10.7677"
                  fullinertia="0.13488033 0.0904633 0.11328369 -0.00012485 0.00213041 -0.00068555"/>
        <joint name="wam_j1" type="hinge" axis="0 0 1" range="-2.6 2.6" armature="0.2052"/>
        <geom name="wam_link1_geom" class="wam_link" fromto="0 0 -0.14 0 0 -0.02" size="0.07"/>
        <!-- J2: shoulder pitch -->
        <body name="wam_link2" pos="0 0 0" quat="0.7071067811865476 -0.7071067811865476 0 0">
          <inertial pos="-0.00237 -0.01542 0.03106" mass="3.8749"
                    fullinertia="0.02140958 0.01558906 0.01377875 -2.461e-05 0.00027172 0.0018192"/>
          <joint name="wam_j2" type="hinge" axis="0 0 1" range="-2.0 2.0" armature="0.1888"/>
          <geom name="wam_link2_geom" class="wam_link" fromto="0 0 -0.08 0 0 0.08" size="0.06"/>
          <!-- J3: upper-arm twist -->
          <body name="wam_link3" pos="0 0 0" quat="0.7071067811865476 0.7071067811865476 0 0">
            <inertial pos="0.00674 3e-05 0.34249" mass="1.8023"
                      fullinertia="0.05911077 0.05927043 0.0032455 7.38e-06 0.00249612 1.767e-05"/>
            <joint name="wam_j3" type="hinge" axis="0 0 1" range="-2.8 2.8" armature="0.0669"/>
            <geom name="wam_link3_geom" class="wam_link" fromto="0 0 0.10 0 0 0.50" size="0.045"/>
            <!-- J4: elbow -->
            <body name="wam_link4" pos="0.045 0 0.55" quat="0.7071067811865476 -0.7071067811865476 0 0">
              <inertial pos="-0.03946592 -0.11927695 6.822e-05" mass="2.17266212"
                        fullinertia="0.01067491 0.00282036 0.01058659 0.00135557 4.503e-05 0.00011002"/>
              <!-- J4 upper limit: pi (S8) rather than S2's 3.1, because the published home pose
                   (libbarrett zerocal, q4 = 3.13) lies beyond 3.1. -->
              <joint name="wam_j4" type="hinge" axis="0 0 1" range="-0.9 3.14159" armature="0.0346"/>
              <geom name="wam_elbow_geom" class="wam_link" fromto="0 0 -0.05 0 0 0.05" size="0.045"/>
              <geom name="wam_link4_geom" class="wam_link" fromto="-0.045 -0.06 0 -0.045 -0.25 0" size="0.04"/>
              <!-- J5: wrist yaw -->
              <body name="wam_link5" pos="-0.045 0 0" quat="0.7071067811865476 0.7071067811865476 0 0">
                <inertial pos="5.483e-05 0.00148493 0.27113714" mass="0.35655692"
                          fullinertia="0.00037112 0.00038209 0.00019434 -3e-08 8e-08 1.613e-05"/>
                <joint name="wam_j5" type="hinge" axis="0 0 1" range="-4.76 1.24" armature="0.00323"/>
                <geom name="wam_link5_geom" class="wam_link" type="sphere" pos="0 0 0.3" size="0.045"/>
                <!-- J6: wrist pitch; body origin at the wrist centre -->
                <body name="wam_link6" pos="0 0 0.3" quat="0.7071067811865476 -0.7071067811865476 0 0">
                  <inertial pos="-5.923e-05 -0.02419052 -0.01686123" mass="0.40915886"
                            fullinertia="0.00054889 0.00045133 0.00023846 1e-07 1.9e-07 4.43e-05"/>
                  <joint name="wam_j6" type="hinge" axis="0 0 1" range="-1.6 1.6" armature="0.00323"/>
                  <geom name="wam_link6_geom" class="wam_link" fromto="0 0 -0.04 0 0 0.04" size="0.035"/>
                  <!-- J7: wrist twist; body origin at the wrist centre, z7 = tool axis -->
                  <body name="wam_link7" pos="0 0 0" quat="0.7071067811865476 0.7071067811865476 0 0">
                    <inertial pos="0.00014836 7.252e-05 0.05754815" mass="0.0754827"
                              fullinertia="3.911e-05 3.877e-05 7.614e-05 1.9e-07 0 0"/>
                    <joint name="wam_j7" type="hinge" axis="0 0 1" range="-3.0 3.0" armature="0.000317"/>
                    <geom name="wam_link7_geom" class="wam_link" type="cylinder" pos="0 0 0.045" size="0.04 0.0159"/>
                    <!-- tool flange = origin of DH frame 7 (d7 = 0.0609 along z7) -->
                    <site name="ee" pos="0 0 0.0609" size="0.01" rgba="1 0 0 1"/>
                    <!-- tool: welded child of link 7 so that the F/T sensor on it measures the
                         wrench transmitted from the tool to link 7 -->
                    <body name="wam_tool" pos="0 0 0.0609">
                      <!-- 0.05 kg point-like mass at the sphere centre (solid-sphere inertia) -->
                      <inertial pos="0 0 0.05" mass="0.05" diaginertia="8e-06 8e-06 8e-06"/>
                      <site name="ft_site" pos="0 0 0" size="0.012" rgba="0 0 1 1"/>
                      <geom name="wam_tool_stick" class="wam_link" type="cylinder" pos="0 0 0.015" size="0.008 0.015" rgba="0.3 0.3 0.3 1"/>
                      <geom name="wam_tool_sphere" type="sphere" pos="0 0 0.05" size="0.02"
                            contype="1" conaffinity="0" condim="3" friction="0.5 0.005 0.0001"
                            group="0" rgba="0.9 0.4 0.1 1"/>
                      <site name="tool_tip" pos="0 0 0.05" size="0.005" rgba="0 1 0 1"/>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <custom>
    <!-- Joint velocity limits [rad/s], one per actuator: Barrett publishes none; these are the
         OpenRAVE wam7 maxvel values (S9, robot-parameters.md 1.9), read by wbc's joint_limits. -->
    <numeric name="wbc_velocity_limits" data="1.5708 1.0472 2.0944 2.0944 4.1888 4.1888 1.0472"/>
  </custom>

  <actuator>
    <!-- peak torques, S10 (Puck firmware limits), section 1.10 -->
    <motor name="wam_j1" joint="wam_j1" gear="1" ctrllimited="true" ctrlrange="-82.1 82.1"/>
    <motor name="wam_j2" joint="wam_j2" gear="1" ctrllimited="true" ctrlrange="-109.5 109.5"/>
    <motor name="wam_j3" joint="wam_j3" gear="1" ctrllimited="true" ctrlrange="-65.2 65.2"/>
    <motor name="wam_j4" joint="wam_j4" gear="1" ctrllimited="true" ctrlrange="-31.2 31.2"/>
    <motor name="wam_j5" joint="wam_j5" gear="1" ctrllimited="true" ctrlrange="-12.4 12.4"/>
    <motor name="wam_j6" joint="wam_j6" gear="1" ctrllimited="true" ctrlrange="-12.4 12.4"/>
    <motor name="wam_j7" joint="wam_j7" gear="1" ctrllimited="true" ctrlrange="-2.2 2.2"/>
  </actuator>

  <sensor>
    <jointactuatorfrc name="tau_wam_j1" joint="wam_j1"/>
    <jointactuatorfrc name="tau_wam_j2" joint="wam_j2"/>
    <jointactuatorfrc name="tau_wam_j3" joint="wam_j3"/>
    <jointactuatorfrc name="tau_wam_j4" joint="wam_j4"/>
    <jointactuatorfrc name="tau_wam_j5" joint="wam_j5"/>
    <jointactuatorfrc name="tau_wam_j6" joint="wam_j6"/>
    <jointactuatorfrc name="tau_wam_j7" joint="wam_j7"/>
    <!-- wrist F/T at the flange (ft_site on the welded wam_tool body), in the ft_site frame (= frame 7
         axes). It reports the wrench link 7 exerts ON the tool, torque about the flange. Checked
         statically: with an external force F on the tool it reads -F plus the tool weight term
         (+0.4905 N along world +z), i.e. the force the tool applies to the environment + 0.05 kg*g. -->
    <force name="ft_force" site="ft_site"/>
    <torque name="ft_torque" site="ft_site"/>
  </sensor>

  <keyframe>
    <key name="home" qpos="0 -2.0 0 3.13 0 0 0"/>
    <key name="ready" qpos="0 0.6 0 1.9 0 0.6 0"/>
  </keyframe>
</mujoco>
