"""CMA-ES as a Stable-Baselines3 algorithm: ``CMAES("AnnPolicy", env).learn(150_000)``."""

from __future__ import annotations

from typing import Any

import numpy as np

from baselines.black_box import BlackBoxAlgorithm
from baselines.optimisers import CMAESOptimiser

__all__ = ["CMAES"]


class CMAES(BlackBoxAlgorithm):
    """CMA-ES (through pycma) over the flat parameters of a black-box policy.

    The search starts at one draw from the policy's initial distribution with the
    distribution's standard deviation as step size (CPG 1, ANN 1/sqrt(3)), unless
    ``sigma0`` is given. See :class:`~baselines.optimisers.CMAESOptimiser`.

    Args:
        policy, env: see :class:`~baselines.black_box.BlackBoxAlgorithm`.
        popsize: candidates per generation; None for pycma's default, 4 + 3 ln(dim).
        sigma0: initial step size.
        bounds: optional (low, high) bounds of every parameter.
        cma_options: further pycma options.
        **kwargs: the arguments of :class:`~baselines.black_box.BlackBoxAlgorithm`.
    """

    _constructor_arguments = ("popsize", "sigma0", "bounds", "cma_options")

    def __init__(
        self,
        policy: Any,
        env: Any,
        *,
        popsize: int | None = None,
        sigma0: float | None = None,
        bounds: tuple[float, float] | None = None,
        cma_options: dict[str, Any] | None = None,
        **kwargs: Any,
    ):
        self.popsize = popsize
        self.sigma0 = sigma0
        self.bounds = bounds
        self.cma_options = dict(cma_options or {})
        super().__init__(policy, env, **kwargs)

    def hyperparameters(self) -> dict[str, Any]:
        """The run's hyperparameters: the population size (pycma's default resolved) and
        ``sigma0`` as given (None: the policy's), then those of every black-box run."""
        search = {"popsize": int(self.optimiser.popsize), "sigma0": self.sigma0}
        return {**search, **super().hyperparameters()}

    def population(self) -> tuple[np.ndarray, np.ndarray] | None:
        """The distribution's mean, one member never evaluated (fitness NaN); None before
        the first generation."""
        if self.optimiser.generation == 0:
            return None
        return self.optimiser.mean[None], np.array([np.nan])

    def _make_optimiser(self, rng: np.random.Generator) -> CMAESOptimiser:
        x0 = self.policy.sample_initial_population(rng, 1)[0]
        return CMAESOptimiser(
            x0,
            self.sigma0 if self.sigma0 is not None else self.policy.initial_std,
            popsize=self.popsize,
            bounds=self.bounds,
            seed=int(rng.integers(2**63)),
            **self.cma_options,
        )
