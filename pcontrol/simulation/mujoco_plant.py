r"""A MuJoCo plant: any robot simulated by MuJoCo, read back in pcontrol's conventions.

:class:`MujocoPlant` writes the robot as MJCF (:mod:`pcontrol.model.mjcf_export`), holds
MuJoCo's ``MjModel`` and ``MjData``, and speaks pcontrol's language:

* :meth:`~MujocoPlant.reset` sets (q, v) in pcontrol's joint order (or, with
  :meth:`~MujocoPlant.reset_reduced`, the independent coordinates, assembled);
* :meth:`~MujocoPlant.step` applies actuator torques tau_a (n_a,) held over a duration, a
  whole number of MuJoCo steps (torques outside the robot's limits are refused: MuJoCo
  would clamp them silently);
* :attr:`~MujocoPlant.q`, :attr:`~MujocoPlant.v` read the state back, and
  :meth:`~MujocoPlant.closure_forces` the closure forces as pcontrol's multipliers: the
  generalised force of MuJoCo's equality constraints,
  :math:`f = J_{\text{eq}}^T\,\mathrm{efc\_force}` (in pcontrol's velocity order), is
  :math:`A^T\lambda` of (10), so :math:`\lambda = (AA^T)^{-1}Af`, on pcontrol's selected rows
  with its sign (the force on body 2 of each closure, world axes) whatever MuJoCo's own
  rows are. This map is exact; the forces themselves are MuJoCo's soft-constraint forces,
  within the constraint softness of the rigid ones (measured in the tests).

Its interface is what a sampled simulation needs, so that ``Simulator`` can drive it like
its own plants; one control period of its sampled loop reads::

    plant.reset_reduced(theta0, theta_dot0)                 # once, at the start
    q, v = plant.q, plant.v                                 # the measurement at t_k
    force = plant.closure_forces()                          # under the torques held so far
    out = controller.step(t_k, q, v, force)
    plant.apply(out.tau_a)                                  # for the log: plant.state(),
    logged = plant.closure_forces()                         # the forces under the new torques
    plant.step(out.tau_a, controller.period)                # held over the period

MuJoCo is optional: ``pip install "pcontrol[mujoco]"``.

Imports: numpy, mujoco (at construction), :mod:`pcontrol.errors`,
:mod:`pcontrol.validation`, :mod:`pcontrol.model`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ..errors import InvalidInputError, SolverNotInstalledError
from ..model import ClosureTolerance, Robot, State
from ..model.mjcf_export import DEFAULT_SOLIMP, DEFAULT_TIMESTEP, mjcf_joints, mjcf_string
from ..validation import LARGEST, as_scalar, as_vector

__all__ = ["MujocoPlant", "import_mujoco"]

_ROUNDING = 1e-12  # torque excess over a limit, relative to max(1, |limit|), taken as rounding


def import_mujoco() -> Any:
    """The ``mujoco`` module, or a SolverNotInstalledError that says how to install it."""
    try:
        import mujoco
    except ImportError:
        raise SolverNotInstalledError(
            "the MuJoCo plant needs the mujoco package: pip install 'pcontrol[mujoco]'",
            solver="mujoco",
            installed=(),
            install="pip install 'pcontrol[mujoco]'",
        ) from None
    return mujoco


class MujocoPlant:
    """A robot simulated by MuJoCo, with pcontrol's joint order, torques and forces.

    Args:
        robot: The true robot (its parameters are the plant's).
        timestep: MuJoCo's time step [s], in (0, 1].
        xml: An MJCF text to simulate instead of the export (it must name the robot's
            joints and actuate its actuated joints in order, as the export does).
        integrator: MuJoCo's integrator (``"RK4"``, ``"Euler"``, ``"implicitfast"``, ...).
        solref: The loop equalities' ``solref`` (default: 2 time steps, damping ratio 1).
        solimp: Their ``solimp`` (default near-rigid, :data:`~pcontrol.model.mjcf_export.
            DEFAULT_SOLIMP`).
        joint_limits: Write the joints' position limits.
        solver_tolerance: MuJoCo's solver tolerance.

    The last five are the export's (:func:`~pcontrol.model.mjcf_export.mjcf_string`), unused
    with ``xml``.

    Attributes:
        robot: The robot.
        xml: The MJCF text simulated.
        model: MuJoCo's ``MjModel``.
        data: MuJoCo's ``MjData``.

    Raises:
        SolverNotInstalledError: MuJoCo is not installed.
    """

    def __init__(
        self,
        robot: Robot,
        *,
        timestep: float = DEFAULT_TIMESTEP,
        xml: str | None = None,
        integrator: str = "RK4",
        solref: Sequence[float] | None = None,
        solimp: Sequence[float] = DEFAULT_SOLIMP,
        joint_limits: bool = True,
        solver_tolerance: float = 1e-12,
    ) -> None:
        if not isinstance(robot, Robot):
            raise InvalidInputError(
                f"robot must be a pcontrol.Robot, got {type(robot).__name__}",
                name="robot",
                expected="Robot",
                received=type(robot).__name__,
            )
        timestep = as_scalar(timestep, "timestep", minimum=0.0, strict=True, maximum=1.0)
        mujoco = import_mujoco()
        self._mujoco = mujoco
        self.robot = robot
        if xml is None:
            xml = mjcf_string(
                robot,
                timestep=timestep,
                integrator=integrator,
                solref=solref,
                solimp=solimp,
                joint_limits=joint_limits,
                solver_tolerance=solver_tolerance,
            )
        self.xml = xml
        self.model = mujoco.MjModel.from_xml_string(self.xml)
        self.data = mujoco.MjData(self.model)
        model = robot.model
        joints = mjcf_joints(robot)
        self._joints = []  # (pinocchio q index, v index, MuJoCo qpos adr, dof adr, unbounded)
        for jid, joint in enumerate(joints, start=1):
            mj = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_JOINT, joint.name)
            if mj < 0:
                raise InvalidInputError(
                    f"the MJCF model has no joint {joint.name!r}",
                    name="xml",
                    expected=joint.name,
                    received=None,
                )
            self._joints.append(
                (
                    int(model.idx_qs[jid]),
                    int(model.idx_vs[jid]),
                    int(self.model.jnt_qposadr[mj]),
                    int(self.model.jnt_dofadr[mj]),
                    joint.unbounded,
                )
            )
        self._dof = np.array([j[3] for j in self._joints])  # MuJoCo dof of each pinocchio v
        if self.model.nu != robot.n_a:
            raise InvalidInputError(
                f"the MJCF model has {self.model.nu} actuators for the robot's {robot.n_a}",
                name="xml",
                expected=robot.n_a,
                received=self.model.nu,
            )
        self._equality = mujoco.mjtConstraint.mjCNSTR_EQUALITY
        self.reset(robot.home)

    # ------------------------------------------------------------------ state
    @property
    def timestep(self) -> float:
        """MuJoCo's time step [s]."""
        return float(self.model.opt.timestep)

    @property
    def time(self) -> float:
        """MuJoCo's simulated time since the last reset [s]."""
        return float(self.data.time)

    def reset(
        self,
        q: np.ndarray | Sequence[float],
        v: np.ndarray | Sequence[float] | None = None,
    ) -> None:
        """Set (q, v) (pcontrol's order, (nq,) and (n,)), the time to 0, no torque."""
        robot, data = self.robot, self.data
        q = as_vector(q, robot.nq, "q", magnitude=LARGEST)
        v = np.zeros(robot.n) if v is None else as_vector(v, robot.n, "v", magnitude=LARGEST)
        self._mujoco.mj_resetData(self.model, data)
        for iq, iv, adr, dof, unbounded in self._joints:
            data.qpos[adr] = np.arctan2(q[iq + 1], q[iq]) if unbounded else q[iq]
            data.qvel[dof] = v[iv]
        data.ctrl[:] = 0.0
        data.qfrc_applied[:] = 0.0
        self._mujoco.mj_forward(self.model, data)

    def reset_reduced(
        self,
        theta: np.ndarray | Sequence[float],
        theta_dot: np.ndarray | Sequence[float],
        guess: np.ndarray | Sequence[float] | None = None,
    ) -> State:
        """Set the state at independent coordinates (assembled, v = J theta_dot); returns it."""
        state = self.robot.reduced_state(theta, theta_dot, guess)
        self.reset(state.q, state.v)
        return state

    @property
    def q(self) -> np.ndarray:
        """The configuration (nq,) in pcontrol's order (a new array)."""
        out = np.empty(self.robot.nq)
        qpos = self.data.qpos
        for iq, _, adr, _, unbounded in self._joints:
            if unbounded:
                out[iq], out[iq + 1] = np.cos(qpos[adr]), np.sin(qpos[adr])
            else:
                out[iq] = qpos[adr]
        return out

    @property
    def v(self) -> np.ndarray:
        """The joint velocities (n,) in pcontrol's order (a new array)."""
        return np.array(self.data.qvel[self._dof])

    def state(self) -> State:
        """pcontrol's :class:`~pcontrol.State` at the plant's (q, v).

        The loops close only to MuJoCo's constraint softness: the state is not checked
        against the robot's closure tolerance.
        """
        return self.robot.state(self.q, self.v, closure_tolerance=ClosureTolerance.ignore())

    # ------------------------------------------------------------------ stepping
    def apply(self, tau_a: np.ndarray | Sequence[float]) -> None:
        """Set the actuator torques (n_a,) [N m or N] without stepping.

        Raises:
            InvalidInputError: Torques of the wrong shape, non-finite, or outside the robot's
                limits (beyond rounding).
        """
        robot = self.robot
        tau = as_vector(tau_a, robot.n_a, "tau_a")
        excess = np.maximum(tau - robot.torque_upper, robot.torque_lower - tau)
        limit = np.maximum(np.abs(robot.torque_lower), np.abs(robot.torque_upper))
        tolerance = _ROUNDING * np.maximum(1.0, np.nan_to_num(limit, posinf=1.0))
        if np.any(excess > tolerance):
            bad = np.flatnonzero(excess > tolerance)
            raise InvalidInputError(
                f"torques outside the limits at actuators {bad.tolist()} "
                f"({np.array2string(tau[bad], precision=6)}): MuJoCo would clamp them silently",
                name="tau_a",
                expected=(robot.torque_lower, robot.torque_upper),
                received=tau,
            )
        self.data.ctrl[:] = np.clip(tau, robot.torque_lower, robot.torque_upper)

    def apply_generalized(self, tau: np.ndarray | Sequence[float]) -> None:
        """Set an external generalised force (n,) [N m or N] in pcontrol's velocity order.

        MuJoCo's ``qfrc_applied``, held until changed (the simulator puts the external
        wrenches' J_f^T w here, at the start of each MuJoCo step).

        Raises:
            InvalidInputError: Not (n,), finite, at most 1e150.
        """
        value = as_vector(tau, self.robot.n, "tau", magnitude=LARGEST)
        self.data.qfrc_applied[:] = 0.0
        self.data.qfrc_applied[self._dof] = value

    def step(self, tau_a: np.ndarray | Sequence[float], duration: float | None = None) -> None:
        """Hold actuator torques over ``duration`` [s] (default one time step).

        Raises:
            InvalidInputError: Torques as :meth:`apply` refuses them; a duration that is not
                a whole number of steps.
        """
        h = self.timestep
        if duration is not None:
            duration = as_scalar(duration, "duration", minimum=0.0, strict=True, maximum=1e9)
        steps = 1 if duration is None else round(duration / h)
        if duration is not None and (steps < 1 or abs(steps * h - duration) > 1e-9 * duration):
            raise InvalidInputError(
                f"the duration {duration} s must be a whole number of MuJoCo steps of {h} s",
                name="duration",
                expected=f"k x {h}",
                received=duration,
            )
        self.apply(tau_a)
        for _ in range(steps):
            self._mujoco.mj_step(self.model, self.data)

    def closure_forces(self) -> np.ndarray:
        r"""The closure forces lambda (k,) at the current state and torques.

        :math:`\lambda = (AA^T)^{-1}A\,J_{\text{eq}}^T\,\mathrm{efc\_force}` (module
        docstring): pcontrol's rows and sign, from MuJoCo's equality-constraint forces
        recomputed at the current (q, v) and torques (``mj_forward``).
        """
        mujoco, model, data = self._mujoco, self.model, self.data
        mujoco.mj_forward(model, data)
        forces = np.where(data.efc_type == self._equality, data.efc_force, 0.0)
        generalised = np.zeros(model.nv)
        mujoco.mj_mulJacTVec(model, data, generalised, forces)
        return self.state().force_map @ generalised[self._dof]
