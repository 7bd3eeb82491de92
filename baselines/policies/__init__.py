"""SB3 policies of the paper's controllers: black-box (CPG, ANN, MLP) and the DRL actor-critic."""

from baselines.policies.blackbox import AnnPolicy, BlackBoxPolicy, CpgPolicy, MlpPolicy

__all__ = ["AnnPolicy", "BlackBoxPolicy", "CpgPolicy", "MlpPolicy"]
