"""Reversible differential evolution (RevDE) as an ask/tell optimiser over plain arrays."""

from __future__ import annotations

from typing import Any

import numpy as np

from baselines.optimisers.base import AskTellOptimiser, validate_tell

STATE_KIND = "revde"


def revde_children(
    parents: np.ndarray, partners: np.ndarray, masks: np.ndarray, f: float
) -> np.ndarray:
    """RevDE mutation and binomial crossover for one generation, without randomness.

    Member i of ``parents`` heads the triplet (a, b, c) = (parents[i], parents[j], parents[k])
    with (j, k) = ``partners[i]``. The triplet gives three mutants

        y1 = a + f·(b − c),   y2 = b + f·(c − y1),   y3 = c + f·(y1 − y2),

    and each mutant is crossed with its own parent (y1 with a, y2 with b, y3 with c):
    coordinate d of the child is y[d] where the mask is true and parent[d] where it is false.

    Args:
        parents: the population, shape (mu, dim).
        partners: integer indices (j, k) of the two partners of each member, shape (mu, 2).
        masks: boolean crossover masks, shape (mu, 3, dim); ``masks[i, m]`` is the mask of
            mutant y(m+1) of triplet i.
        f: the scale factor F.

    Returns:
        The 3·mu children, shape (3·mu, dim), in the order y1, y2, y3 of triplet 0, then of
        triplet 1, and so on.
    """
    mu, dim = parents.shape
    if partners.shape != (mu, 2) or masks.shape != (mu, 3, dim):
        raise ValueError(
            f"for parents of shape {parents.shape}, partners must have shape ({mu}, 2) and "
            f"masks ({mu}, 3, {dim}); got {partners.shape} and {masks.shape}"
        )
    a = parents
    b = parents[partners[:, 0]]
    c = parents[partners[:, 1]]
    y1 = a + f * (b - c)
    y2 = b + f * (c - y1)
    y3 = c + f * (y1 - y2)
    mutants = np.stack([y1, y2, y3], axis=1)
    own_parents = np.stack([a, b, c], axis=1)
    return np.where(masks, mutants, own_parents).reshape(3 * mu, dim)


def _copy_or_none(x: np.ndarray | None) -> np.ndarray | None:
    return None if x is None else np.array(x, dtype=float)


class RevDEOptimiser(AskTellOptimiser):
    """Reversible differential evolution (RevDE); maximises fitness.

    RevDE (Tomczak, Weglarz-Tomczak and Eiben, "Differential evolution with reversible linear
    transformations", GECCO 2020; Weglarz-Tomczak, Tomczak, Eiben and Brodowski, "Population-
    based parameter identification for dynamical models of biological networks with an
    application to Saccharomyces cerevisiae", Processes 2021) is the optimiser of the
    paper's CPG+RevDE and ANN+RevDE baselines.

    ======================  ===================================================================
    generation 0            ``ask()`` returns the initial population (mu rows) as given
    later generations       every member i heads one triplet (a, b, c): a = member i and b, c
                            two other distinct members drawn uniformly at random
    mutation                y1 = a + F(b − c),  y2 = b + F(c − y1),  y3 = c + F(y1 − y2)
    crossover               binomial, each y with its own parent (y1 with a, y2 with b, y3 with
                            c): child = m·y + (1 − m)·parent, m ~ Bernoulli(CR) per coordinate,
                            no forced coordinate; then clipped to ``bounds`` if given
    candidates              3·mu children per generation (see :func:`revde_children`)
    selection               the best mu of the mu parents and the 3·mu children survive; ties
                            are broken stably, parents first; survivors are not re-evaluated;
                            the population is kept sorted, best first
    evaluations             mu + 3·mu·(G − 1) after G generations: 10 + 30·33 = 1000 for
                            mu = 10 and G = 34
    ======================  ===================================================================

    Per generation the random draws are, in this order, the partners of every member and
    then the crossover masks, all from one ``np.random.default_rng(seed)``, so the seed
    determines the whole run.

    Args:
        initial_population: the first generation, shape (mu, dim), mu >= 3; finite values.
        f: the scale factor F.
        cr: the crossover probability CR in [0, 1].
        bounds: (low, high) to clip every child to, the same for each coordinate; ``None``
            for no bounds. The initial population is not clipped.
        seed: seed of the random generator; ``None`` for fresh entropy.

    Fitness values may be -inf for failed candidates; NaN and +inf are rejected.
    """

    def __init__(
        self,
        initial_population: np.ndarray,
        *,
        f: float = 0.5,
        cr: float = 0.9,
        bounds: tuple[float, float] | None = None,
        seed: int | None = None,
    ) -> None:
        population = np.array(initial_population, dtype=float)
        if population.ndim != 2 or population.shape[0] < 3 or population.shape[1] < 1:
            raise ValueError(
                "initial_population must have shape (mu, dim) with mu >= 3 and dim >= 1, "
                f"got {population.shape}"
            )
        if not np.isfinite(population).all():
            raise ValueError("initial_population must be finite")
        if not np.isfinite(f):
            raise ValueError(f"f must be finite, got {f}")
        if not 0.0 <= cr <= 1.0:
            raise ValueError(f"cr must lie in [0, 1], got {cr}")
        if bounds is not None:
            low, high = (float(v) for v in bounds)
            if not low < high:
                raise ValueError(f"bounds must be (low, high) with low < high, got {bounds}")
            bounds = (low, high)
        super().__init__()
        self._f = float(f)
        self._cr = float(cr)
        self._bounds = bounds
        self._rng = np.random.default_rng(seed)
        self._population = population
        self._population_fitness: np.ndarray | None = None

    @property
    def mu(self) -> int:
        """Population size."""
        return self._population.shape[0]

    @property
    def dim(self) -> int:
        """Number of coordinates of a candidate."""
        return self._population.shape[1]

    @property
    def population(self) -> np.ndarray:
        """The current parents, shape (mu, dim) (a copy); sorted best first once told."""
        return self._population.copy()

    @property
    def population_fitness(self) -> np.ndarray | None:
        """Fitness of the current parents, shape (mu,), best first; ``None`` before a tell."""
        return _copy_or_none(self._population_fitness)

    def ask(self) -> np.ndarray:
        """Candidates to evaluate: the initial population first, then 3·mu children each time.

        Raises:
            RuntimeError: the previous ask has not been told.
        """
        self._check_ask()
        if self._generation == 0:
            candidates = self._population.copy()
        else:
            mu = self.mu
            # Random sort keys with the member itself last: the first two columns of the
            # argsort are then an ordered pair of distinct others, uniformly drawn.
            keys = self._rng.random((mu, mu))
            np.fill_diagonal(keys, np.inf)
            partners = np.argsort(keys, axis=1)[:, :2]
            masks = self._rng.random((mu, 3, self.dim)) < self._cr
            candidates = revde_children(self._population, partners, masks, self._f)
            if self._bounds is not None:
                candidates = np.clip(candidates, *self._bounds)
        self._pending = candidates
        return candidates.copy()

    def tell(self, candidates: np.ndarray, fitness: np.ndarray) -> None:
        """Report the fitness of the candidates of the last ``ask()``.

        A generation cut short (its first k candidates) enters selection with those k
        only; in generation 0 the members not evaluated stay in the population with
        fitness -inf, behind every evaluated one, so that it keeps its mu members.

        Args:
            candidates: the array that ``ask()`` returned, or its first k rows.
            fitness: one value per candidate, shape (k,); higher is better, -inf for a
                failed candidate.

        Raises:
            RuntimeError: no ask is pending.
            ValueError: see :func:`validate_tell`.
        """
        fitness = validate_tell(candidates, fitness, self._pending)
        pending = self._pending
        candidates = pending[: len(fitness)]
        self._pending = None
        if self._generation == 0:
            pool = pending
            pool_fitness = np.concatenate([fitness, np.full(len(pending) - len(fitness), -np.inf)])
        else:
            pool = np.concatenate([self._population, candidates])
            pool_fitness = np.concatenate([self._population_fitness, fitness])
        survivors = np.argsort(-pool_fitness, kind="stable")[: self.mu]
        self._population = pool[survivors]
        self._population_fitness = pool_fitness[survivors]
        self._record(fitness)

    def state_dict(self) -> dict[str, Any]:
        """The whole state as plain numpy arrays and python scalars (copies).

        It includes the settings, the random generator's state and any asked-but-not-told
        candidates, so that :meth:`load_state_dict` continues the run bit-identically.
        """
        return {
            "kind": STATE_KIND,
            "f": self._f,
            "cr": self._cr,
            "bounds": self._bounds,
            "population": self._population.copy(),
            "population_fitness": _copy_or_none(self._population_fitness),
            **self._counters(),
            "pending": _copy_or_none(self._pending),
            "rng_state": self._rng.bit_generator.state,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore a state from :meth:`state_dict`, settings (f, cr, bounds) included.

        Raises:
            ValueError: the state is not a RevDE state, or its population shape differs
                from this optimiser's (mu, dim).
        """
        if state.get("kind") != STATE_KIND:
            raise ValueError(f"not a RevDE state: kind={state.get('kind')!r}")
        population = np.array(state["population"], dtype=float)
        if population.shape != self._population.shape:
            raise ValueError(
                f"state has population shape {population.shape}, "
                f"this optimiser has {self._population.shape}"
            )
        rng = np.random.default_rng()
        if state["rng_state"]["bit_generator"] != type(rng.bit_generator).__name__:
            raise ValueError(f"unsupported bit generator {state['rng_state']['bit_generator']}")
        rng.bit_generator.state = state["rng_state"]
        self._f = float(state["f"])
        self._cr = float(state["cr"])
        self._bounds = None if state["bounds"] is None else tuple(state["bounds"])
        self._rng = rng
        self._population = population
        self._population_fitness = _copy_or_none(state["population_fitness"])
        self._load_counters(state)
        self._pending = _copy_or_none(state["pending"])
