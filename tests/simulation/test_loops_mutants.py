"""The reference continuous loop (``jit=False``) against the compiled one, and the MuJoCo
plant's step durations.

Mutation testing (docs/testing.md). Oracle: the compiled continuous loop
(``_run_continuous_compiled``), which evaluates the same sequence to rounding with its own
code; the terminations' reasons and times; the errors' attributes."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import pcontrol
from pcontrol import AdaptiveHybridController, InvalidInputError, OpenLoop, Simulator
from pcontrol.kernels import JIT_ENABLED
from pcontrol.simulation.wrenches import ExternalWrench, SpringDamperWall

pytestmark = pytest.mark.skipif(not JIT_ENABLED, reason="needs the compiled loop (numba)")


def _wall(robot, q):
    import pinocchio as pin

    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    tip = data.oMf[robot.frame_id("tip3")].translation.copy()
    return ExternalWrench(
        "tip3", SpringDamperWall(tip + np.array([1e-3, 0.0, 0.0]), [1.0, 0.0, 0.0], 100.0, 2.0)
    )


def _both(make, duration, **kw):
    out = []
    for jit in (True, False):
        ctrl = make(jit)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", pcontrol.ClosureWarning)
            res = Simulator(kw.pop("plant", ctrl.robot), ctrl, continuous=True, jit=jit, **kw).run(
                duration
            )
        out.append((res, ctrl))
    return out


class _OwnLaw(AdaptiveHybridController):
    """The adaptive law as a law of one's own (no compiled step), failing after ``fail``."""

    fail = np.inf

    def _motion(self, state, ref, p_hat, e_f, e_f_dot):
        if state.theta[0] > self.fail:
            raise RuntimeError("boom")
        return super()._motion(state, ref, p_hat, e_f, e_f_dot)


@pytest.mark.parametrize("law", [AdaptiveHybridController, _OwnLaw])
def test_the_reference_continuous_loop_is_the_compiled_one(seed_robot, law):
    """A controller on another (equal) robot object, a force coupling, a damped wall (a
    function of t and v): the same run to rounding, the same final internal state; with a
    law of one's own the compiled loop evaluates it through the reference path."""
    traj = pcontrol.paper_trajectory()
    wrong = pcontrol.perturb_parameters(seed_robot.model, relative_error=0.2, seed=1)
    own = seed_robot.with_torque_limits(seed_robot.torque_upper)  # another object
    start = seed_robot.reduced_state(traj(0.0).position, traj(0.0).velocity)

    def make(jit):
        return law(own, traj, wrong, Lambda2=0.5 * np.ones((2, 4)), jit=jit)

    (a, ca), (b, cb) = _both(make, 0.05, plant=seed_robot, wrenches=[_wall(seed_robot, start.q)])
    assert a.termination.completed
    assert b.termination.completed
    assert len(b.t) == 51
    np.testing.assert_array_equal(a.t, b.t)
    for name in ("theta", "theta_dot", "tau_a", "p_hat", "multipliers"):
        x, y = getattr(a, name), getattr(b, name)
        assert np.abs(x - y).max() <= 1e-10 * max(1.0, np.abs(x).max()), name
    assert np.abs(ca.internal_state - cb.internal_state).max() < 1e-12
    assert np.abs(cb.internal_state - cb._x0).max() > 1e-3  # it adapted


class _Failing(OpenLoop):
    """Zero torques until t = 0.02 s, then an error (or torques beyond the limits)."""

    def __init__(self, robot, kind):
        super().__init__(robot, trajectory=pcontrol.paper_trajectory())
        self.kind = kind

    def evaluate(self, t, state, force, x):
        if t > 0.02:
            if self.kind == "raise":
                raise RuntimeError("boom")
            out = super().evaluate(t, state, force, x)
            return out._replace(output=out.output._replace(tau_a=np.full(3, 50.0)))
        return super().evaluate(t, state, force, x)


def test_a_law_of_ones_own_failing_stops_both_loops_alike(seed_robot):
    traj = pcontrol.paper_trajectory()
    start = traj(0.0).position[0]

    def make(jit):
        ctrl = _OwnLaw(seed_robot, traj, seed_robot.parameters, jit=jit)
        ctrl.fail = start + 1e-4  # a few steps in
        return ctrl

    (a, _), (b, _) = _both(make, 0.05)
    assert b.termination.reason == "controller_error"
    assert b.termination.message == "RuntimeError: boom"
    assert (a.termination.reason, a.termination.message) == (
        "controller_error",
        "RuntimeError: boom",
    )
    assert (a.termination.time, a.termination.error) == (b.termination.time, "RuntimeError")
    assert 0 < len(a.t) == len(b.t) < 51


@pytest.mark.parametrize("kind", ["raise", "beyond"])
def test_a_failing_controller_stops_both_loops_alike(seed_robot, kind):
    (a, _), (b, _) = _both(lambda jit: _Failing(seed_robot, kind), 0.05)
    for res in (a, b):
        assert res.termination.reason == "controller_error"
    assert a.termination.time == b.termination.time
    assert a.termination.error == b.termination.error
    assert a.termination.message == b.termination.message
    assert len(a.t) == len(b.t)
    if kind == "raise":
        assert b.termination.error == "RuntimeError"
        assert b.termination.message == "RuntimeError: boom"


def test_a_plant_that_overflows_stops_both_loops_alike(seed_robot):
    robot = seed_robot.with_torque_limits(np.inf)
    (a, _), (b, _) = _both(
        lambda jit: OpenLoop(robot, np.full(3, 1e140), trajectory=pcontrol.paper_trajectory()), 0.1
    )
    assert b.termination.reason == "non_finite"
    assert (a.termination.reason, a.termination.time) == ("non_finite", b.termination.time)
    assert b.termination.time is not None
    assert len(a.t) == len(b.t)


def test_mujoco_step_durations_are_checked(seed_robot):
    pytest.importorskip("mujoco")
    from pcontrol.simulation.mujoco_plant import MujocoPlant

    plant = MujocoPlant(seed_robot, timestep=1e-3)
    plant.reset(seed_robot.home, np.zeros(seed_robot.n))
    plant.step(np.zeros(3), 3e-3)
    assert plant.time == pytest.approx(3e-3, abs=1e-15)
    for bad in (0.0, -1e-3, 2.5e-3, 3e-3 + 1e-8, 2e9, np.nan):
        with pytest.raises(InvalidInputError) as info:
            plant.step(np.zeros(3), bad)
        assert info.value.name == "duration"
    with pytest.raises(InvalidInputError) as info:
        plant.step(np.zeros(3), 1.5e-3)
    assert (info.value.expected, info.value.received) == ("k x 0.001", 1.5e-3)
    # the plant's state is reported as it is, off the loops or not
    q = seed_robot.home.copy()
    q[1] += 1e-3
    plant.reset(q, np.zeros(seed_robot.n))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        state = plant.state()
    assert np.abs(state.residual).max() > 1e-4


def test_the_reference_constraint_loop_is_the_compiled_one(seed_robot):
    """pin.constraintDynamics with Baumgarte terms: the reference loop (jit=False) against
    the compiled one, with a force coupling and a damped wall; and a run that overflows."""
    traj = pcontrol.paper_trajectory()
    wrong = pcontrol.perturb_parameters(seed_robot.model, relative_error=0.2, seed=1)
    start = seed_robot.reduced_state(traj(0.0).position, traj(0.0).velocity)
    runs = []
    for measure in (True, False):
        for jit in (True, False):
            ctrl = AdaptiveHybridController(
                seed_robot, traj, wrong, Lambda2=0.5 * np.ones((2, 4)), jit=jit
            )
            sim = Simulator(
                seed_robot, ctrl, plant_model="constraint_dynamics", jit=jit,
                wrenches=[_wall(seed_robot, start.q)], measure_force=measure,
            )  # fmt: skip
            runs.append(sim.run(0.05))
    a, b, blind, blind_ref = runs
    np.testing.assert_allclose(blind.theta, blind_ref.theta, rtol=0, atol=1e-12)
    assert np.abs(blind.theta - a.theta).max() > 1e-6  # the force measured matters
    assert b.termination.completed
    assert len(b.t) == len(a.t) == 6
    for name in ("theta", "theta_dot", "tau_a", "p_hat", "multipliers", "closure_residual"):
        x, y = getattr(a, name), getattr(b, name)
        assert np.abs(x - y).max() <= 1e-10 * max(1.0, np.abs(x).max()), name
    free = seed_robot.with_torque_limits(np.inf)
    stops = []
    for jit in (True, False):
        ctrl = OpenLoop(free, np.full(3, 1e140), trajectory=traj)
        sim = Simulator(free, ctrl, plant_model="constraint_dynamics", jit=jit)
        stops.append(sim.run(0.1).termination)
    assert stops[1].reason == "non_finite"
    assert (stops[0].reason, stops[0].time) == (stops[1].reason, stops[1].time)


def test_plant_failures_are_named():
    from pcontrol.simulation.termination import plant_failure

    state = [np.array([1.0, np.inf]), np.zeros(2)]
    stop = plant_failure(ValueError("x"), state, 0.5)
    assert (stop.reason, stop.time, stop.error) == ("non_finite", 0.5, "ValueError")
    assert stop.message == (
        "the plant's state is not finite (or beyond 1e+06) while integrating to t = 0.5 s "
        "(ValueError: x)"
    )
    finite = [np.ones(2), np.zeros(2)]
    other = plant_failure(np.linalg.LinAlgError("singular"), finite, 0.25)
    assert (other.reason, other.error) == ("plant_error", "LinAlgError")
    assert other.message == "integrating to t = 0.25 s: LinAlgError: singular"
    left = plant_failure(pcontrol.AssemblyError("no", residual=1.0), finite, 0.25)
    assert left.reason == "left_workspace"


def _mujoco_run(robot, tau, duration, plant_step=5e-3, **kw):
    pytest.importorskip("mujoco")
    ctrl = OpenLoop(robot, np.full(3, tau), trajectory=pcontrol.paper_trajectory())
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", pcontrol.ClosureWarning)
        sim = Simulator(robot, ctrl, plant_model="mujoco", plant_step=plant_step, **kw)
        return sim.run(duration)


@pytest.mark.parametrize("threshold", [0.017, 0.012])
def test_the_mujoco_loop_holds_wrenches_per_step_and_stops_on_a_bad_one(seed_robot, threshold):
    """Period 10 ms, MuJoCo step 5 ms: the wrench is evaluated at each MuJoCo step's start
    (t_k, t_k + 5 ms); a NaN wrench after ``threshold`` stops the run as a plant error at
    the end of the period being integrated (t = 0.02 s, at the sample or in the step)."""
    from pcontrol.simulation.wrenches import ExternalWrench

    times = []

    def wrench(motion):
        times.append(motion.t)
        return np.full(6, np.nan) if motion.t > threshold else np.zeros(6)

    res = _mujoco_run(seed_robot, 0.0, 0.05, wrenches=[ExternalWrench("tip3", wrench)])
    grid = [0.0, 0.005, 0.01, 0.015, 0.02]
    np.testing.assert_allclose(times, grid[: 5 if threshold > 0.015 else 4], rtol=0, atol=1e-15)
    stop = res.termination
    assert (stop.reason, stop.time, stop.error) == ("plant_error", 0.02, "InvalidInputError")
    assert stop.message.startswith("integrating to t = 0.02 s: InvalidInputError: wrench")
    np.testing.assert_array_equal(res.t, [0.0, 0.01])


def test_a_mujoco_plant_blowing_up_stops_as_non_finite(seed_robot):
    """1e3 N m on every actuator (no limits, MuJoCo step 1 ms): after the second period
    the state is beyond 1e6 (and below MuJoCo's own 1e10 reset): non_finite at the
    period's end, 0.02 s."""
    res = _mujoco_run(seed_robot.with_torque_limits(np.inf), 1e3, 0.05, 1e-3)
    stop = res.termination
    assert (stop.reason, stop.time, stop.error) == ("non_finite", 0.02, None)
    assert stop.message == (
        "the plant's state is not finite integrating to t = 0.02 s (at t = 0.02 s)"
    )
    np.testing.assert_array_equal(res.t, [0.0, 0.01])


def test_a_mujoco_plant_opening_its_loops_stops_as_left_workspace(seed_robot):
    """3e3 N m (MuJoCo step 1 ms): the soft loops open by 0.56 m within the first period:
    left_workspace at the sample that sees it, t = 0.01 s."""
    res = _mujoco_run(seed_robot.with_torque_limits(np.inf), 3e3, 0.05, 1e-3)
    stop = res.termination
    assert (stop.reason, stop.time) == ("left_workspace", 0.01)
    assert stop.message.startswith("the loops opened: closure residual ")
    assert "> 0.001 at t = 0.01 s (the plant left" in stop.message


def test_the_mujoco_loop_shows_its_progress(seed_robot, capsys):
    _mujoco_run(seed_robot, 0.0, 0.03)
    assert capsys.readouterr().err == ""
    pytest.importorskip("mujoco")
    ctrl = OpenLoop(seed_robot, np.zeros(3), trajectory=pcontrol.paper_trajectory())
    Simulator(seed_robot, ctrl, plant_model="mujoco", plant_step=5e-3).run(0.03, progress=True)
    assert "open_loop:   0%|          | 0/3 [" in capsys.readouterr().err  # 3 steps


_LOOPS = {
    "pinocchio": dict(plant_model="constraint_dynamics", jit=False),
    "continuous_compiled": dict(continuous=True, jit=True),
    "continuous_reference": dict(continuous=True, jit=False),
}


# every loop, the compiled reduced ones too: they start their plant (which evaluates the
# wrenches at t = 0) inside the part of the run whose failures become a termination
_BAD_WRENCH = [
    (loop, threshold)
    for loop in (*_LOOPS, "reduced_compiled", "reduced_reference")
    for threshold in (-1.0, 0.012, 0.017)
]
_LOOPS_AND_REDUCED = {
    **_LOOPS,
    "reduced_compiled": dict(plant_model="reduced", jit=True),
    "reduced_reference": dict(plant_model="reduced", jit=False),
}


@pytest.mark.parametrize(("loop", "threshold"), _BAD_WRENCH)
def test_a_bad_wrench_stops_the_run_as_a_plant_error(seed_robot, loop, threshold):
    """A NaN wrench after ``threshold`` [s] (step 5 ms; control period 10 ms, or every
    step in continuous time): a plant error at the end of the period (step) being
    integrated when it struck, the samples before it logged: at once at t = 0; at the
    stage 12.5 ms (continuous: the step ending at 15 ms; sampled: the period ending at
    20 ms); at the stage 17.5 ms (both: 20 ms)."""
    from pcontrol.simulation.wrenches import ExternalWrench

    def wrench(motion):
        return np.full(6, np.nan) if motion.t > threshold else np.zeros(6)

    ctrl = OpenLoop(seed_robot, np.zeros(3), trajectory=pcontrol.paper_trajectory())
    sim = Simulator(
        seed_robot, ctrl, plant_step=5e-3, wrenches=[ExternalWrench("tip3", wrench)],
        **_LOOPS_AND_REDUCED[loop],
    )  # fmt: skip
    res = sim.run(0.05)
    continuous = loop.startswith("continuous")
    end = {-1.0: 0.0, 0.012: 0.015 if continuous else 0.02, 0.017: 0.02}[threshold]
    stop = res.termination
    assert (stop.reason, stop.error) == ("plant_error", "InvalidInputError")
    assert stop.time == pytest.approx(end, abs=1e-15)
    assert stop.message.startswith(f"integrating to t = {end:g} s: InvalidInputError: wrench")
    samples = np.arange(0.0, end - 1e-9, 5e-3 if continuous else 1e-2)
    np.testing.assert_allclose(res.t, samples, rtol=0, atol=1e-15)


@pytest.mark.parametrize("loop", list(_LOOPS))
def test_each_loop_shows_its_progress(seed_robot, loop, capsys):
    """0.03 s: 3 control periods of 10 ms, or 6 steps of 5 ms in continuous time."""
    ctrl = OpenLoop(seed_robot, np.zeros(3), trajectory=pcontrol.paper_trajectory())
    sim = Simulator(seed_robot, ctrl, plant_step=5e-3, **_LOOPS[loop])
    sim.run(0.03)
    assert capsys.readouterr().err == ""
    sim.run(0.03, progress=True)
    steps = 3 if loop == "pinocchio" else 6
    assert f"open_loop:   0%|          | 0/{steps} [" in capsys.readouterr().err


def test_the_pinocchio_loop_integrates_an_unbounded_joint_on_its_manifold(
    seed_robot, unbounded_phi3
):
    """phi3 a URDF continuous joint (q = (cos, sin)): the same motion as with phi3 a
    revolute (the same mechanism), to rounding."""
    unbounded = unbounded_phi3
    assert unbounded.nq == unbounded.n + 1
    runs = []
    for robot in (unbounded, seed_robot):
        ctrl = OpenLoop(robot, np.full(3, 0.1), trajectory=pcontrol.paper_trajectory())
        sim = Simulator(robot, ctrl, plant_model="constraint_dynamics", plant_step=5e-3, jit=False)
        runs.append(sim.run(0.05))
    assert runs[0].termination.completed
    np.testing.assert_allclose(runs[0].theta, runs[1].theta, rtol=0, atol=1e-12)
    np.testing.assert_allclose(runs[0].theta_dot, runs[1].theta_dot, rtol=0, atol=1e-10)


def test_a_law_on_another_robot_object_runs_alike_in_both_continuous_loops(seed_robot):
    """The controller's robot has other torque limits (another object, the plant's
    kinematics): the reference continuous loop gives the law its own robot's state, as
    the compiled loop does: the same run to rounding."""
    traj = pcontrol.paper_trajectory()
    wrong = pcontrol.perturb_parameters(seed_robot.model, relative_error=0.2, seed=1)
    own = seed_robot.with_torque_limits(0.8)
    assert own is not seed_robot

    runs = []
    for jit in (True, False):  # not _both: it pops its plant= on the first run
        ctrl = AdaptiveHybridController(own, traj, wrong, jit=jit)
        sim = Simulator(seed_robot, ctrl, continuous=True, jit=jit)
        assert sim.plant is seed_robot
        runs.append(sim.run(0.03))
    a, b = runs
    assert a.termination.completed
    assert b.termination.completed
    for name in ("theta", "theta_dot", "tau_a", "p_hat"):
        x, y = getattr(a, name), getattr(b, name)
        assert np.abs(x - y).max() <= 1e-10 * max(1.0, np.abs(x).max()), name
    assert np.abs(a.tau_a).max() <= 0.8 + 1e-12
