"""How a plant's failure ends a run, at the magnitude bound (mutation testing,
docs/testing.md). Oracle: plant_failure's documented contract."""

from __future__ import annotations

import numpy as np

from pcontrol.simulation.termination import Termination, plant_failure
from pcontrol.validation import MAX_MAGNITUDE


def test_a_state_at_exactly_the_bound_is_finite():
    """non_finite is for entries *beyond* MAX_MAGNITUDE: one at it is a plant error."""
    state = [np.array([MAX_MAGNITUDE, -MAX_MAGNITUDE]), np.zeros(2)]
    stop = plant_failure(ValueError("x"), state, 0.5)
    assert (stop.reason, stop.error) == ("plant_error", "ValueError")
    beyond = [np.array([np.nextafter(MAX_MAGNITUDE, np.inf)]), np.zeros(2)]
    assert plant_failure(ValueError("x"), beyond, 0.5).reason == "non_finite"


def test_a_termination_reads_as_its_reason_time_and_message():
    assert str(Termination()) == "completed"
    assert str(Termination("plant_error", "boom", 0.123456)) == "plant_error at t = 0.1235 s: boom"
    assert str(Termination("controller_error", "bad", None)) == "controller_error: bad"
