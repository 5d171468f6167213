"""The step outputs' texts (ControlOutput, ControlEvaluation): the repr a user reads in a
log names the shapes and sizes, not the values, of everything but short torque vectors.

The expected texts are written out by hand (mutation testing, docs/testing.md)."""

from __future__ import annotations

import numpy as np

from pcontrol.control.output import ControlEvaluation, ControlOutput, _brief
from pcontrol.model import Conditioning


def test_a_full_output_names_every_part():
    out = ControlOutput(
        np.array([1.23456, -2.0, 3e-5]),
        u=np.array([1.0, -4.5]),
        motion_residual=0.000123,
        e_m=np.array([0.1, -0.25]),
        p_hat=np.zeros(7),
        conditioning=Conditioning(12.345, 6.7891),
    )
    text = (
        "ControlOutput(tau_a=[1.235, -2, 3e-05], status='ok', u=(2,) max|.| 4.5, "
        "motion_residual=0.00012, e_m=(2,) max|.| 0.25, p_hat=(7,), cond(A_d)=12.3, "
        "cond(J_a)=6.79)"
    )
    assert repr(out) == text
    evaluation = ControlEvaluation(out, np.array([0.5, -3.0, 1.0]))
    assert repr(evaluation) == f"ControlEvaluation({text}, x_dot=(3,) max|.| 3)"


def test_torques_are_shown_up_to_six_and_only_what_was_given():
    six = ControlOutput(np.array([1.0, 2.0, 3.0, 4.0, 5.0, -6.0]))
    assert repr(six) == ("ControlOutput(tau_a=[1, 2, 3, 4, 5, -6], status='ok', motion_residual=0)")
    seven = ControlOutput(np.arange(7.0) - 8.0)
    assert repr(seven) == "ControlOutput(tau_a=(7,) max|.| 8, status='ok', motion_residual=0)"
    # a status of one's own (a plain string, no .value) is shown as it is
    own = ControlOutput([0.5], status="mine", motion_residual=2.5)
    assert repr(own) == "ControlOutput(tau_a=[0.5], status='mine', motion_residual=2.5)"


def test_brief_of_nothing_and_of_empty_arrays():
    assert _brief(None) == "None"
    assert _brief(np.zeros((0, 3))) == "(0, 3)"
    assert _brief(np.zeros(0)) == "(0,)"
    assert _brief([-7.0]) == "(1,) max|.| 7"
    assert repr(ControlEvaluation(ControlOutput([1.0]), np.zeros(0))).endswith("x_dot=(0,))")
