"""The task every ModBot environment sets: its clock and its score, each defined once.

An episode is :data:`MAX_EPISODE_STEPS` control steps at :data:`CONTROL_FREQUENCY`:
150 steps of 0.2 s, 30 simulated seconds. Its score, the paper's fitness, is the
speed of the core's xy displacement over the episode, :func:`speed_cm_s`.
"""

from __future__ import annotations

from typing import TypeVar

import numpy as np

__all__ = [
    "CONTROL_FREQUENCY",
    "CONTROL_PERIOD",
    "EPISODE_SECONDS",
    "MAX_EPISODE_STEPS",
    "speed_cm_s",
]

#: Control steps per simulated second, Hz: the default of every ModBot environment.
CONTROL_FREQUENCY = 5.0
#: Simulated seconds of one control step at :data:`CONTROL_FREQUENCY`, s (0.2).
CONTROL_PERIOD = 1.0 / CONTROL_FREQUENCY
#: Episode length of every registered environment, control steps (30 s at 5 Hz).
MAX_EPISODE_STEPS = 150
#: Simulated seconds of a full episode at :data:`CONTROL_FREQUENCY`, s (30.0).
EPISODE_SECONDS = MAX_EPISODE_STEPS / CONTROL_FREQUENCY

Distance = TypeVar("Distance", float, np.ndarray)


def speed_cm_s(distance_m: Distance, seconds: float | np.ndarray) -> Distance:
    """Speed in cm/s of a displacement of ``distance_m`` m over ``seconds`` s.

    ``100.0 * distance_m / seconds``, in that order, for floats and numpy arrays alike
    (they broadcast). The study database's view ``evaluation_speeds`` computes the same
    in SQL, for readers of the file without Python.
    """
    return 100.0 * distance_m / seconds
