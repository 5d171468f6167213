"""The force law's desired force, checked at every call (mutation testing,
docs/testing.md)."""

from __future__ import annotations

import numpy as np
import pytest

from pcontrol import ForceLaw, InvalidInputError


def test_a_desired_force_function_is_checked_at_each_call():
    law = ForceLaw(desired=lambda t: np.full(4, t))
    np.testing.assert_array_equal(law.desired_at(2.0, 4), np.full(4, 2.0))
    assert law.rho == 1e4  # with a desired force: DEFAULT_FORCE_WEIGHT
    for bad in (1e151, np.nan):
        with pytest.raises(InvalidInputError) as info:
            law.desired_at(bad, 4)
        assert info.value.name == "desired"
    with pytest.raises(InvalidInputError) as info:
        law.desired_at(0.0, 3)
    assert info.value.name == "desired"
    np.testing.assert_array_equal(ForceLaw().desired_at(1.0, 2), np.zeros(2))
    assert ForceLaw().rho == 0.0
