"""The spring-damper wall's force, by hand (mutation testing, docs/testing.md)."""

from __future__ import annotations

import numpy as np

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
