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

__all__ = [
    "CAMERA_KEYS",
    "MAX_FRAME_SIZE",
    "MAX_FRAME_SKIP",
    "MAX_RESET_NOISE",
    "MAX_TIMESTEP",
    "MAX_VALUES",
    "MIN_TIMESTEP",
    "frame_skip",
    "validate_env_kwargs",
]

#: The smallest time step accepted, s: 0.2 s of control is then 200 000 MuJoCo steps.
#: Smaller ones (1e-300) only make the control period an absurd number of steps.
MIN_TIMESTEP = 1e-6
#: The largest time step accepted, s: one default control period.
MAX_TIMESTEP = 0.2
#: The most MuJoCo steps one control step may take: the default control period (0.2 s)
#: at :data:`MIN_TIMESTEP`. It bounds the wall time of one ``step()``, which a low
#: ``control_frequency`` would otherwise make unbounded (0.001 Hz at 2 ms: 500 000 MuJoCo
#: steps, 34 s for one step of the spider).
MAX_FRAME_SKIP = 200_000
#: The widest start noise on the hinge angles, rad: a full turn. A wider one adds no
#: pose a turn does not reach, and 1e308 overflowed numpy's sampler at ``reset()``.
MAX_RESET_NOISE = 2 * math.pi
#: The largest value of each physical argument, and its unit. Generous on purpose (the
#: presets' largest are 5 N·m/rad, 1 N·s/m, 0.002 kg·m², 1000 kg/m³): they are there
#: so that a typo (1e308) fails here instead of overflowing MuJoCo. The model's fields
#: (:class:`~modbot_gym.physics.Physics`) are held to the same bounds.
MAX_VALUES: dict[str, tuple[float, str]] = {
    "kp": (1e6, "N·m/rad"),
    "kv": (1e6, "N·m·s/rad"),
    "armature": (1e6, "kg·m²"),
    "torque_limit": (1e6, "N·m"),
    "damping": (1e6, "N·m·s/rad"),
    "stiffness": (1e6, "N·m/rad"),
    "root_stiffness": (1e6, "N/m"),
    "root_damping": (1e6, "N·s/m"),
    "core_density": (1e6, "kg/m³"),
}
#: The largest rendered frame side, px.
MAX_FRAME_SIZE = 8192
#: The free camera's settings ``default_camera_config`` may give, and what each is:
#: ``"number"`` a finite real (``distance`` > 0, m; ``azimuth``, ``elevation``, degrees),
#: ``"point"`` three finite reals (m), ``"index"`` an integer >= -1 (a body of the model).
CAMERA_KEYS = {
    "distance": "number",
    "azimuth": "number",
    "elevation": "number",
    "lookat": "point",
    "trackbodyid": "index",
}
#: The largest |value| of a camera's angle or coordinate, degrees or m.
_MAX_CAMERA_VALUE = 1e6


def _is_real(value: Any) -> bool:
    return isinstance(value, Real) and not isinstance(value, bool | np.bool_)


def _number(
    name: str,
    value: Any,
    *,
    low: float,
    low_open: bool,
    optional: bool = False,
    infinite: bool = False,
    high: float | None = None,
    unit: str = "",
):
    """A finite real number (not a bool, not a string) above ``low`` and at most ``high``
    (by default that of :data:`MAX_VALUES`, if it names one); ``infinite`` also admits
    +inf (a limit that is none)."""
    if value is None and optional:
        return
    if not _is_real(value):
        raise TypeError(f"{name} must be a number, got {value!r} ({type(value).__name__})")
    if infinite and value == math.inf:
        return
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value!r}")
    if high is None and name in MAX_VALUES:
        high, unit = MAX_VALUES[name]
    if value < low or (low_open and value == low) or (high is not None and value > high):
        if high is None:
            range_ = f"{'>' if low_open else '>='} {low}"
        else:
            range_ = f"in {'(' if low_open else '['}{low}, {high:g}]"
        raise ValueError(f"{name} must be {range_}{' ' + unit if unit else ''}, got {value!r}")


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
    camera_name: Any,
    camera_id: Any,
    default_camera_config: Any,
) -> None:
    """Check the environment's arguments (the body and render mode are checked where used,
    as are what needs the resolved time step, :func:`frame_skip`, and what needs the
    model: ``camera_id`` below the model's cameras).

    Raises:
        TypeError: an argument of the wrong type, named.
        ValueError: an argument out of its range, named.
    """
    _check_integration(physics, timestep, integrator, control_frequency)
    _check_model(
        kp=kp,
        kv=kv,
        damping=damping,
        armature=armature,
        torque_limit=torque_limit,
        stiffness=stiffness,
        root_stiffness=root_stiffness,
        root_damping=root_damping,
        core_density=core_density,
        self_collision=self_collision,
    )
    _number(
        "reset_noise_scale",
        reset_noise_scale,
        low=0.0,
        low_open=False,
        high=MAX_RESET_NOISE,
        unit="rad",
    )
    _check_frames(width, height, camera_name, camera_id)
    _camera_config(default_camera_config)


def _check_integration(
    physics: Any, timestep: Any, integrator: Any, control_frequency: Any
) -> None:
    """The preset (a name or a :class:`~modbot_gym.physics.Physics`), the overrides of its
    integration, and the control frequency."""
    from modbot_gym.physics import Physics  # here: physics imports this module

    if not isinstance(physics, str | Physics):
        raise TypeError(f"physics must be a preset name or a Physics, got {physics!r}")
    _number(
        "timestep",
        timestep,
        low=MIN_TIMESTEP,
        low_open=False,
        optional=True,
        high=MAX_TIMESTEP,
        unit="s",
    )
    if integrator is not None and not isinstance(integrator, str):
        raise TypeError(f"integrator must be a name such as 'rk4', got {integrator!r}")
    _number("control_frequency", control_frequency, low=0.0, low_open=True)


def _check_model(
    *,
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
) -> None:
    """The servos' gains, the overrides of the preset's model fields, and self-collision."""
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


def _check_frames(width: Any, height: Any, camera_name: Any, camera_id: Any) -> None:
    """The rendered frames' size and the camera, by name or index (not both)."""
    for name, value in (("width", width), ("height", height)):
        if isinstance(value, bool | np.bool_) or not isinstance(value, int | np.integer):
            raise TypeError(f"{name} must be an integer number of pixels, got {value!r}")
        if not 1 <= value <= MAX_FRAME_SIZE:
            raise ValueError(f"{name} must be in [1, {MAX_FRAME_SIZE}] px, got {value}")
    if camera_name is not None and not isinstance(camera_name, str):
        raise TypeError(f"camera_name must be a camera's name, got {camera_name!r}")
    if camera_id is not None:
        if isinstance(camera_id, bool | np.bool_) or not isinstance(camera_id, int | np.integer):
            raise TypeError(f"camera_id must be an integer, got {camera_id!r}")
        if camera_id < -1:
            raise ValueError(f"camera_id must be >= -1 (-1: the free camera), got {camera_id}")
    if camera_name is not None and camera_id is not None:
        raise ValueError("give camera_name or camera_id, not both")


def _camera_config(config: Any) -> None:
    """The free camera's settings: the keys of :data:`CAMERA_KEYS`, each of its kind."""
    name = "default_camera_config"
    if config is None:
        return
    if not isinstance(config, dict):
        raise TypeError(
            f"{name} must be a dict of {', '.join(CAMERA_KEYS)}, got {config!r} "
            f"({type(config).__name__})"
        )
    for key, value in config.items():
        if key not in CAMERA_KEYS:
            raise ValueError(
                f"{name} must have keys among {', '.join(CAMERA_KEYS)}: MjvCamera has no {key!r}"
            )
        where, kind = f"{name}[{key!r}]", CAMERA_KEYS[key]
        if kind == "index":
            if isinstance(value, bool | np.bool_) or not isinstance(value, int | np.integer):
                raise TypeError(f"{where} must be an integer body id, got {value!r}")
            if value < -1:
                raise ValueError(f"{where} must be >= -1, got {value!r}")
        elif kind == "point":
            if not (
                isinstance(value, list | tuple | np.ndarray)
                and len(value) == 3
                and all(_is_real(v) for v in value)
            ):
                raise TypeError(f"{where} must be three numbers (x, y, z), m, got {value!r}")
            for v in value:
                _number(where, v, low=-_MAX_CAMERA_VALUE, low_open=False, high=_MAX_CAMERA_VALUE)
        elif key == "distance":
            _number(where, value, low=0.0, low_open=True, high=_MAX_CAMERA_VALUE, unit="m")
        else:
            _number(where, value, low=-_MAX_CAMERA_VALUE, low_open=False, high=_MAX_CAMERA_VALUE)


def frame_skip(control_frequency: float, timestep: float) -> int:
    """The MuJoCo steps of one control step: a whole number, at most :data:`MAX_FRAME_SKIP`.

    Args:
        control_frequency: control steps per simulated second, Hz (checked by
            :func:`validate_env_kwargs`).
        timestep: the resolved MuJoCo time step, s.

    Returns:
        The number of time steps in the control period.

    Raises:
        ValueError: a control period of more than :data:`MAX_FRAME_SKIP` time steps
            (naming ``control_frequency``), or not a whole number of them.
    """
    period = 1.0 / control_frequency
    skip = round(period / timestep)
    if skip > MAX_FRAME_SKIP:
        lowest = 1.0 / (MAX_FRAME_SKIP * timestep)
        raise ValueError(
            f"control_frequency must be >= {lowest:g} Hz at a time step of "
            f"{timestep} s (one control step at most MAX_FRAME_SKIP = "
            f"{MAX_FRAME_SKIP} MuJoCo steps), got {control_frequency!r} Hz"
        )
    if skip < 1 or abs(skip * timestep - period) > 1e-9:
        raise ValueError(
            f"the control period {period} s is not a whole number of time steps of {timestep} s"
        )
    return skip
