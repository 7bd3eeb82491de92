"""CMA-ES (pycma's ``cma.CMAEvolutionStrategy``) as an ask/tell optimiser that maximises."""

from __future__ import annotations

import pickle
from typing import Any

import cma
import numpy as np

from baselines.optimisers.base import AskTellOptimiser, validate_tell

STATE_KIND = "cma-es"

FAILED_COST = 1e30
"""The cost that cma is told for a failed candidate (fitness -inf): it ranks behind every
candidate whose fitness is above -1e30, and it keeps cma's arithmetic finite."""

_QUIET_OPTIONS = {"verbose": -9, "verb_log": 0, "verb_disp": 0}


class _StandardNormal:
    """cma's ``randn`` option drawn from a private generator.

    cma's own ``seed`` option seeds numpy's global generator, which the rest of the process
    shares and which a pickle of the strategy does not hold; a private generator is part of
    the strategy's pickle and is touched by nothing else.
    """

    def __init__(self, rng: np.random.Generator) -> None:
        self.rng = rng

    def __call__(self, *shape: int) -> np.ndarray:
        return self.rng.standard_normal(shape)


class CMAESOptimiser(AskTellOptimiser):
    """CMA-ES through pycma, as ask/tell over plain arrays; maximises fitness.

    cma minimises, so it is told the cost −fitness; a failed candidate (fitness −inf) costs
    :data:`FAILED_COST`. ``best_x`` and ``best_fitness`` are tracked here, in the caller's
    (maximised) units, over every candidate told.

    Seeding: cma draws its samples through its ``randn`` option, which is set to a private
    ``np.random.default_rng(seed)``; cma's ``seed`` option is switched off (NaN), because it
    would seed numpy's global generator (and treat 0 and ``None`` as "seed from the clock").
    Any integer seed >= 0 therefore gives a reproducible run, the run does not depend on
    other users of ``np.random``, and the generator travels in :meth:`state_dict`.

    Nothing is written to files or to the console unless ``cma_options`` asks for it: the
    defaults are ``verbose=-9``, ``verb_log=0`` and ``verb_disp=0``.

    Args:
        x0: initial mean, shape (dim,), dim >= 2 (a cma limit).
        sigma0: initial step size, in the units of ``x0``.
        popsize: candidates per generation; ``None`` for cma's default 4 + ⌊3 ln dim⌋.
        bounds: (low, high) for every coordinate, handled by cma's ``bounds`` option (its
            default boundary handling keeps every candidate inside); ``None`` for none.
        seed: seed of the random generator; ``None`` for fresh entropy.
        **cma_options: further ``cma.CMAOptions`` (for example ``CMA_diagonal=True``). The
            options ``seed`` and ``randn`` are refused, because they would undo the seeding.
    """

    def __init__(
        self,
        x0: np.ndarray,
        sigma0: float,
        *,
        popsize: int | None = None,
        bounds: tuple[float, float] | None = None,
        seed: int | None = None,
        **cma_options: Any,
    ) -> None:
        refused = sorted({"seed", "randn"} & set(cma_options))
        if refused:
            raise ValueError(f"cma options {refused} are set by CMAESOptimiser; use seed=")
        x0 = np.array(x0, dtype=float)
        if x0.ndim != 1:
            raise ValueError(f"x0 must have shape (dim,), got {x0.shape}")
        options: dict[str, Any] = {
            **_QUIET_OPTIONS,
            **cma_options,
            "seed": np.nan,
            "randn": _StandardNormal(np.random.default_rng(seed)),
        }
        if popsize is not None:
            options["popsize"] = int(popsize)
        if bounds is not None:
            options["bounds"] = [float(bounds[0]), float(bounds[1])]
        super().__init__()
        self._es = cma.CMAEvolutionStrategy(x0, float(sigma0), options)
        self._dim = x0.shape[0]

    @property
    def dim(self) -> int:
        """Number of coordinates of a candidate."""
        return self._dim

    @property
    def popsize(self) -> int:
        """Candidates per generation."""
        return int(self._es.popsize)

    @property
    def mean(self) -> np.ndarray:
        """The distribution's current mean, shape (dim,), in the units of ``x0``."""
        return np.array(self._es.result.xfavorite, dtype=float)

    @property
    def sigma(self) -> float:
        """The current overall step size, in the units of ``x0``."""
        return float(self._es.sigma)

    def ask(self) -> np.ndarray:
        """The next ``popsize`` candidates, shape (popsize, dim).

        Raises:
            RuntimeError: the previous ask has not been told.
        """
        self._check_ask()
        self._pending = self._es.ask()
        return np.array(self._pending, dtype=float)

    def tell(self, candidates: np.ndarray, fitness: np.ndarray) -> None:
        """Report the fitness of the candidates of the last ``ask()``.

        A generation cut short (its first k candidates) updates the distribution as a
        generation of k when k is at least cma's number of parents (``popsize // 2``),
        which cma's weights allow; a shorter one only counts towards ``best_x`` and
        leaves the distribution as it was.

        Args:
            candidates: the array that ``ask()`` returned, or its first k rows.
            fitness: one value per candidate, shape (k,); higher is better, -inf for a
                failed candidate.

        Raises:
            RuntimeError: no ask is pending.
            ValueError: see :func:`baselines.optimisers.base.validate_tell`.
        """
        pending = None if self._pending is None else np.array(self._pending, dtype=float)
        fitness = validate_tell(candidates, fitness, pending)
        told = len(fitness)
        if told >= self._es.sp.weights.mu:
            cost = np.where(np.isneginf(fitness), FAILED_COST, -fitness)
            self._es.tell(self._pending[:told], cost.tolist())
        self._pending = None
        self._record(pending[:told], fitness)

    def state_dict(self) -> dict[str, Any]:
        """The whole state: cma's strategy pickled to bytes (with its random generator and
        any asked-but-not-told candidates), and this wrapper's counters.

        The bytes load only with a compatible version of cma.
        """
        return {
            "kind": STATE_KIND,
            "es_pickle": pickle.dumps((self._es, self._pending)),
            **self._counters(),
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore a state from :meth:`state_dict`; the run then continues identically.

        The strategy (and so its settings) is replaced whole. Only load states that you
        trust: they are unpickled.

        Raises:
            ValueError: the state is not a CMA-ES state, or its dimension differs from
                this optimiser's.
        """
        if state.get("kind") != STATE_KIND:
            raise ValueError(f"not a CMA-ES state: kind={state.get('kind')!r}")
        es, pending = pickle.loads(state["es_pickle"])
        if es.N != self._dim:
            raise ValueError(f"state has dimension {es.N}, this optimiser has {self._dim}")
        self._es = es
        self._pending = pending
        self._load_counters(state)
