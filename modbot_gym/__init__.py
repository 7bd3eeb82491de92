"""modbot-gym: the modular robots of a controller-comparison study as Gymnasium environments.

``import modbot_gym`` registers ``ModBot-<Name>-v0`` for the 20 robots of the suite
(:data:`SUITE`) and ``ModBot-v0``, which takes any body: ``gym.make("ModBot-v0",
body="C[F:H0-B0,Bk:H0-B0]")``. Every one truncates at :data:`MAX_EPISODE_STEPS` = 150
control steps (30 s at 5 Hz), and ``gym.make_vec`` of any of them gives
:class:`~modbot_gym.vector.ModBotVectorEnv`, all environments stepped in one MuJoCo
batch. The task's constants and its score, :func:`speed_cm_s`, are in
:mod:`modbot_gym.task`; the 20 bodies are package data (``modbot_gym/bodies``, read by
:func:`load_suite`). This package imports nothing of ``baselines`` or ``zoo``.
"""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

from modbot_gym import _opengl  # noqa: F401  (first: picks the OpenGL back end before mujoco)
from modbot_gym.body import Body, BodySpecError, Module, brick, core, hinge
from modbot_gym.env import ModBotEnv
from modbot_gym.model import build_model, build_spec
from modbot_gym.physics import PHYSICS_PRESETS, Physics
from modbot_gym.suites import SUITE_DIR, load_suite, register_suite
from modbot_gym.task import (
    CONTROL_FREQUENCY,
    EPISODE_SECONDS,
    MAX_EPISODE_STEPS,
    speed_cm_s,
)

__all__ = [
    "CONTROL_FREQUENCY",
    "EPISODE_SECONDS",
    "MAX_EPISODE_STEPS",
    "PHYSICS_PRESETS",
    "SUITE",
    "SUITE_DIR",
    "Body",
    "BodySpecError",
    "ModBotEnv",
    "Module",
    "Physics",
    "brick",
    "build_model",
    "build_spec",
    "core",
    "env_id",
    "hinge",
    "load_suite",
    "register_suite",
    "speed_cm_s",
]
__version__ = "0.1.0"

#: What ``gym.make_vec`` builds for every ModBot id: all environments in one MuJoCo batch.
VECTOR_ENTRY_POINT = "modbot_gym.vector:ModBotVectorEnv"
#: The bodies of the paper's suite: name -> one-line spec.
SUITE_SPECS: dict[str, str] = load_suite()
#: The names of the 20 robots of the paper's suite, in alphabetical order.
SUITE: tuple[str, ...] = tuple(SUITE_SPECS)


def env_id(name: str, prefix: str = "ModBot") -> str:
    """The Gymnasium id of a suite body: ``env_id("gecko") == "ModBot-Gecko-v0"``."""
    return f"{prefix}-{name.capitalize()}-v0"


def _register_all() -> None:
    entry = "modbot_gym.env:ModBotEnv"
    if "ModBot-v0" not in registry:
        register(
            id="ModBot-v0",
            entry_point=entry,
            vector_entry_point=VECTOR_ENTRY_POINT,
            max_episode_steps=MAX_EPISODE_STEPS,
        )
    for name, spec in SUITE_SPECS.items():
        if env_id(name) not in registry:
            register(
                id=env_id(name),
                entry_point=entry,
                vector_entry_point=VECTOR_ENTRY_POINT,
                max_episode_steps=MAX_EPISODE_STEPS,
                kwargs={"body": spec},
            )


_register_all()
