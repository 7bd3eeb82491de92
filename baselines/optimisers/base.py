"""What every optimiser provides, and the checks every ``tell`` makes."""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np

__all__ = ["Optimiser", "validate_tell"]


def validate_tell(
    candidates: np.ndarray, fitness: np.ndarray, pending: np.ndarray | None
) -> np.ndarray:
    """Check one ``tell()`` against the pending ``ask()`` and return the fitness as floats.

    Shared by the optimisers of this package so that they fail the same way.

    Raises:
        RuntimeError: nothing was asked, or the last ask was already told.
        ValueError: the candidates are not those that ``ask()`` returned, the fitness has the
            wrong shape, or a fitness value is NaN or +inf (-inf marks a failed candidate
            and is allowed).
    """
    if pending is None:
        raise RuntimeError("tell() called without a pending ask(); ask and tell must alternate")
    candidates = np.asarray(candidates)
    if candidates.shape != pending.shape:
        raise ValueError(
            f"tell() got candidates of shape {candidates.shape}, "
            f"but ask() returned shape {pending.shape}"
        )
    if not np.array_equal(candidates, pending, equal_nan=True):
        raise ValueError("tell() got candidates that differ from those that ask() returned")
    fitness = np.asarray(fitness, dtype=float)
    if fitness.shape != (pending.shape[0],):
        raise ValueError(
            f"tell() got fitness of shape {fitness.shape}, expected ({pending.shape[0]},): "
            "one value per candidate"
        )
    if np.isnan(fitness).any():
        bad = np.flatnonzero(np.isnan(fitness)).tolist()
        raise ValueError(f"fitness is NaN for candidates {bad}; use -inf for a failed candidate")
    if np.isposinf(fitness).any():
        bad = np.flatnonzero(np.isposinf(fitness)).tolist()
        raise ValueError(f"fitness is +inf for candidates {bad}")
    return fitness


@runtime_checkable
class Optimiser(Protocol):
    """What the algorithms of this project need from an optimiser."""

    def ask(self) -> np.ndarray:
        """Candidates to evaluate, shape (n, dim)."""
        ...

    def tell(self, candidates: np.ndarray, fitness: np.ndarray) -> None:
        """Fitness (higher is better, -inf for a failure) of the candidates of the last ask."""
        ...

    @property
    def best_x(self) -> np.ndarray | None:
        """Best candidate ever told; ``None`` before the first tell."""
        ...

    @property
    def best_fitness(self) -> float:
        """Fitness of ``best_x``; -inf before the first tell."""
        ...

    @property
    def num_evaluations(self) -> int:
        """Number of fitness values told so far."""
        ...

    @property
    def generation(self) -> int:
        """Number of generations told so far."""
        ...

    def state_dict(self) -> dict[str, Any]:
        """The whole state, for :meth:`load_state_dict`."""
        ...

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore a state from :meth:`state_dict`."""
        ...
