"""CMA-ES (pycma's ``cma.CMAEvolutionStrategy``) as an ask/tell optimiser that maximises.

Its state is plain data (:meth:`CMAESOptimiser.state_dict`): the settings, the private
random generator's state, the counters and the strategy's numbers, which
:mod:`baselines.optimisers.cmaes_state` reads from a pycma strategy and sets on a fresh
one (it says which of pycma's attributes exact resumption needs, and why). An ask pending
when the state is saved is saved as the state from just before it, with its candidates:
loading asks again, and the same generator state gives the same candidates (checked).
States saved before (pycma's whole object graph) still load
(:mod:`baselines.optimisers.cmaes_legacy`).
"""

from __future__ import annotations

from typing import Any

import cma
import numpy as np

from baselines.optimisers.base import AskTellOptimiser, validate_tell
from baselines.optimisers.cmaes_legacy import is_legacy_state, load_legacy_strategy
from baselines.optimisers.cmaes_state import set_strategy_state, strategy_state

STATE_KIND = "cma-es"
#: The version of the plain state; states without one are pycma's object graph.
STATE_VERSION = 2

FAILED_COST = 1e30
"""The cost that cma is told for a failed candidate (fitness -inf): it ranks behind every
candidate whose fitness is above -1e30, and it keeps cma's arithmetic finite."""

_QUIET_OPTIONS = {"verbose": -9, "verb_log": 0, "verb_disp": 0}


class _StandardNormal:
    """cma's ``randn`` option drawn from a private generator.

    cma's own ``seed`` option seeds numpy's global generator, which the rest of the process
    shares and which a saved state could not hold; a private generator's state is saved
    with the optimiser's and is touched by nothing else.
    """

    def __init__(self, rng: np.random.Generator) -> None:
        self.rng = rng

    def __call__(self, *shape: int) -> np.ndarray:
        return self.rng.standard_normal(shape)


class CMAESOptimiser(AskTellOptimiser):
    """CMA-ES through pycma, as ask/tell over plain arrays; maximises fitness.

    cma minimises, so it is told the cost −fitness; a failed candidate (fitness −inf) costs
    :data:`FAILED_COST`.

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
        self._randn = _StandardNormal(np.random.default_rng(seed))
        options: dict[str, Any] = {
            **_QUIET_OPTIONS,
            **cma_options,
            "seed": np.nan,
            "randn": self._randn,
        }
        if popsize is not None:
            options["popsize"] = int(popsize)
        if bounds is not None:
            options["bounds"] = [float(bounds[0]), float(bounds[1])]
        super().__init__()
        self._es = cma.CMAEvolutionStrategy(x0, float(sigma0), options)
        self._dim = x0.shape[0]
        # What a fresh strategy is made from when a saved state is loaded.
        self._settings: dict[str, Any] = {
            "x0": x0,
            "sigma0": float(sigma0),
            "popsize": None if popsize is None else int(popsize),
            "bounds": None if bounds is None else [float(bounds[0]), float(bounds[1])],
            "cma_options": dict(cma_options),
        }
        self._state_at_ask: dict[str, Any] = {}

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
        """The distribution's current mean, shape (dim,), in the units of ``x0``.

        pycma's ``result.xfavorite``, computed as pycma does (its phenotype, repaired
        into the bounds) without ``result``, which also runs pycma's termination checks.
        """
        es = self._es
        return np.array(
            es.gp.pheno(np.array(es.mean), into_bounds=es.boundary_handler.repair), dtype=float
        )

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
        before = self._state(None)  # what state_dict gives until this ask is told
        self._pending = self._es.ask()
        self._state_at_ask = dict(before, pending=np.array(self._pending, dtype=float))
        return np.array(self._pending, dtype=float)

    def tell(self, candidates: np.ndarray, fitness: np.ndarray) -> None:
        """Report the fitness of the candidates of the last ``ask()``.

        A generation cut short (its first k candidates) updates the distribution as a
        generation of k when k is at least cma's number of parents (``popsize // 2``)
        and at least 3 with cma's mirrored samples, which cma's weights allow; a shorter
        one is only counted and leaves the distribution as it was.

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
        # cma refuses fewer than its parents, and fewer than 3 with its mirrors
        if told >= max(self._es.sp.weights.mu, 3 - self._es.sp.lam_mirr):
            cost = np.where(np.isneginf(fitness), FAILED_COST, -fitness)
            self._es.tell(self._pending[:told], cost.tolist())
        self._pending, self._state_at_ask = None, {}
        self._record(fitness)

    def state_dict(self) -> dict[str, Any]:
        """The whole state as plain data: numpy arrays, numbers, strings, lists and dicts.

        It holds the settings this optimiser was made with, the random generator's
        state, the strategy's numbers
        (:func:`~baselines.optimisers.cmaes_state.strategy_state`) and the counters, so
        that :meth:`load_state_dict` continues the run bit-identically. With an ask
        pending, they are those from just before that ask, with its candidates
        (``pending``), which loading asks again; each ask therefore copies the strategy's
        numbers (two matrices of dim x dim). Nothing in it is pickled: a state read from
        an untrusted file can at worst fail to load.
        """
        if self._pending is not None:
            return dict(self._state_at_ask)
        return self._state(None)

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore a state from :meth:`state_dict`; the run then continues identically.

        A fresh cma strategy is made from the state's settings (so they replace this
        optimiser's) and its numbers are set to the state's; cma's options are never
        read from the state, and option values that cma would evaluate as Python
        expressions (strings) are refused. A pending ask is asked again, and must give
        the saved candidates. States saved before they were plain data (pycma's object
        graph) load too (:mod:`baselines.optimisers.cmaes_legacy`).

        Raises:
            ValueError: the state is not a CMA-ES state, its dimension differs from this
                optimiser's, or it does not fit the strategy of the installed cma.
        """
        if state.get("kind") != STATE_KIND:
            raise ValueError(f"not a CMA-ES state: kind={state.get('kind')!r}")
        settings = state["settings"]
        x0 = np.asarray(settings["x0"], dtype=float)
        if x0.shape != (self._dim,):
            raise ValueError(f"state has dimension {x0.size}, this optimiser has {self._dim}")
        fresh = CMAESOptimiser(
            x0,
            float(settings["sigma0"]),
            popsize=settings["popsize"],
            bounds=settings["bounds"],
            **_plain_options(settings["cma_options"]),
        )
        fresh._randn.rng.bit_generator.state = state["rng_state"]
        if is_legacy_state(state):
            fresh._pending = load_legacy_strategy(state, fresh._es)
            fresh._state_at_ask = state  # nothing changes until it is told
        else:
            if state.get("version") != STATE_VERSION:
                raise ValueError(f"unknown CMA-ES state version {state.get('version')!r}")
            fresh._resume(state)
        self._es, self._randn, self._settings = fresh._es, fresh._randn, fresh._settings
        self._pending, self._state_at_ask = fresh._pending, fresh._state_at_ask
        self._load_counters(state)

    def _state(self, pending: np.ndarray | None) -> dict[str, Any]:
        return {
            "kind": STATE_KIND,
            "version": STATE_VERSION,
            "settings": dict(self._settings, x0=self._settings["x0"].copy()),
            "rng_state": self._randn.rng.bit_generator.state,
            "strategy": strategy_state(self._es),
            "pending": pending,
            **self._counters(),
        }

    def _resume(self, state: dict[str, Any]) -> None:
        """Set the strategy to a plain state; ask again the ask pending in it."""
        try:
            set_strategy_state(self._es, state["strategy"])
        except (KeyError, TypeError, AttributeError, IndexError) as exc:
            raise ValueError(
                f"the CMA-ES state does not fit cma {cma.__version__}: {exc}"
            ) from None
        if state["pending"] is None:
            return
        saved = np.asarray(state["pending"], dtype=float)
        self._load_counters(state)
        self.ask()
        if not np.array_equal(np.array(self._pending, dtype=float), saved):
            raise ValueError(
                f"cma {cma.__version__} does not ask again the candidates pending in the state"
            )


def _plain_options(options: Any) -> dict[str, Any]:
    """cma options from a saved state: numbers, booleans and lists of them only.

    cma evaluates string option values as Python expressions, so a string from a file
    could run code; no option this project sets is a string.
    """
    if not isinstance(options, dict):
        raise ValueError(f"cma_options must be a dict, got {type(options).__name__}")

    def plain(value: Any) -> bool:
        if isinstance(value, list | tuple):
            return all(plain(v) for v in value)
        return value is None or isinstance(value, bool | int | float)

    for key, value in options.items():
        if not isinstance(key, str) or not plain(value):
            raise ValueError(f"cma option {key!r}={value!r} is not a number, boolean or list")
    return dict(options)
