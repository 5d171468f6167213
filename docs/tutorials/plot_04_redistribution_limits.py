"""
Redistribution with limits
==========================

With redundant actuators (n_a > m) a reduced force u has many torque solutions: the
redistribution picks one (:class:`pcontrol.DistributionProblem`). Without active limits
every method gives the minimum-norm torques; with limits they differ. Here the paper's
robot runs the paper's trajectory with its limits lowered to 60 % of the minimum-norm
run's peak torque, so that bounds are active and some steps cannot realise u at all.
"""

# %%
import numpy as np

import pcontrol
from pcontrol.apps import plotting

free_robot = pcontrol.load_robot("redundant_2dof")
wrong = pcontrol.perturb_parameters(free_robot.model, relative_error=0.1)


def run(robot, distribution, duration=3.0):
    """The adaptive hybrid law with one redistribution method."""
    controller = pcontrol.AdaptiveHybridController(
        robot, pcontrol.paper_trajectory(), wrong, period=0.01, distribution=distribution
    )
    return pcontrol.Simulator(robot, controller).run(duration)


peak = np.abs(run(free_robot, "min_norm").tau_a).max()
limit = 0.6 * peak
robot = pcontrol.load_robot("redundant_2dof", torque_limits=limit)
print(f"minimum-norm peak {peak:.3f} N m: limits set to +-{limit:.3f} N m")

# %%
# Three methods
# -------------
# ``min_norm`` is the paper's closed form (37)-(38): outside the limits it is clipped and
# flagged ``saturated``. ``exact_bounded`` (r = 1) clamps gamma into its feasible interval,
# which is the exact solution of the bounded problem; ``qp`` solves the same problem with a
# QP solver (OSQP through qpsolvers). When no torque within the limits realises u, the
# limit-aware methods return the torques that minimise the acceleration error (status
# ``infeasible``). No method ever returns torques outside the limits, nor NaN.

runs = [run(robot, d) for d in ("min_norm", "exact_bounded", "qp")]
for res in runs:
    status = np.asarray(res.status).astype(str)
    kinds = {str(s): int(np.sum(status == s)) for s in sorted(set(status))}
    rms = 1e3 * np.sqrt(np.mean(res.error**2))
    excess = max(0.0, float(np.max(np.abs(res.tau_a)) - limit))
    print(
        f"{res.distribution:>14}: RMS error {rms:.2f} mrad, statuses {kinds}, "
        f"worst excess over the limits {excess:.1e} N m"
    )

# %%
# ``exact_bounded`` and ``qp`` give the same torques (the figure draws them once); the
# clipped minimum-norm torques track worse.

plotting.plot_torques(runs, None)

# %%
plotting.plot_errors(runs, None)
