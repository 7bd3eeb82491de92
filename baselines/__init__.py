"""The paper's baselines: controllers, optimisers and the SB3 algorithms that join them.

from baselines import RevDE, CMAES
model = RevDE("CpgPolicy", gym.make("ModBot-Spider-v0")).learn(150_000)
"""

import modbot_gym  # noqa: F401  (first: it picks a headless OpenGL back end before mujoco loads)
from baselines.cmaes import CMAES
from baselines.revde import RevDE

__all__ = ["CMAES", "RevDE"]
