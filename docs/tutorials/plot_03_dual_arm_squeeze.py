"""
The dual-arm squeeze
====================

Two UR5 arms (example-robot-data's URDF, included twice by ``urdf/dual_arm.urdf``) hold
one 2 kg box through a 6D weld closure: n = 12 joints, k = 6 closure rows, m = 6 degrees
of freedom, n_a = 12 actuators, so r = 6: every component of the wrench the arms exert on
the box against each other can be commanded. The box's pose is tracked while a squeeze
of 20 + 10 sin 2t N along the grasp axis is commanded (:class:`pcontrol.ForceLaw`). This
is the repository's ``examples/dual_arm_squeeze.py``, shorter.
"""

# %%
import runpy
from pathlib import Path

import numpy as np

import pcontrol
from pcontrol.apps import plotting

EXAMPLES = Path(pcontrol.__file__).resolve().parents[1] / "examples"
example = runpy.run_path(str(EXAMPLES / "dual_arm_squeeze.py"), run_name="tutorial")
squeeze, run = example["squeeze"], example["run"]

robot = pcontrol.load_robot("dual_arm")
print(robot)
print("commandable directions at home:", robot.state(robot.home).commandable_forces.shape[1])

# %%
# Two runs on the same motion reference, with and without the force command
# -------------------------------------------------------------------------
# The force law only moves the null-space coordinate gamma, so the motion is the same up
# to the 10 ms hold's leak (J_a turns during the hold).

duration = 1.5
law = pcontrol.ForceLaw(desired=squeeze, weight=100.0, gain=20.0)
free = run(robot, pcontrol.ForceLaw(), duration)
squeezed = run(robot, law, duration)
apart = np.abs(squeezed.theta - free.theta).max()
print(f"motion with and without the squeeze: {1e3 * apart:.3f} mrad apart")
for name, res in (("minimum norm", free), ("squeeze", squeezed)):
    fx = res.multipliers[:, 0]
    print(f"{name:>12}: fx on arm 2's flange {fx.min():.1f} .. {fx.max():.1f} N")

# %%
# The closure wrench
# ------------------
# All six closure rows are commandable here (r = k = 6), so the uncommandable part is
# zero and the commandable part is the whole wrench, tracked against the desired one.

plotting.plot_constraint_forces(free, None, robot=robot, tracking=squeezed, tracking_desired=law)

# %%
plotting.plot_errors([free, squeezed], None)
