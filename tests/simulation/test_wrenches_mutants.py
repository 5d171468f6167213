"""The spring-damper wall's force, by hand (mutation testing, docs/testing.md)."""

from __future__ import annotations

import numpy as np
import pytest

from pcontrol import InvalidInputError
from pcontrol.simulation.wrenches import FrameMotion, SpringDamperWall


def _motion(position, velocity):
    z = np.zeros(3)
    return FrameMotion(0.0, np.asarray(position), np.eye(3), np.asarray(velocity), z, z, z)


def test_the_wall_pushes_with_its_spring_minus_its_damping():
    wall = SpringDamperWall([0.0, 0.0, 1.0], [0.0, 0.0, 2.0], stiffness=100.0, damping=10.0)
    # 0.01 m deep, moving into the wall at 0.05 m/s: push = 100 * 0.01 + 10 * 0.05 = 1.5 N
    np.testing.assert_allclose(
        wall(_motion([0.0, 0.0, 0.99], [0.0, 0.0, -0.05])), [0, 0, 1.5, 0, 0, 0], atol=1e-15
    )
    # moving out at 0.05 m/s: 1 - 0.5 = 0.5 N; faster out: no pull (a contact only pushes)
    np.testing.assert_allclose(
        wall(_motion([0.0, 0.0, 0.99], [0.0, 0.0, 0.05])), [0, 0, 0.5, 0, 0, 0], atol=1e-15
    )
    assert not wall(_motion([0.0, 0.0, 0.99], [0.0, 0.0, 0.2])).any()
    assert not wall(_motion([0.0, 0.0, 1.01], [0.0, 0.0, -0.2])).any()  # outside


def test_the_walls_options_are_checked():
    soft = SpringDamperWall([0.0, 0.0, 0.0], [3.0, 0.0, 4.0], stiffness=0.5)
    np.testing.assert_allclose(soft.normal, [0.6, 0.0, 0.8], atol=1e-15)
    assert (soft.stiffness, soft.damping) == (0.5, 0.0)
    with pytest.raises(InvalidInputError, match="normal must not be zero") as info:
        SpringDamperWall([0.0, 0.0, 0.0], [0.0, 0.0, 0.0], 1.0)
    assert (info.value.name, info.value.expected) == ("normal", "|n| > 0")
    np.testing.assert_array_equal(info.value.received, np.zeros(3))
    for kwargs, name in (
        (dict(stiffness=-1.0), "stiffness"),
        (dict(stiffness=1.0, damping=-1.0), "damping"),
    ):
        with pytest.raises(InvalidInputError) as info:
            SpringDamperWall([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], **kwargs)
        assert info.value.name == name


def test_the_wall_does_nothing_on_its_surface():
    """Depth exactly 0 is not inside (d > 0): no damping force, even moving in."""
    wall = SpringDamperWall([0.0, 0.0, 1.0], [0.0, 0.0, 1.0], stiffness=100.0, damping=10.0)
    motion = _motion([0.5, 0.0, 1.0], [0.0, 0.0, -0.2])
    assert wall.depth(motion.position) == 0.0
    assert not wall(motion).any()
