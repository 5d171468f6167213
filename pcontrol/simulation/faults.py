"""Measurement faults between the plant and the controller: noise, lost and late samples.

Imports: numpy, :mod:`pcontrol.errors`, :mod:`pcontrol.validation`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InvalidInputError
from ..validation import LARGEST, as_integer, as_scalar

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
        delay_steps: Measurements arrive this many control periods late (stale), an
            integer >= 0.
        seed: Seed of the fault generator, an integer in [0, 2^63).

    Raises:
        InvalidInputError: Values that are not real (or integers), negative, non-finite,
            beyond 1e150, or a drop probability outside [0, 1).
    """

    position_noise: float = 0.0
    velocity_noise: float = 0.0
    force_noise: float = 0.0
    drop_probability: float = 0.0
    delay_steps: int = 0
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("position_noise", "velocity_noise", "force_noise"):
            value = as_scalar(getattr(self, name), name, minimum=0.0, maximum=LARGEST)
            object.__setattr__(self, name, value)
        drop = as_scalar(self.drop_probability, "drop_probability", minimum=0.0)
        if not drop < 1.0:
            raise InvalidInputError(
                f"drop_probability must be in [0, 1), got {drop}",
                name="drop_probability",
                expected="[0, 1)",
                received=drop,
            )
        object.__setattr__(self, "drop_probability", drop)
        object.__setattr__(
            self,
            "delay_steps",
            as_integer(self.delay_steps, "delay_steps", minimum=0, maximum=10**8),
        )
        object.__setattr__(
            self, "seed", as_integer(self.seed, "seed", minimum=0, maximum=2**63 - 1)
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
