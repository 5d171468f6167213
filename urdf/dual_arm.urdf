<?xml version="1.0"?>
<!--
  dual_arm: a cooperative closed chain. Two UR5 arms (example-robot-data's
  ur_description/urdf/ur5_robot.urdf, included twice by the pcontrol:include elements
  below, link and joint names prefixed arm1_ and arm2_) stand on one base 0.8 m apart,
  facing each other, and rigidly hold one box. Arm 1 carries the box (a fixed joint to its
  tool flange tool0); arm 2's flange is welded to the box's far face (a 6D weld closure).

  This file is a URDF only after composition (its object joint hangs off arm1_tool0, an
  included link): pcontrol.robots.composed_urdf("dual_arm") returns the complete URDF.

  Dimensions: bases at (-0.4, 0, 0) m (arm 1, facing +x) and (0.4, 0, 0) m (arm 2, turned
  by pi about z, facing -x); the box 0.20 m along the grasp axis (the tools' z), 0.15 m x
  0.15 m across, 2.0 kg, uniform (inertia about its centre m (b^2 + c^2) / 12), its centre
  0.10 m in front of arm 1's flange. At home the box's centre is at (0, 0, 0.4) m, the grasp
  axis along world x, and the whole chain is symmetric under a half turn about the world z
  axis, so both arms have the same joint angles.

  n = 12 joints, k = 6 weld rows, m = 6 DOF, n_a = 12 actuators, r = 6: the internal force
  is the wrench the two arms exert on the box against each other (the squeeze).
-->
<robot name="dual_arm" xmlns:pcontrol="https://pcontrol.readthedocs.io/closed-chain/1">
  <link name="world"/>

  <!-- the box, carried by arm 1's flange: the grasp axis is the flange's z -->
  <joint name="object_joint" type="fixed">
    <parent link="arm1_tool0"/>
    <child link="object"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
  </joint>
  <link name="object">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="2.0"/>
      <!-- 0.15 (x) x 0.15 (y) x 0.20 (z) m: Ixx = Iyy = 2 (0.15^2 + 0.2^2) / 12,
           Izz = 2 (0.15^2 + 0.15^2) / 12 -->
      <inertia ixx="0.010416666666666666" ixy="0" ixz="0" iyy="0.010416666666666666" iyz="0"
               izz="0.0075"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.15 0.15 0.2"/></geometry>
    </visual>
  </link>
  <!-- where arm 2 holds the box: its far face, z pointing back into the box (a half turn
       about the flange's y axis), so that it coincides with arm2_tool0 when grasped -->
  <joint name="object_grasp2_joint" type="fixed">
    <parent link="object"/>
    <child link="object_grasp2"/>
    <origin xyz="0 0 0.1" rpy="0 3.141592653589793 0"/>
  </joint>
  <link name="object_grasp2"/>

  <pcontrol:closed_chain>
    <pcontrol:include package="example-robot-data" file="ur_description/urdf/ur5_robot.urdf"
                      prefix="arm1_" parent="world" xyz="-0.4 0 0" rpy="0 0 0"/>
    <pcontrol:include package="example-robot-data" file="ur_description/urdf/ur5_robot.urdf"
                      prefix="arm2_" parent="world" xyz="0.4 0 0" rpy="0 0 3.141592653589793"/>
    <!-- arm 2's flange welded to the box: multipliers = the wrench the box applies to arm
         2's flange (world axes, at the flange), the opposite acting on arm 1 -->
    <pcontrol:loop name="grasp" type="weld" frame1="object_grasp2" frame2="arm2_tool0"/>
    <!-- every joint actuated; limits from the UR5 URDF (150 N m shoulder and elbow,
         28 N m wrists) -->
    <pcontrol:actuator joint="arm1_shoulder_pan_joint"/>
    <pcontrol:actuator joint="arm1_shoulder_lift_joint"/>
    <pcontrol:actuator joint="arm1_elbow_joint"/>
    <pcontrol:actuator joint="arm1_wrist_1_joint"/>
    <pcontrol:actuator joint="arm1_wrist_2_joint"/>
    <pcontrol:actuator joint="arm1_wrist_3_joint"/>
    <pcontrol:actuator joint="arm2_shoulder_pan_joint"/>
    <pcontrol:actuator joint="arm2_shoulder_lift_joint"/>
    <pcontrol:actuator joint="arm2_elbow_joint"/>
    <pcontrol:actuator joint="arm2_wrist_1_joint"/>
    <pcontrol:actuator joint="arm2_wrist_2_joint"/>
    <pcontrol:actuator joint="arm2_wrist_3_joint"/>
    <pcontrol:independent joints="arm1_shoulder_pan_joint arm1_shoulder_lift_joint
      arm1_elbow_joint arm1_wrist_1_joint arm1_wrist_2_joint arm1_wrist_3_joint"/>
    <pcontrol:gravity xyz="0 0 -9.81"/>
    <!-- arm 1's flange at (-0.1, 0, 0.4) m, its z along world x and its x along world y
         (inverse kinematics, rounded to 1e-4 rad): elbow up, wrist away from its
         singularities (wrist_2 = pi/2 - 0.5252, the pan angle that compensates the
         shoulder's lateral offset). Arm 2's angles are only a guess, the same by symmetry;
         the loader's Newton assembles it (cond(A_d) = 14.7, cond(J_a) = 5.5 at home). -->
    <pcontrol:home>
      <pcontrol:joint name="arm1_shoulder_pan_joint" position="-0.5252"/>
      <pcontrol:joint name="arm1_shoulder_lift_joint" position="-2.0677"/>
      <pcontrol:joint name="arm1_elbow_joint" position="1.9863"/>
      <pcontrol:joint name="arm1_wrist_1_joint" position="0.0814"/>
      <pcontrol:joint name="arm1_wrist_2_joint" position="1.0456"/>
      <pcontrol:joint name="arm1_wrist_3_joint" position="0.0"/>
      <pcontrol:joint name="arm2_shoulder_pan_joint" position="-0.5252"/>
      <pcontrol:joint name="arm2_shoulder_lift_joint" position="-2.0677"/>
      <pcontrol:joint name="arm2_elbow_joint" position="1.9863"/>
      <pcontrol:joint name="arm2_wrist_1_joint" position="0.0814"/>
      <pcontrol:joint name="arm2_wrist_2_joint" position="1.0456"/>
      <pcontrol:joint name="arm2_wrist_3_joint" position="0.0"/>
    </pcontrol:home>
    <!-- the box's pose: sinusoids about its home pose, 3 cm along the world axes and 0.1 rad
         of its rotation vector (arm 1's joints then move by up to 0.21 rad, arm 2 follows
         through the weld) -->
    <pcontrol:reference frame="object" amplitude="0.03 0.03 0.03 0.1 0.1 0.1" frequency="1.0 1.5 2.0 2.5 3.0 3.5"/>
  </pcontrol:closed_chain>
</robot>
