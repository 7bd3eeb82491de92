"""RevDE as a Stable-Baselines3 algorithm: ``RevDE("CpgPolicy", env).learn(150_000)``."""

from __future__ import annotations

from typing import Any

import numpy as np

from baselines.black_box import BlackBoxAlgorithm
from baselines.optimisers import RevDEOptimiser

__all__ = ["RevDE"]


class RevDE(BlackBoxAlgorithm):
    """Reversible differential evolution over the flat parameters of a black-box policy.

    The paper's setting by default: a population of 10 drawn from the policy's initial
    distribution (CPG N(0, 1), ANN U(-1, 1)), 30 children per generation (3 from each
    member's triplet), F 0.5, CR 0.9, the best 10 of parents and children kept and not
    re-evaluated. 10 + 30 x 33 = 1000 evaluations in 34 generations: 150 000 steps of a
    ModBot environment. See :class:`~baselines.optimisers.RevDEOptimiser`.

    Args:
        policy, env: see :class:`~baselines.black_box.BlackBoxAlgorithm`.
        population_size: mu, the population kept between generations.
        f: the scaling factor F of the differential mutation.
        cr: the crossover probability CR.
        bounds: optional (low, high) clipping of every parameter.
        **kwargs: the arguments of :class:`~baselines.black_box.BlackBoxAlgorithm`.
    """

    _constructor_arguments = ("population_size", "f", "cr", "bounds")

    def __init__(
        self,
        policy: Any,
        env: Any,
        *,
        population_size: int = 10,
        f: float = 0.5,
        cr: float = 0.9,
        bounds: tuple[float, float] | None = None,
        **kwargs: Any,
    ):
        self.population_size = population_size
        self.f = f
        self.cr = cr
        self.bounds = bounds
        super().__init__(policy, env, **kwargs)

    def hyperparameters(self) -> dict[str, Any]:
        """The run's hyperparameters: mu, F and CR, then those of every black-box run."""
        search = {"population_size": self.population_size, "f": self.f, "cr": self.cr}
        return {**search, **super().hyperparameters()}

    def population(self) -> tuple[np.ndarray, np.ndarray] | None:
        """The mu parents kept, best first, and their fitness (m; -inf for a member of
        generation 0 that a budget left unevaluated); None before the first generation."""
        fitness = self.optimiser.population_fitness
        return None if fitness is None else (self.optimiser.population, fitness)

    def _make_optimiser(self, rng: np.random.Generator) -> RevDEOptimiser:
        initial = self.policy.sample_initial_population(rng, self.population_size)
        return RevDEOptimiser(
            initial,
            f=self.f,
            cr=self.cr,
            bounds=self.bounds,
            seed=int(rng.integers(2**63)),
        )
