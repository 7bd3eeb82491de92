"""The paper's baselines: controllers, optimisers and the SB3 algorithms that join them.

from baselines import RevDE, CMAES, evaluate
model = RevDE("CpgPolicy", gym.make("ModBot-Spider-v0")).learn(150_000)
venv = make_vec_env("spider", 10, seed=0)  # SB3's make_vec_env: all 10 in one MuJoCo batch
score = evaluate(model, "ModBot-Spider-v0")  # its mean speed over 20 perturbed starts
"""

import modbot_gym  # noqa: F401  (first: it picks a headless OpenGL back end before mujoco loads)
from baselines.cmaes import CMAES
from baselines.revde import RevDE
from baselines.scoring import Score, evaluate
from baselines.vec_env import ModBotVecEnv, make_vec_env

__all__ = ["CMAES", "ModBotVecEnv", "RevDE", "Score", "evaluate", "make_vec_env"]
