"""Bring your own robot: a URDF plus its loop specification, from scratch.

A five-bar linkage of our own dimensions is written below as a URDF *open tree* (two RR
legs hanging from the base) with a ``pcontrol:closed_chain`` element that says how the
tree closes (the two distal tips pinned together), which joints are driven, and which
assembly mode the home pose is in. The script saves it to a temporary file, loads it,
prints what pcontrol made of it, assembles a pose and tracks a trajectory with the
adaptive hybrid controller under a 10 % model error.

    python examples/own_robot_urdf.py
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

import pcontrol

# Pivots A1 = (0, 0) and A2 = (0.15, 0) m; proximal links 0.18 m (0.2 kg), distal links
# 0.22 m (0.15 kg), uniform rods (Izz = m l^2 / 12 about the centre); a 0.1 kg tool at the
# tip of leg 1. A revolute joint of nq = 1 needs type="revolute" (URDF "continuous"
# joints have nq = 2 in Pinocchio).
URDF = """\
<?xml version="1.0"?>
<robot name="my_five_bar" xmlns:pcontrol="https://pcontrol.readthedocs.io/closed-chain/1">
  <link name="base"/>
  <joint name="theta1" type="revolute">
    <parent link="base"/> <child link="proximal1"/>
    <origin xyz="0 0 0"/> <axis xyz="0 0 1"/>
    <limit lower="-6.3" upper="6.3" effort="0.8" velocity="20"/>
  </joint>
  <link name="proximal1">
    <inertial>
      <origin xyz="0.09 0 0"/> <mass value="0.2"/>
      <inertia ixx="2.5e-6" ixy="0" ixz="0" iyy="5.4e-4" iyz="0" izz="5.4e-4"/>
    </inertial>
  </link>
  <joint name="phi1" type="revolute">
    <parent link="proximal1"/> <child link="distal1"/>
    <origin xyz="0.18 0 0"/> <axis xyz="0 0 1"/>
    <limit lower="-6.3" upper="6.3" effort="0" velocity="20"/>
  </joint>
  <link name="distal1">
    <inertial>
      <origin xyz="0.11 0 0"/> <mass value="0.15"/>
      <inertia ixx="1.9e-6" ixy="0" ixz="0" iyy="6.05e-4" iyz="0" izz="6.05e-4"/>
    </inertial>
  </link>
  <joint name="tool_joint" type="fixed">
    <parent link="distal1"/> <child link="tool"/> <origin xyz="0.22 0 0"/>
  </joint>
  <link name="tool">
    <inertial>
      <origin xyz="0 0 0"/> <mass value="0.1"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>

  <joint name="theta2" type="revolute">
    <parent link="base"/> <child link="proximal2"/>
    <origin xyz="0.15 0 0"/> <axis xyz="0 0 1"/>
    <limit lower="-6.3" upper="6.3" effort="0.8" velocity="20"/>
  </joint>
  <link name="proximal2">
    <inertial>
      <origin xyz="0.09 0 0"/> <mass value="0.2"/>
      <inertia ixx="2.5e-6" ixy="0" ixz="0" iyy="5.4e-4" iyz="0" izz="5.4e-4"/>
    </inertial>
  </link>
  <joint name="phi2" type="revolute">
    <parent link="proximal2"/> <child link="distal2"/>
    <origin xyz="0.18 0 0"/> <axis xyz="0 0 1"/>
    <limit lower="-6.3" upper="6.3" effort="0" velocity="20"/>
  </joint>
  <link name="distal2">
    <inertial>
      <origin xyz="0.11 0 0"/> <mass value="0.15"/>
      <inertia ixx="1.9e-6" ixy="0" ixz="0" iyy="6.05e-4" iyz="0" izz="6.05e-4"/>
    </inertial>
  </link>
  <joint name="tip2_joint" type="fixed">
    <parent link="distal2"/> <child link="tip2"/> <origin xyz="0.22 0 0"/>
  </joint>
  <link name="tip2"/>

  <pcontrol:closed_chain>
    <!-- the tip of leg 2 is pinned to the tool: a revolute joint about z, rows x and y -->
    <pcontrol:loop name="pin" type="point" frame1="tool" frame2="tip2" rows="x y"/>
    <pcontrol:actuator joint="theta1" effort="0.8" armature="0.001"/>
    <pcontrol:actuator joint="theta2" effort="0.8" armature="0.001"/>
    <pcontrol:independent joints="theta1 theta2"/>
    <!-- a rough guess is enough: it picks the assembly mode (elbows out, the tool near
         (0.075, 0.28) m) and the passive joints are solved for at load time -->
    <pcontrol:home>
      <pcontrol:joint name="theta1" position="2.17"/>
      <pcontrol:joint name="phi1" position="-1.5"/>
      <pcontrol:joint name="theta2" position="0.97"/>
      <pcontrol:joint name="phi2" position="1.5"/>
    </pcontrol:home>
    <pcontrol:reference amplitude="0.15 0.15" frequency="4 6"/>
  </pcontrol:closed_chain>
</robot>
"""


def main() -> None:
    """Load the robot from the text above, describe it, assemble a pose, track."""
    with tempfile.TemporaryDirectory() as directory:
        path = Path(directory) / "my_five_bar.urdf"
        path.write_text(URDF)
        robot = pcontrol.load_robot(path)

    print(robot)
    print("joints           ", " ".join(robot.joint_names))
    print("actuated         ", " ".join(robot.actuated_joints), "limits", robot.torque_upper)
    print("independent      ", " ".join(robot.independent_joints))
    print("closure rows     ", robot.closure_rows)
    print("home [rad]       ", np.round(robot.home, 6))
    home = robot.state(robot.home)
    cond = home.conditioning
    print(f"home residual     {np.abs(home.residual).max():.1e} m")
    print(f"cond(A_d), cond(J_a) at home: {cond.parametrisation:.2f}, {cond.actuation:.2f}")
    tool = robot.frame_placement(robot.home, "tool").translation
    print(f"tool at home      ({tool[0]:.4f}, {tool[1]:.4f}) m")

    # assemble another pose: the passive joints follow from theta1, theta2
    theta = robot.home[robot.qidx_i] + [0.1, -0.1]
    state = robot.reduced_state(theta, [0.5, 0.0])
    tool = robot.frame_placement(state.q, "tool").translation
    print(f"\ntheta = {np.round(theta, 4)} rad: q = {np.round(state.q, 4)}")
    print(
        f"  tool at ({tool[0]:.4f}, {tool[1]:.4f}) m, loop residual "
        f"{np.abs(state.residual).max():.1e} m, passive velocities {np.round(state.v[[1, 3]], 4)}"
    )

    # track the robot's reference with every mass and inertia 10 % off in the controller
    wrong = pcontrol.perturb_parameters(robot.model, relative_error=0.1)
    ctrl = pcontrol.AdaptiveHybridController(robot, robot.reference_trajectory(), wrong)
    result = pcontrol.Simulator(robot, ctrl).run(4.0)
    metrics = result.metrics()
    error = np.linalg.norm(result.error, axis=1) * 1e3  # [mrad]
    first, last = error[result.t < 1.0], error[result.t > 3.0]
    print("\nadaptive hybrid control, 4 s, 10 % model error:")
    print(
        f"  RMS |error|      first second {np.sqrt(np.mean(first**2)):.3f} mrad, "
        f"last second {np.sqrt(np.mean(last**2)):.3f} mrad"
    )
    print(f"  peak torques     {np.round(metrics['peak_abs_torque_Nm'], 3)} N m (limits 0.8)")
    print(f"  loop residual    {metrics['closure_residual_max']:.1e} m")


if __name__ == "__main__":
    main()
