"""The paper's baselines: controllers, optimisers and the SB3 algorithms that join them.

from baselines import RevDE, CMAES, evaluate
model = RevDE("CpgPolicy", gym.make("ModBot-Spider-v0")).learn(150_000)
venv = make_vec_env("spider", 10, seed=0)  # SB3's make_vec_env: all 10 in one MuJoCo batch
score = evaluate(model, "ModBot-Spider-v0")  # its mean speed over 20 perturbed starts

The names below are imported when first used, so that ``import baselines`` (and a
command's ``--help``) loads neither torch nor Stable-Baselines3.
"""

import importlib
from typing import Any

import modbot_gym  # noqa: F401  (first: it picks a headless OpenGL back end before mujoco loads)

#: Each name of the package -> the module that defines it.
_MODULES = {
    "CMAES": "baselines.cmaes",
    "ModBotVecEnv": "baselines.vec_env",
    "RevDE": "baselines.revde",
    "Score": "baselines.scoring",
    "evaluate": "baselines.scoring",
    "make_vec_env": "baselines.vec_env",
}

__all__ = ["CMAES", "ModBotVecEnv", "RevDE", "Score", "evaluate", "make_vec_env"]


def __getattr__(name: str) -> Any:
    if name in _MODULES:
        value = getattr(importlib.import_module(_MODULES[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})
