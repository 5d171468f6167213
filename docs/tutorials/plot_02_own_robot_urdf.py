"""
Your own robot from a URDF
==========================

A closed chain is a URDF *open tree* plus a ``pcontrol:closed_chain`` element that says
how the tree closes, which joints are driven and which assembly mode the home pose is in
(the format is documented in :mod:`pcontrol.model.urdf`). This tutorial uses the five-bar
linkage written from scratch in the repository's ``examples/own_robot_urdf.py``.
"""

# %%
# The description
# ---------------
# The URDF text is the example's; only its loop specification is shown here.

import runpy
import tempfile
from pathlib import Path

import numpy as np

import pcontrol
from pcontrol.apps import plotting

EXAMPLES = Path(pcontrol.__file__).resolve().parents[1] / "examples"
URDF = runpy.run_path(str(EXAMPLES / "own_robot_urdf.py"), run_name="tutorial")["URDF"]
start = URDF.index("<pcontrol:closed_chain")
print(URDF[start : URDF.index("</pcontrol:closed_chain>") + 24])

# %%
# Loading it
# ----------
# :func:`pcontrol.load_robot` takes a bundled name or a path; it resolves the closures
# on the model, selects the closure rows that are independent (a planar loop has no z
# row), picks the independent coordinates and assembles the home pose.

with tempfile.TemporaryDirectory() as directory:
    path = Path(directory) / "my_five_bar.urdf"
    path.write_text(URDF)
    robot = pcontrol.load_robot(path)

print(robot)
print("actuated   ", robot.actuated_joints, "limits", robot.torque_upper, "N m")
print("independent", robot.independent_joints)
print(
    "closures   ",
    [(c.name, rows) for c, rows in zip(robot.closures, robot.closure_rows, strict=True)],
)
home = robot.state(robot.home)
print(f"cond(A_d) = {home.conditioning.parametrisation:.2f}, ", end="")
print(f"cond(J_a) = {home.conditioning.actuation:.2f} at home")

# %%
# Assembling a pose
# -----------------
# Given the independent coordinates, the passive joints follow from the loop equations
# (Newton's method, warm-started at the home pose, which keeps the assembly mode).

theta = robot.home[robot.qidx_i] + np.array([0.1, -0.1])
state = robot.reduced_state(theta, [0.5, 0.0])
print("q =", np.round(state.q, 4), f"loop residual {np.abs(state.residual).max():.1e} m")

# %%
# Control
# -------
# The adaptive hybrid controller tracks the robot's demonstration trajectory with every
# mass and inertia 10 % off in its model.

wrong = pcontrol.perturb_parameters(robot.model, relative_error=0.1)
controller = pcontrol.AdaptiveHybridController(robot, robot.reference_trajectory(), wrong)
result = pcontrol.Simulator(robot, controller).run(3.0)
print({k: np.round(v, 5) for k, v in result.metrics().items() if k.startswith("rms")})
plotting.save_mechanism_snapshots(robot, result, None)

# %%
plotting.plot_position([result], 0, None)
