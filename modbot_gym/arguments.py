"""The checks of :class:`~modbot_gym.env.ModBotEnv`'s keyword arguments, made first.

Every argument is checked before anything is built, so that a mistaken one fails at
construction with a ``TypeError`` (wrong type) or ``ValueError`` (wrong value) naming
it, rather than later inside MuJoCo or numpy (``kp='5'``), or not at all (``kp=nan``,
a negative damping, ``self_collision='no'``, which a string's truth would turn on).
"""

from __future__ import annotations

import math
from numbers import Real
from typing import Any

import numpy as np

__all__ = ["MAX_FRAME_SIZE", "MIN_TIMESTEP", "validate_env_kwargs"]

#: The smallest time step accepted, s: 0.2 s of control is then 200 000 MuJoCo steps.
#: Smaller ones (1e-300) only make the control period an absurd number of steps.
MIN_TIMESTEP = 1e-6
#: The largest rendered frame side, px.
MAX_FRAME_SIZE = 8192


def _number(
    name: str,
    value: Any,
    *,
    low: float,
    low_open: bool,
    optional: bool = False,
    infinite: bool = False,
):
    """A finite real number (not a bool, not a string) above ``low``; ``infinite`` also
    admits +inf (a limit that is none)."""
    if value is None and optional:
        return
    if isinstance(value, bool | np.bool_) or not isinstance(value, Real):
        raise TypeError(f"{name} must be a number, got {value!r} ({type(value).__name__})")
    if not (math.isfinite(value) or (infinite and value == math.inf)):
        raise ValueError(f"{name} must be finite, got {value!r}")
    if value < low or (low_open and value == low):
        raise ValueError(f"{name} must be {'>' if low_open else '>='} {low}, got {value!r}")


def validate_env_kwargs(
    *,
    physics: Any,
    timestep: Any,
    integrator: Any,
    control_frequency: Any,
    kp: Any,
    kv: Any,
    damping: Any,
    armature: Any,
    torque_limit: Any,
    stiffness: Any,
    root_stiffness: Any,
    root_damping: Any,
    core_density: Any,
    self_collision: Any,
    reset_noise_scale: Any,
    width: Any,
    height: Any,
) -> None:
    """Check the environment's arguments (the body and render mode are checked where used).

    Raises:
        TypeError: an argument of the wrong type, named.
        ValueError: an argument out of its range, named.
    """
    from modbot_gym.model import Physics  # here: model imports MuJoCo

    if not isinstance(physics, str | Physics):
        raise TypeError(f"physics must be a preset name or a Physics, got {physics!r}")
    _number("timestep", timestep, low=MIN_TIMESTEP, low_open=False, optional=True)
    if integrator is not None and not isinstance(integrator, str):
        raise TypeError(f"integrator must be a name such as 'rk4', got {integrator!r}")
    _number("control_frequency", control_frequency, low=0.0, low_open=True)
    _number("kp", kp, low=0.0, low_open=True)
    _number("kv", kv, low=0.0, low_open=False)
    # None: the preset's model; math.inf: no torque limit
    for name, value in (
        ("damping", damping),
        ("armature", armature),
        ("stiffness", stiffness),
        ("root_stiffness", root_stiffness),
        ("root_damping", root_damping),
    ):
        _number(name, value, low=0.0, low_open=False, optional=True)
    _number("core_density", core_density, low=0.0, low_open=True, optional=True)
    _number("torque_limit", torque_limit, low=0.0, low_open=True, optional=True, infinite=True)
    if not isinstance(self_collision, bool | np.bool_):
        raise TypeError(f"self_collision must be True or False, got {self_collision!r}")
    _number("reset_noise_scale", reset_noise_scale, low=0.0, low_open=False)
    for name, value in (("width", width), ("height", height)):
        if isinstance(value, bool | np.bool_) or not isinstance(value, int | np.integer):
            raise TypeError(f"{name} must be an integer number of pixels, got {value!r}")
        if not 1 <= value <= MAX_FRAME_SIZE:
            raise ValueError(f"{name} must be in [1, {MAX_FRAME_SIZE}] px, got {value}")
