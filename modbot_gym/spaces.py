"""The environment's spaces, its observation and its info: what every form of it shares.

:class:`~modbot_gym.env.ModBotEnv`, the vector environment
(:class:`~modbot_gym.vector.ModBotVectorEnv`), the batched evaluator and the
black-box algorithms' replays all build their spaces, observations and infos here, one
environment or a batch of them alike: :func:`action_space` and
:func:`observation_space`, :func:`observation` (its parts named by
:func:`observation_structure`, read back by :func:`split_observation`), and
:func:`step_info`. Every name is importable from :mod:`modbot_gym.env` too, where the
observation's and the info's functions were first.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces

from modbot_gym.task import speed_cm_s

__all__ = [
    "action_space",
    "observation",
    "observation_size",
    "observation_space",
    "observation_structure",
    "split_observation",
    "step_info",
]


def action_space(num_hinges: int) -> spaces.Box:
    """``Box(-1, 1, (N,), float32)``: one target angle per hinge, rad, in action order."""
    return spaces.Box(-1.0, 1.0, shape=(num_hinges,), dtype=np.float32)


def observation_space(num_hinges: int) -> spaces.Box:
    """``Box(-high, high, (3N + 4,), float64)``, ``high`` pi for the angles, 1 for the quaternion.

    Hinge angles stay within their +-60 degree range (soft limits: bounded by pi here),
    and a unit quaternion within [-1, 1].
    """
    high = np.concatenate([np.full(3 * num_hinges, np.pi), np.ones(4)])
    return spaces.Box(-high, high, dtype=np.float64)


def observation_structure(num_hinges: int) -> dict[str, int]:
    """The parts of the observation of a body of ``num_hinges`` hinges, and their sizes.

    In order, as Gymnasium's MuJoCo environments give them (``env.observation_structure``):
    the hinge angles now, one and two control steps ago (``num_hinges`` each, in action
    order), then the core's orientation quaternion (w, x, y, z).
    """
    return {
        "hinge_angles": num_hinges,
        "hinge_angles_1_step_ago": num_hinges,
        "hinge_angles_2_steps_ago": num_hinges,
        "core_quaternion": 4,
    }


def observation_size(num_hinges: int) -> int:
    """``3N + 4``: the length of the observation of a body of ``num_hinges`` hinges."""
    return sum(observation_structure(num_hinges).values())


def split_observation(obs: Any, num_hinges: int) -> tuple[Any, Any]:
    """The hinge-angle history ``(..., 3N)`` and the core quaternion ``(..., 4)`` of ``obs``.

    Views of ``obs`` (numpy arrays and torch tensors alike), ``(..., 3N + 4)``: how the
    controllers and policies read the observation that :func:`observation` builds.
    """
    angles = 3 * num_hinges
    return obs[..., :angles], obs[..., angles : angles + 4]


def observation(history: np.ndarray, quaternion: np.ndarray) -> np.ndarray:
    """The observation of :class:`ModBotEnv`, for one environment or a batch of them.

    The one place the layout is built (:func:`observation_structure` names its parts,
    :func:`split_observation` reads them back); the environment, the vector
    environments and the batched evaluator all build their observations here.

    Args:
        history: (..., 3, N) hinge angles, rad: now, one and two control steps ago.
        quaternion: (..., 4) the core's orientation (w, x, y, z).

    Returns:
        (..., 3N + 4) float64: the three rows of ``history``, then ``quaternion``,
        clipped to the observation space (angles to +-pi, the quaternion to +-1): the
        joint limits are soft, and a coarse step (implicitfast at 0.05 s) has carried a
        hinge past pi.
    """
    flat = np.clip(history.reshape(*history.shape[:-2], -1), -np.pi, np.pi)
    return np.concatenate([flat, np.clip(quaternion, -1.0, 1.0)], axis=-1)


def step_info(
    xy: np.ndarray, velocity: np.ndarray, distance: Any, time: Any, diverged: Any
) -> dict[str, Any]:
    """The info of :class:`ModBotEnv`'s ``reset`` and ``step``, for one environment or a batch.

    The one place the info is written: the environment, the vector environment and the
    black-box algorithms' replay of a batched generation for SB3's callbacks all build
    it here.

    Args:
        xy: (..., 2) the core's xy position, m.
        velocity: (..., 2) the core's xy velocity over the last control step, m/s.
        distance: (...) the core's xy distance from its start point, m (0 once diverged).
        time: (...) simulated seconds since the reset; ``speed_cm_s`` is 0 at 0 s.
        diverged: (...) whether the simulation blew up during the last control step.

    Returns:
        ``x_position``, ``y_position``, ``x_velocity``, ``y_velocity``,
        ``distance_from_origin``, ``speed_cm_s`` (:func:`~modbot_gym.task.speed_cm_s`)
        and ``diverged``: Python floats and a bool for one environment, else new arrays.
    """
    xy, velocity = np.asarray(xy, dtype=np.float64), np.asarray(velocity, dtype=np.float64)
    distance, time = np.asarray(distance, dtype=np.float64), np.asarray(time, dtype=np.float64)
    started = time > 0
    speed = np.where(started, speed_cm_s(distance, np.where(started, time, 1.0)), 0.0)
    info = {
        "x_position": xy[..., 0],
        "y_position": xy[..., 1],
        "x_velocity": velocity[..., 0],
        "y_velocity": velocity[..., 1],
        "distance_from_origin": distance,
        "speed_cm_s": speed,
        "diverged": np.asarray(diverged, dtype=bool),
    }
    if distance.ndim == 0:
        return {key: value.item() for key, value in info.items()}
    return {key: value.copy() for key, value in info.items()}
