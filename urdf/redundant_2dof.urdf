<?xml version="1.0"?>
<!--
  redundant_2dof: the planar 2-DOF parallel manipulator with three actuated legs of
  "Hybrid Position/Force Adaptive Control of Redundantly Actuated Parallel Manipulators"
  (section 3, Fig. 2), described as an OPEN TREE. The loops (the three leg tips meet at the
  end effector) and the actuation are in the pcontrol:closed_chain element at the end
  (format: pcontrol/model/urdf.py); URDF parsers ignore it.

  The paper publishes no dimensions; these are pcontrol's (issue 2):
  base pivots A1 = (0, 0), A2 = (0.45, 0), A3 = (0.225, -0.390) m (an equilateral triangle),
  proximal and distal links 0.25 m, uniform rods of radius 5 mm (centre of mass at
  mid-length, Izz = Iyy = m l^2 / 12, Ixx = m r^2 / 2), proximal 0.30 kg, distal 0.20 kg,
  a 0.30 kg end-effector point mass at the tip of leg 1, 0.002 kg m^2 rotor inertia on
  each actuated joint. Planar in the xy plane; gravity along -z (normal to the plane) by
  default, variant "vertical" puts it in the plane (-y).
-->
<robot name="redundant_2dof" xmlns:pcontrol="https://pcontrol.readthedocs.io/closed-chain/1">
  <link name="base"/>

  <!-- leg 1: pivot A1 = (0.0, 0.0) m -->
  <joint name="theta1" type="revolute">
    <parent link="base"/>
    <child link="proximal1"/>
    <origin xyz="0.0 0.0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="1.0" velocity="20.0"/>
  </joint>
  <link name="proximal1">
    <inertial>
      <origin xyz="0.125 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="3.75e-06" ixy="0" ixz="0" iyy="0.0015625" iyz="0" izz="0.0015625"/>
    </inertial>
    <visual>
      <origin xyz="0.125 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.005" length="0.25"/></geometry>
    </visual>
  </link>
  <joint name="phi1" type="revolute">
    <parent link="proximal1"/>
    <child link="distal1"/>
    <origin xyz="0.25 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="0.0" velocity="20.0"/>
  </joint>
  <link name="distal1">
    <inertial>
      <origin xyz="0.125 0 0" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="2.5e-06" ixy="0" ixz="0" iyy="0.0010416666666666667" iyz="0" izz="0.0010416666666666667"/>
    </inertial>
    <visual>
      <origin xyz="0.125 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.005" length="0.25"/></geometry>
    </visual>
  </link>
  <joint name="tip1_joint" type="fixed">
    <parent link="distal1"/>
    <child link="tip1"/>
    <origin xyz="0.25 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tip1"/>
  <!-- leg 2: pivot A2 = (0.45, 0.0) m -->
  <joint name="theta2" type="revolute">
    <parent link="base"/>
    <child link="proximal2"/>
    <origin xyz="0.45 0.0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="1.0" velocity="20.0"/>
  </joint>
  <link name="proximal2">
    <inertial>
      <origin xyz="0.125 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="3.75e-06" ixy="0" ixz="0" iyy="0.0015625" iyz="0" izz="0.0015625"/>
    </inertial>
    <visual>
      <origin xyz="0.125 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.005" length="0.25"/></geometry>
    </visual>
  </link>
  <joint name="phi2" type="revolute">
    <parent link="proximal2"/>
    <child link="distal2"/>
    <origin xyz="0.25 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="0.0" velocity="20.0"/>
  </joint>
  <link name="distal2">
    <inertial>
      <origin xyz="0.125 0 0" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="2.5e-06" ixy="0" ixz="0" iyy="0.0010416666666666667" iyz="0" izz="0.0010416666666666667"/>
    </inertial>
    <visual>
      <origin xyz="0.125 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.005" length="0.25"/></geometry>
    </visual>
  </link>
  <joint name="tip2_joint" type="fixed">
    <parent link="distal2"/>
    <child link="tip2"/>
    <origin xyz="0.25 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tip2"/>
  <!-- leg 3: pivot A3 = (0.225, -0.39) m -->
  <joint name="theta3" type="revolute">
    <parent link="base"/>
    <child link="proximal3"/>
    <origin xyz="0.225 -0.39 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="1.0" velocity="20.0"/>
  </joint>
  <link name="proximal3">
    <inertial>
      <origin xyz="0.125 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="3.75e-06" ixy="0" ixz="0" iyy="0.0015625" iyz="0" izz="0.0015625"/>
    </inertial>
    <visual>
      <origin xyz="0.125 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.005" length="0.25"/></geometry>
    </visual>
  </link>
  <joint name="phi3" type="revolute">
    <parent link="proximal3"/>
    <child link="distal3"/>
    <origin xyz="0.25 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="0.0" velocity="20.0"/>
  </joint>
  <link name="distal3">
    <inertial>
      <origin xyz="0.125 0 0" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="2.5e-06" ixy="0" ixz="0" iyy="0.0010416666666666667" iyz="0" izz="0.0010416666666666667"/>
    </inertial>
    <visual>
      <origin xyz="0.125 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.005" length="0.25"/></geometry>
    </visual>
  </link>
  <joint name="tip3_joint" type="fixed">
    <parent link="distal3"/>
    <child link="tip3"/>
    <origin xyz="0.25 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tip3"/>

  <!-- end-effector point mass carried at the tip of leg 1 -->
  <joint name="end_effector_joint" type="fixed">
    <parent link="distal1"/>
    <child link="end_effector"/>
    <origin xyz="0.25 0 0" rpy="0 0 0"/>
  </joint>
  <link name="end_effector">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>

  <!-- pcontrol closed-chain description: loops, actuation, coordinates, home pose -->
  <pcontrol:closed_chain>
    <!-- the tips of legs 2 and 3 are pinned to the tip of leg 1 (revolute joints about z
         at the end effector): planar point closures, rows x and y (z is identically 0) -->
    <pcontrol:loop name="loop12" type="point" frame1="tip1" frame2="tip2" rows="x y"/>
    <pcontrol:loop name="loop13" type="point" frame1="tip1" frame2="tip3" rows="x y"/>
    <pcontrol:actuator joint="theta1" effort="1.0" armature="0.002"/>
    <pcontrol:actuator joint="theta2" effort="1.0" armature="0.002"/>
    <pcontrol:actuator joint="theta3" effort="1.0" armature="0.002"/>
    <pcontrol:independent joints="theta1 theta2"/>
    <pcontrol:gravity xyz="0 0 -9.81"/>
    <!-- assembly mode: the end effector below the line of the elbows of legs 1 and 2
         (about (0.259, -0.007) m at theta1 = 1, theta2 = 2 rad) -->
    <pcontrol:home>
      <pcontrol:joint name="theta1" position="1.0"/>
      <pcontrol:joint name="phi1" position="-2.0537"/>
      <pcontrol:joint name="theta2" position="2.0"/>
      <pcontrol:joint name="phi2" position="2.3557"/>
      <!-- leg 3's elbow on the side that keeps cond(A_d) within 3.8 .. 6.3 along the
           paper's trajectory (the other side gives 4.6 .. 7.1) -->
      <pcontrol:joint name="theta3" position="0.7897"/>
      <pcontrol:joint name="phi3" position="1.3868"/>
    </pcontrol:home>
    <pcontrol:variant name="vertical" gravity="0 -9.81 0" effort="5.0"/>
    <!-- the paper's section 5 trajectory: theta1 = 1 + 0.2 sin 5t, theta2 = 2 + 0.2 sin 8t -->
    <pcontrol:reference amplitude="0.2 0.2" frequency="5 8"/>
  </pcontrol:closed_chain>
</robot>
