"""Shared fixtures: the robots every identity is checked on, seeded randomness, helpers."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

import pcontrol
from pcontrol import Robot, State

from robot_settings import settings_for


def _robot_cases() -> list[tuple[str, str, str | None]]:
    """(bundled name, format, variant): every bundled robot in every format it ships in,
    plus the seed robot's vertical variant, whose in-plane gravity exercises the gravity
    terms. A robot added to urdf/ joins every parametrised test by itself."""
    cases = [
        (name, fmt, None)
        for name, formats in sorted(pcontrol.bundled_robots().items())
        for fmt in sorted(formats)
    ]
    return [*cases, ("redundant_2dof", "urdf", "vertical")]


ROBOT_CASES = _robot_cases()
ROBOT_IDS = [f"{n}-{f}" + (f"-{v}" if v else "") for n, f, v in ROBOT_CASES]
SEED_CASES = [case for case in ROBOT_CASES if case[0] == "redundant_2dof"]
SEED_IDS = [f"{n}-{f}" + (f"-{v}" if v else "") for n, f, v in SEED_CASES]

# Finite differences: a 4th-order central difference with h = 5e-4 has a truncation error
# ~ h^4 |f^(5)| / 30 (1e-11 for |f^(5)| ~ 1e4, as for J of the seed robot) and a rounding
# error ~ 1e-15 / h ~ 1e-12 (assembly residual 1e-15); FD_TOL = 1e-9 relative to
# max(1, |f'|) leaves a margin of 100.
FD_TOL = 1e-9
FD_STEP = 5e-4


def assert_fd_close(fd: np.ndarray, exact: np.ndarray, tol: float = FD_TOL) -> None:
    """|fd - exact| <= tol * max(1, max |exact|) (max-norm)."""
    scale = max(1.0, float(np.abs(exact).max(initial=0.0)))
    err = float(np.abs(fd - exact).max(initial=0.0))
    assert err <= tol * scale, f"finite difference error {err:.3g} > {tol:.1g} x {scale:.3g}"


@pytest.fixture(scope="session", params=ROBOT_CASES, ids=ROBOT_IDS)
def robot(request) -> Robot:
    """Every bundled robot (every format), and the seed robot's vertical variant."""
    name, fmt, variant = request.param
    return pcontrol.load_robot(name, format=fmt, variant=variant)


@pytest.fixture(scope="session", params=SEED_CASES, ids=SEED_IDS)
def seed_variant(request) -> Robot:
    """The paper's robot in each of its descriptions (URDF, MJCF, vertical variant)."""
    name, fmt, variant = request.param
    return pcontrol.load_robot(name, format=fmt, variant=variant)


@pytest.fixture(scope="session")
def seed_robot() -> Robot:
    """The paper's robot from its URDF (for checks that are not about the format)."""
    return pcontrol.load_robot("redundant_2dof")


@pytest.fixture(scope="session")
def unbounded_phi3(tmp_path_factory: pytest.TempPathFactory) -> Robot:
    """The paper's robot with phi3 a URDF continuous joint (q = (cos, sin): nq = n + 1)."""
    import warnings

    from pcontrol.robots import robot_directory

    text = (robot_directory() / "redundant_2dof.urdf").read_text()
    for old, new in (
        ('<joint name="phi3" type="revolute">', '<joint name="phi3" type="continuous">'),
        ('<pcontrol:joint name="phi3" position="1.3868"/>', ""),
    ):
        assert old in text
        text = text.replace(old, new)
    path = tmp_path_factory.mktemp("unbounded") / "unbounded.urdf"
    path.write_text(text)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", pcontrol.errors.AssemblyModeWarning)
        return pcontrol.load_robot(path)


@pytest.fixture(scope="session")
def seed(seed_robot: Robot) -> Robot:
    """:func:`seed_robot` by its short name (the mutation tests' ``seed``)."""
    return seed_robot


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20261214)


def walk_to(
    robot: Robot, theta: np.ndarray, steps: int = 10, start: np.ndarray | None = None
) -> np.ndarray:
    """Assemble at theta by continuation from ``start`` (nq,) (default the home pose),
    in ``steps`` warm-started steps: the assembly mode is kept."""
    q = robot.home if start is None else start
    origin = q[robot.qidx_i]
    for s in np.linspace(0.0, 1.0, steps + 1)[1:]:
        q = robot.assemble(origin + s * (theta - origin), guess=q).q
    return q


def approach_boundary(
    robot: Robot, direction: np.ndarray, reach: float, depth: int = 45
) -> tuple[np.ndarray, list[float]]:
    """A configuration next to the workspace boundary along home + s * direction.

    Bisection on assembly success for s in [0, reach] (``reach`` must be unreachable),
    walking by continuation. Returns the last reachable configuration and cond(A_d) at
    each reachable step (they grow without bound: the boundary is a singularity of A_d).
    """
    home = robot.home[robot.qidx_i]
    direction = np.asarray(direction, dtype=float)
    reachable, unreachable, q, conds = 0.0, reach, robot.home, []
    for _ in range(depth):
        mid = 0.5 * (reachable + unreachable)
        try:
            q_mid = walk_to(robot, home + mid * direction, steps=5, start=q)
        except pcontrol.AssemblyError:
            unreachable = mid
            continue
        reachable, q = mid, q_mid
        conds.append(robot.state(q).conditioning.parametrisation)
    assert unreachable - reachable < 1e-12, "the far end of the segment was reachable"
    return q, conds


def reachable_states(
    robot: Robot, rng: np.random.Generator, count: int = 5, spread: float | None = None
) -> list[State]:
    """Random states on the closure manifold near the home pose, with random velocities.

    ``spread`` [rad or m] defaults to the robot's setting (tests/robot_settings.py), and
    the velocities are normal with the robot's ``speed`` setting as standard deviation.
    """
    settings = settings_for(robot.name)
    spread = settings["spread"] if spread is None else spread
    states = []
    for _ in range(count):
        theta = robot.home[robot.qidx_i] + rng.uniform(-spread, spread, robot.m)
        q = walk_to(robot, theta)
        theta_dot = settings["speed"] * rng.normal(size=robot.m)
        states.append(robot.reduced_state(theta, theta_dot, guess=q))
    return states


def central_difference(f: Callable[[float], np.ndarray], h: float = FD_STEP) -> np.ndarray:
    """Fourth-order central difference of t -> f(t) at t = 0."""
    return (-f(2 * h) + 8 * f(h) - 8 * f(-h) + f(-2 * h)) / (12 * h)


def along_manifold(state: State) -> Callable[[float], State]:
    """t -> the state at theta(t) = theta + t theta_dot (loop closed, same velocity)."""
    robot = state.robot

    def at(t: float) -> State:
        return robot.reduced_state(
            state.theta + t * state.theta_dot, state.theta_dot, guess=state.q
        )

    return at


@pytest.fixture(params=["fused", "numpy"] if pcontrol.kernels.JIT_ENABLED else ["numpy"])
def step_path(request, monkeypatch):
    """Both paths of the control step: controllers built without ``jit=`` take the fused
    (compiled) step, or, with the default switched off, the plain-numpy reference path."""
    if request.param == "numpy":
        import pcontrol.control.base

        monkeypatch.setattr(pcontrol.control.base, "JIT_ENABLED", False)
    return request.param
