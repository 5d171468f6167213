<!--
  redundant_2dof in MJCF: the same robot as urdf/redundant_2dof.urdf (see that file for
  the dimensions and masses), for MuJoCo and for Pinocchio's MJCF parser.

  MuJoCo places a connect's second anchor where the first one is at the reference pose
  qpos0, so the bodies below are written at the ASSEMBLED home pose, each joint's "ref"
  being its home angle: joint positions then mean exactly what they mean in the URDF.
  The loops pin the tips of legs 2 and 3 to the tip of leg 1 (point closures; pcontrol
  drops their identically zero z rows).
-->
<mujoco model="redundant_2dof">
  <compiler angle="radian" autolimits="true"/>
  <option gravity="0 0 -9.81" timestep="0.001"/>
  <worldbody>
    <body name="base">
      <body name="proximal1" pos="0.0 0.0 0" euler="0 0 1.0">
        <joint name="theta1" type="hinge" axis="0 0 1" ref="1.0" armature="0.002"/>
        <inertial pos="0.125 0 0" mass="0.3" diaginertia="3.75e-06 0.0015625 0.0015625"/>
        <geom type="capsule" fromto="0 0 0 0.25 0 0" size="0.005" mass="0"/>
        <body name="distal1" pos="0.25 0 0" euler="0 0 -2.0536587034086597">
          <joint name="phi1" type="hinge" axis="0 0 1" ref="-2.0536587034086597"/>
          <!-- the rod (0.2 kg) and the 0.3 kg end-effector point mass at its tip -->
          <inertial pos="0.2 0 0" mass="0.5" diaginertia="2.5e-06 0.0029166666666666668 0.0029166666666666668"/>
          <geom type="capsule" fromto="0 0 0 0.25 0 0" size="0.005" mass="0"/>
          <site name="tip1" pos="0.25 0 0"/>
          <site name="end_effector" pos="0.25 0 0"/>
        </body>
      </body>
      <body name="proximal2" pos="0.45 0.0 0" euler="0 0 2.0">
        <joint name="theta2" type="hinge" axis="0 0 1" ref="2.0" armature="0.002"/>
        <inertial pos="0.125 0 0" mass="0.3" diaginertia="3.75e-06 0.0015625 0.0015625"/>
        <geom type="capsule" fromto="0 0 0 0.25 0 0" size="0.005" mass="0"/>
        <body name="distal2" pos="0.25 0 0" euler="0 0 2.355717883614311">
          <joint name="phi2" type="hinge" axis="0 0 1" ref="2.355717883614311"/>
          <inertial pos="0.125 0 0" mass="0.2" diaginertia="2.5e-06 0.0010416666666666667 0.0010416666666666667"/>
          <geom type="capsule" fromto="0 0 0 0.25 0 0" size="0.005" mass="0"/>
          <site name="tip2" pos="0.25 0 0"/>
        </body>
      </body>
      <body name="proximal3" pos="0.225 -0.39 0" euler="0 0 0.7897034237045601">
        <joint name="theta3" type="hinge" axis="0 0 1" ref="0.7897034237045601" armature="0.002"/>
        <inertial pos="0.125 0 0" mass="0.3" diaginertia="3.75e-06 0.0015625 0.0015625"/>
        <geom type="capsule" fromto="0 0 0 0.25 0 0" size="0.005" mass="0"/>
        <body name="distal3" pos="0.25 0 0" euler="0 0 1.3868195228977587">
          <joint name="phi3" type="hinge" axis="0 0 1" ref="1.3868195228977587"/>
          <inertial pos="0.125 0 0" mass="0.2" diaginertia="2.5e-06 0.0010416666666666667 0.0010416666666666667"/>
          <geom type="capsule" fromto="0 0 0 0.25 0 0" size="0.005" mass="0"/>
          <site name="tip3" pos="0.25 0 0"/>
        </body>
      </body>
    </body>
  </worldbody>
  <equality>
    <connect name="loop12" body1="distal1" body2="distal2" anchor="0.25 0 0"/>
    <connect name="loop13" body1="distal1" body2="distal3" anchor="0.25 0 0"/>
  </equality>
  <actuator>
    <motor name="motor1" joint="theta1" gear="1" ctrlrange="-1 1"/>
    <motor name="motor2" joint="theta2" gear="1" ctrlrange="-1 1"/>
    <motor name="motor3" joint="theta3" gear="1" ctrlrange="-1 1"/>
  </actuator>
  <keyframe>
    <key name="home" qpos="1.0 -2.0536587034086597 2.0 2.355717883614311 0.7897034237045601 1.3868195228977587"/>
  </keyframe>
  <custom>
    <text name="pcontrol:independent" data="theta1 theta2"/>
    <!-- the paper's section 5 trajectory about the home pose -->
    <numeric name="pcontrol:reference_amplitude" data="0.2 0.2"/>
    <numeric name="pcontrol:reference_frequency" data="5 8"/>
  </custom>
</mujoco>
