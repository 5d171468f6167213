"""Load a closed-chain robot from MJCF and check it against its URDF twin.

``urdf/five_bar.xml`` describes the bundled five-bar in MuJoCo's format: its bodies are
written at the assembled home pose with joint ``ref`` values equal to the home angles, so
that MuJoCo's ``<equality><connect>`` semantics hold; ``<actuator><motor>`` names the
driven joints and ``<keyframe><key name="home">`` the home pose. Pinocchio parses it with
its loops; pcontrol turns the connects into loop closures. The script compares the MJCF
robot with the URDF one and runs a few control steps on it.

    python examples/load_mjcf.py
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

import pcontrol

PATH = pcontrol.bundled_robots()["five_bar"]["mjcf"]


def main() -> None:
    """Parse, compare with the URDF, then a few closed-loop control steps."""
    # what Pinocchio's own parser returns: the open tree and one point constraint per connect
    model, constraints, _ = pin.buildModelAndConstraintsFromMJCF(str(PATH))
    print(f"{PATH.name}: Pinocchio model with nq = {model.nq}, joints {list(model.names)[1:]}")
    qpos0 = model.referenceConfigurations["qpos0"]  # the joints' ref values: the home pose
    print(f"  {len(constraints)} connect constraint(s), qpos0 = {np.round(qpos0, 6)}")

    mjcf = pcontrol.load_robot("five_bar", format="mjcf")
    urdf = pcontrol.load_robot("five_bar")
    print(f"\n{mjcf} from MJCF, {urdf} from URDF")
    print(f"  parameters    max |difference| {np.abs(mjcf.parameters - urdf.parameters).max():.1e}")
    print(f"  home pose     max |difference| {np.abs(mjcf.home - urdf.home).max():.1e} rad")
    theta, theta_dot = mjcf.home[mjcf.qidx_i] + [0.15, -0.1], np.array([0.4, -0.3])
    sm, su = mjcf.reduced_state(theta, theta_dot), urdf.reduced_state(theta, theta_dot)
    for name in ("A", "J", "J_dot", "M_bar", "C_bar", "N_bar"):
        diff = np.abs(getattr(sm, name) - getattr(su, name)).max()
        print(f"  {name:12s}  max |difference| {diff:.1e}")
    tau_a = np.array([0.2, -0.1])
    fm, fu = pcontrol.forward_dynamics(sm, tau_a), pcontrol.forward_dynamics(su, tau_a)
    print(f"  forward dynamics theta_ddot {fm.theta_ddot} vs {fu.theta_ddot}")

    # a few 10 ms control steps on the MJCF robot: the controller reads (q, v) and the
    # closure force, the plant is the reduced dynamics integrated at 1 ms
    traj = mjcf.reference_trajectory()
    wrong = pcontrol.perturb_parameters(mjcf.model, relative_error=0.1)
    ctrl = pcontrol.AdaptiveHybridController(mjcf, traj, wrong)
    ref = traj(0.0)
    state = mjcf.reduced_state(ref.position, ref.velocity)
    force = None
    print("\n   t [s]   theta - theta_d [mrad]   tau_a [N m]")
    for step in range(10):
        t = 0.01 * step
        out = ctrl.step(t, state.q, state.v, force)
        err = (state.theta - traj(t).position) * 1e3
        tau = out.tau_a
        print(f"  {t:5.2f}   {err[0]:+8.4f} {err[1]:+8.4f}        {tau[0]:+.4f} {tau[1]:+.4f}")
        for _ in range(10):  # semi-implicit Euler at 1 ms under the held torques
            fd = pcontrol.forward_dynamics(state, out.tau_a)
            theta_dot = state.theta_dot + 1e-3 * fd.theta_ddot
            state = mjcf.reduced_state(state.theta + 1e-3 * theta_dot, theta_dot, guess=state.q)
        force = fd.multipliers
    print(f"  loop residual at the end {np.abs(state.residual).max():.1e} m")


if __name__ == "__main__":
    main()
