"""Open-loop periodic gaits: one sine wave per hinge, sampled at the control steps.

The convergence benchmark's aggressive controller family (``benchmarks/convergence.py``):
a learned gait is often far more violent than a random CPG (whose small weights give
slow, small swings), so an integration must also hold gaits that swing every hinge by up
to its whole range at walking frequencies. The target of hinge ``i`` at control step
``t`` is::

    a_i * sin(2 pi f t dt + phi_i)      rad, held for the control period dt

with one frequency ``f`` per gait. Flat parameter vector, ``1 + 2N`` values: ``f`` (Hz),
then the amplitudes ``a_0 .. a_{N-1}`` (rad), then the phases ``phi_0 .. phi_{N-1}``
(rad). :meth:`PeriodicController.sample_initial_population` draws ``f`` from U(0.4, 1.6)
Hz, each ``a_i`` from U(0.25, 1) rad (1 rad is the action bound; the joint range is
1.047 rad) and each ``phi_i`` from U(0, 2 pi): at 5 Hz control a wave of 1.6 Hz jumps
by up to 1.8 rad between two targets, which is what makes these gaits hard to integrate.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Literal

import numpy as np

from baselines.controllers.cpg import check_params
from modbot_gym.task import CONTROL_PERIOD

if TYPE_CHECKING:
    from modbot_gym.body import Body

__all__ = ["PeriodicController"]

#: The ranges :meth:`PeriodicController.sample_initial_population` draws from.
FREQUENCY_HZ = (0.4, 1.6)
AMPLITUDE_RAD = (0.25, 1.0)


class PeriodicController:
    """One sine wave per hinge at a common frequency, open loop (``open_loop = True``).

    Args:
        num_hinges: ``N``, the hinges driven, in hinge order.
        control_period: seconds between two targets (0.2 s = 5 Hz).
    """

    open_loop: Literal[True] = True

    def __init__(self, num_hinges: int, control_period: float = CONTROL_PERIOD):
        if num_hinges < 1:
            raise ValueError(f"a periodic gait needs at least one hinge, got {num_hinges}")
        if not control_period > 0:
            raise ValueError(f"control_period must be > 0 s, got {control_period}")
        self.num_hinges = int(num_hinges)
        self.control_period = float(control_period)

    @classmethod
    def from_body(cls, body: Body, **kwargs) -> PeriodicController:
        """The periodic gaits of a body's hinges; ``kwargs`` go to the constructor."""
        return cls(body.num_hinges, **kwargs)

    @property
    def num_params(self) -> int:
        """``1 + 2N``: the frequency, the amplitudes, the phases."""
        return 1 + 2 * self.num_hinges

    def targets(self, params: np.ndarray, num_steps: int) -> np.ndarray:
        """Target angles (rad), ``(num_steps, N)`` or ``(B, num_steps, N)``."""
        params = check_params(params, self.num_params)
        n = self.num_hinges
        frequency = params[..., :1, None]  # (..., 1, 1)
        amplitude = params[..., None, 1 : 1 + n]  # (..., 1, N)
        phase = params[..., None, 1 + n :]
        time = (np.arange(num_steps) * self.control_period)[:, None]  # (T, 1)
        return amplitude * np.sin(2 * math.pi * frequency * time + phase)

    def sample_initial_population(self, rng: np.random.Generator, size: int) -> np.ndarray:
        """``(size, 1 + 2N)`` gaits drawn from the ranges of the module docstring."""
        n = self.num_hinges
        return np.concatenate(
            [
                rng.uniform(*FREQUENCY_HZ, (size, 1)),
                rng.uniform(*AMPLITUDE_RAD, (size, n)),
                rng.uniform(0.0, 2 * math.pi, (size, n)),
            ],
            axis=1,
        )
