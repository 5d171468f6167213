"""Measurement faults between the plant and the controller: noise, lost and late samples.

Imports: numpy, :mod:`pcontrol.errors`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InvalidInputError

__all__ = ["Faults", "Sensor"]


@dataclass(frozen=True)
class Faults:
    """Measurement faults the simulator injects between the plant and the controller.

    Attributes:
        position_noise: Standard deviation of white noise on every joint position
            [rad or m] (the measured q then leaves the closure manifold slightly).
        velocity_noise: Standard deviation on every joint velocity [rad/s or m/s].
        force_noise: Standard deviation on every closure force [N].
        drop_probability: Probability that a sample is lost: the controller then gets the
            last delivered (q, v) again and no force (``None``).
        delay_steps: Measurements arrive this many control periods late (stale).
        seed: Seed of the fault generator.
    """

    position_noise: float = 0.0
    velocity_noise: float = 0.0
    force_noise: float = 0.0
    drop_probability: float = 0.0
    delay_steps: int = 0
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("position_noise", "velocity_noise", "force_noise"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0):
                raise InvalidInputError(
                    f"{name} must be >= 0, got {value}", name=name, expected=">= 0", received=value
                )
        if not 0 <= self.drop_probability < 1:
            raise InvalidInputError(
                f"drop_probability must be in [0, 1), got {self.drop_probability}",
                name="drop_probability",
                expected="[0, 1)",
                received=self.drop_probability,
            )
        if int(self.delay_steps) != self.delay_steps or self.delay_steps < 0:
            raise InvalidInputError(
                f"delay_steps must be an integer >= 0, got {self.delay_steps}",
                name="delay_steps",
                expected="integer >= 0",
                received=self.delay_steps,
            )


class Sensor:
    """Delivers (q, v, force) to the controller through the faults (internal)."""

    def __init__(self, faults: Faults | None) -> None:
        self.faults = faults or Faults()
        self.rng = np.random.default_rng(self.faults.seed)
        self.queue: list[tuple[np.ndarray, np.ndarray, np.ndarray | None]] = []
        self.last: tuple[np.ndarray, np.ndarray, np.ndarray | None] | None = None
        self.dropped = 0

    def __call__(self, q, v, force):
        """The measurement the controller receives for the plant's (q, v, force)."""
        f = self.faults
        if f.position_noise:
            q = q + f.position_noise * self.rng.standard_normal(q.shape)
        if f.velocity_noise:
            v = v + f.velocity_noise * self.rng.standard_normal(v.shape)
        if f.force_noise and force is not None:
            force = force + f.force_noise * self.rng.standard_normal(force.shape)
        self.queue.append((q, v, force))
        sample = self.queue.pop(0) if len(self.queue) > f.delay_steps else self.queue[0]
        if self.last is not None and f.drop_probability and self.rng.random() < f.drop_probability:
            self.dropped += 1
            return self.last[0], self.last[1], None
        self.last = sample
        return sample
