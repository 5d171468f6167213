"""
The paper's scenario
====================

Section 5 of the paper: the planar 2-DOF robot with three actuated legs
(``redundant_2dof``: n = 6 joints, k = 4 closure rows, m = 2 degrees of freedom, n_a = 3
actuators, r = 1 degree of redundancy) follows theta1_d = 1 + 0.2 sin 5t, theta2_d = 2 +
0.2 sin 8t with a 10 ms sampled controller whose model has every mass and inertia 10 %
too large. ``pcontrol reproduce --out results`` runs it for 10 s; here the same runs last
4 s to keep the documentation's build short, and each figure is drawn by the function
``pcontrol reproduce`` uses (:mod:`pcontrol.apps.plotting`).
"""

# %%
# The runs
# --------
# :func:`pcontrol.apps.paper.run_scenario` runs the adaptive hybrid law with each
# redistribution, then the baselines: the same law with adaptation off, and computed
# torque with the wrong and with the exact model.

import numpy as np

import pcontrol
from pcontrol.apps import paper, plotting

scenario = paper.PaperScenario(duration=4.0, distributions=("min_norm", "exact_bounded"))
results = paper.run_scenario(scenario, jobs=1, progress=False)
robot = pcontrol.load_robot(scenario.robot)
print(robot)
print(paper.format_table([r.metrics() for r in results]))

# %%
# Tracking (the paper's Fig. 3)
# -----------------------------
# Desired and actual theta1 are indistinguishable at this scale (the errors are about a
# milliradian on a 0.2 rad motion), so the error has its own axis below. The adaptive law
# ends below the non-adaptive one and the wrong-model computed torque; the exact-model
# computed torque is not error-free because of the 10 ms hold.

main = results[0]
compared = [main] + [r for r in results if r.controller != "adaptive_hybrid"]
plotting.plot_position(compared, 0, None, title="theta1: desired and actual (Fig. 3)")

# %%
# The two redistributions give the same torques, because no limit is active in this
# scenario (peaks below 1 N m): the figures detect this numerically and draw the curve
# once, saying so in the legend.

plotting.plot_errors(results, None)

# %%
# Closure forces (the paper's Fig. 4)
# -----------------------------------
# The multipliers lambda are the closure forces, one per selected row, named by loop and
# axis. Only the part of lambda along :attr:`pcontrol.State.commandable_forces` (r = 1
# direction here) changes with the actuators' internal torques: that is what a force law
# can set. The rest is the loops' reaction to the motion, which no torque changes. In the
# paper's scenario the force weight is 0: lambda_d = 0 is only logged, not tracked, and
# the commandable part is whatever the minimum-norm torques make it.
#
# The third panel is a force-tracking run: :class:`pcontrol.ForceLaw` with weight 100 and
# a desired force along the commandable direction at home, 0.8 (1 + 0.5 sin 2t) N. The
# commandable part of lambda follows the commandable part of lambda_d; the motion is
# the same (the force law moves only the null-space coordinate gamma).

basis = robot.state(robot.home).commandable_forces[:, 0]


def desired(t):
    """lambda_d(t) (k,) [N]."""
    return 0.8 * basis * (1.0 + 0.5 * np.sin(2.0 * t))


law = pcontrol.ForceLaw(desired=desired, weight=100.0)
wrong = pcontrol.perturb_parameters(robot.model, relative_error=0.1)
controller = pcontrol.AdaptiveHybridController(
    robot, pcontrol.paper_trajectory(), wrong, period=0.01, force_law=law, name="force_tracking"
)
tracking = pcontrol.Simulator(robot, controller).run(scenario.duration)
motion = np.abs(tracking.theta - main.theta).max()
print(f"force command: motion changed by {1e3 * motion:.3f} mrad (10 ms hold)")
plotting.plot_constraint_forces(main, None, robot=robot, tracking=tracking, tracking_desired=law)

# %%
# Parameter estimates and the Lyapunov function
# ---------------------------------------------
# The estimates start 10 % off; those the motion excites move, those it does not (Ixx,
# Iyy: rotations out of the plane) stay where they started, as adaptive control allows.

plotting.plot_parameters(main, None, names=robot.parameter_names)

# %%
# The motion part of the Lyapunov function (29), an energy in J, decreases; the rest of V
# is the force filter's term, which integrates the commandable closure force that this
# scenario leaves free (without a force measurement it vanishes).

plotting.plot_lyapunov([r for r in results if r.controller == "adaptive_hybrid"], None)
