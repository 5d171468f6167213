"""The figures: each written and non-empty, every axis labelled with a unit, honest content.

Short runs (0.3 s) of the paper's robot keep this quick; the checks read matplotlib's
objects before saving (each function returns its figure when the path is None).
"""

from __future__ import annotations

import re

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")

import matplotlib.pyplot as plt

import pcontrol
from pcontrol.apps import plotting
from pcontrol.apps.figure_tools import group_identical

UNIT = re.compile(r"\[[^\]]+\]")
DURATION = 0.3


def _run(robot, distribution="min_norm", **law):
    wrong = pcontrol.perturb_parameters(robot.model, relative_error=0.1)
    ctrl = pcontrol.AdaptiveHybridController(
        robot,
        pcontrol.paper_trajectory(),
        wrong,
        period=0.01,
        distribution=distribution,
        force_law=pcontrol.ForceLaw(**law),
    )
    return pcontrol.Simulator(robot, ctrl).run(DURATION)


@pytest.fixture(scope="module")
def runs():
    robot = pcontrol.load_robot("redundant_2dof")
    adaptive = [_run(robot, d) for d in ("min_norm", "exact_bounded")]
    ct = pcontrol.ComputedTorqueController(robot, pcontrol.paper_trajectory(), robot.parameters)
    baseline = pcontrol.Simulator(robot, ct).run(DURATION)
    basis = robot.state(robot.home).commandable_forces[:, 0]
    law = pcontrol.ForceLaw(desired=0.8 * basis, weight=100.0)
    tracking = _run(robot, desired=law.desired, weight=law.weight)
    return {"robot": robot, "adaptive": adaptive, "baseline": baseline, "tracking": tracking}


def _figures(runs) -> dict[str, object]:
    robot, adaptive, baseline = runs["robot"], runs["adaptive"], runs["baseline"]
    tracking = runs["tracking"]
    main = adaptive[0]
    scaling = {
        "rows": [
            {"robot": "a", "n": 6, "state_us": 40.0, "step_us": 200.0},
            {"robot": "b", "n": 6, "state_us": 42.0, "step_us": 210.0},
            {"robot": "c", "n": 21, "state_us": 70.0, "step_us": 400.0},
        ],
        "fits": {"all_step": {"coefficient_us": 100.0, "exponent": 0.4}},
    }
    distribution = {
        "rows": [
            {"scenario": s, "method": m, "median_us": v, "p90_us": 1.2 * v}
            for s in ("paper", "limited")
            for m, v in (("min_norm", 10.0), ("qp", 60.0))
        ]
    }
    return {
        "fig3": plotting.plot_position([main, baseline], 0, None),
        "fig4": plotting.plot_constraint_forces(
            main, None, robot=robot, tracking=tracking, tracking_desired=0.8 * _basis(robot)
        ),
        "errors": plotting.plot_errors([*adaptive, baseline], None),
        "torques": plotting.plot_torques(adaptive, None),
        "parameters": plotting.plot_parameters(main, None, names=robot.parameter_names),
        "lyapunov": plotting.plot_lyapunov(adaptive, None),
        "mechanism": plotting.save_mechanism_snapshots(robot, main, None),
        "scaling": plotting.plot_benchmark_scaling(scaling, None),
        "distribution": plotting.plot_benchmark_distribution(distribution, None),
    }


def _basis(robot):
    return robot.state(robot.home).commandable_forces[:, 0]


def _legend_texts(fig) -> list[str]:
    legends = [*fig.legends, *(ax.get_legend() for ax in fig.axes)]
    return [t.get_text() for leg in legends if leg is not None for t in leg.get_texts()]


def test_every_axis_has_labels_with_units(runs):
    figures = _figures(runs)
    try:
        for name, fig in figures.items():
            axes = [ax for ax in fig.axes if ax.get_visible()]
            assert axes, name
            for ax in axes:
                assert ax.has_data(), name
                assert UNIT.search(ax.get_ylabel()), f"{name}: y label {ax.get_ylabel()!r}"
                # a shared time axis is labelled once, under the bottom panel
                xlabels = [a.get_xlabel() for a in ax.get_shared_x_axes().get_siblings(ax)]
                assert any(UNIT.search(x) for x in xlabels), f"{name}: x labels {xlabels}"
            titles = [ax.get_title() for ax in axes] + [
                fig._suptitle.get_text() if fig._suptitle else ""
            ]
            assert any(titles), f"{name}: no title"
    finally:
        plt.close("all")


def test_figures_are_written(runs, tmp_path):
    robot, adaptive, main = runs["robot"], runs["adaptive"], runs["adaptive"][0]
    paths = [
        plotting.plot_position([main, runs["baseline"]], 1, tmp_path / "theta2.png"),
        plotting.plot_constraint_forces(main, tmp_path / "fig4.png"),  # robot by its name
        plotting.plot_errors(adaptive, tmp_path / "errors.png"),
        plotting.plot_torques(adaptive, tmp_path / "torques.png"),
        plotting.plot_parameters(main, tmp_path / "parameters.png"),  # no names
        plotting.plot_lyapunov(adaptive, tmp_path / "lyapunov.png"),
        plotting.save_mechanism_snapshots(robot, main, tmp_path / "mechanism.png"),
    ]
    for path in paths:
        assert path.stat().st_size > 10_000, path  # a PNG with content, not an empty canvas
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not plt.get_fignums()  # every saved figure is closed


def test_identical_runs_are_drawn_once_and_said_so(runs):
    adaptive, baseline = runs["adaptive"], runs["baseline"]
    groups = group_identical([*adaptive, baseline])
    assert [len(g.runs) for g in groups] == [2, 1]
    assert "min_norm = exact_bounded" in groups[0].label
    assert "limits inactive" in groups[0].label
    assert groups[0].difference["tau_a"] < 1e-9
    fig = plotting.plot_torques([*adaptive, baseline], None)
    try:
        lines = [line for line in fig.axes[0].get_lines() if line.get_xydata().shape[0] > 2]
        assert len(lines) == 2  # two distinct curves, not three
        assert any("limits inactive" in t for t in _legend_texts(fig))
    finally:
        plt.close(fig)
    # a run that differs is not merged
    shifted = type(baseline)(**{**adaptive[0].__dict__, "theta": adaptive[0].theta + 1e-3})
    assert len(group_identical([adaptive[0], shifted])) == 2


def test_constraint_forces_split_and_named(runs):
    robot, main, tracking = runs["robot"], runs["adaptive"][0], runs["tracking"]
    names = plotting.closure_force_names(robot)
    assert names == ["loop12.x", "loop12.y", "loop13.x", "loop13.y"]
    parts = plotting.closure_force_parts(robot, main)
    # the two parts add up to lambda and are orthogonal (an independent check of the split:
    # the uncommandable part is orthogonal to what the actuators' null space can change)
    np.testing.assert_allclose(
        parts["commandable"] + parts["uncommandable"], main.multipliers, atol=1e-12
    )
    for q, lam_u in zip(main.q, parts["uncommandable"], strict=True):
        state = robot.state(q)
        change = -state.force_map[:, robot.idx_a] @ state.actuation_null_space  # d lambda / d gamma
        assert abs(float(change[:, 0] @ lam_u)) < 1e-10 * max(1.0, np.abs(lam_u).max())
    assert np.abs(parts["desired_commandable"]).max() == 0.0  # the paper's lambda_d = 0
    # the force-tracking run: a non-zero desired commandable force, tracked
    desired = 0.8 * _basis(robot)
    tparts = plotting.closure_force_parts(robot, tracking, desired)
    target = tparts["desired_commandable"]
    assert np.abs(target).max() > 0.5
    error = np.abs(tparts["commandable"] - target)[10:].max()
    assert error < 0.2 * np.abs(target).max()
    fig = plotting.plot_constraint_forces(
        main, None, robot=robot, tracking=tracking, tracking_desired=desired
    )
    try:
        texts = _legend_texts(fig)
        assert all(any(n in t for t in texts) for n in names)
        titles = " ".join(ax.get_title() for ax in fig.axes)
        assert "Uncommandable" in titles
        assert "Force tracking" in titles
    finally:
        plt.close(fig)


def test_lyapunov_bumps_are_the_force_filter(runs):
    """V - V_motion (plotted below V_motion) is the force filter's term: without a force
    measurement the filter holds e_f = 0 and only the tiny e_m term is left."""
    robot = runs["robot"]
    wrong = pcontrol.perturb_parameters(robot.model, relative_error=0.1)
    ctrl = pcontrol.AdaptiveHybridController(robot, pcontrol.paper_trajectory(), wrong, period=0.01)
    blind = pcontrol.Simulator(robot, ctrl, measure_force=False).run(DURATION)
    measured = runs["adaptive"][0]
    np.testing.assert_allclose(blind.lyapunov_motion, measured.lyapunov_motion, rtol=1e-12)
    rest_measured = measured.lyapunov - measured.lyapunov_motion
    rest_blind = blind.lyapunov - blind.lyapunov_motion
    # what is left is the e_m term: P1 = Q1 / (2 Lambda1) = I / 40 for Lambda1 = 20 I, Q1 = I
    e_m_term = 0.5 / 40.0 * np.sum(blind.error**2, axis=1)
    np.testing.assert_allclose(rest_blind, e_m_term, rtol=1e-9, atol=1e-18)
    # measured: 4e-3 of the force term over these 0.3 s (2e-5 over the paper's 10 s)
    assert rest_blind.max() < 1e-2 * rest_measured.max()


def test_unloadable_robot_is_said(runs):
    main = runs["adaptive"][0]
    other = type(main)(**{**main.__dict__, "robot": "no_such_robot"})
    fig = plotting.plot_constraint_forces(other, None)  # drawn unsplit, and says why
    try:
        assert "could not be loaded" in fig.axes[0].get_title()
        assert len(fig.axes[0].get_lines()) == 2 * main.multipliers.shape[1]
    finally:
        plt.close(fig)
    with pytest.raises(pcontrol.InvalidInputError, match="shape"):
        plotting.closure_force_parts(runs["robot"], main, desired=[1.0, 2.0])
