"""What every optimiser provides, and the checks every ``tell`` makes."""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np

__all__ = ["AskTellOptimiser", "Optimiser", "validate_tell"]


def validate_tell(
    candidates: np.ndarray, fitness: np.ndarray, pending: np.ndarray | None
) -> np.ndarray:
    """Check one ``tell()`` against the pending ``ask()`` and return the fitness as floats.

    Shared by the optimisers of this package so that they fail the same way. The
    candidates are all those that ``ask()`` returned or the first rows of them: a
    generation cut short (a budget that ends inside it, a callback that stops learning)
    is told only what was evaluated.

    Raises:
        RuntimeError: nothing was asked, or the last ask was already told.
        ValueError: the candidates are not those that ``ask()`` returned (or their first
            rows), the fitness has the wrong shape, or a fitness value is NaN or +inf
            (-inf marks a failed candidate and is allowed).
    """
    if pending is None:
        raise RuntimeError("tell() called without a pending ask(); ask and tell must alternate")
    candidates = np.asarray(candidates)
    if (
        candidates.ndim != 2
        or candidates.shape[1:] != pending.shape[1:]
        or len(candidates) > len(pending)
    ):
        raise ValueError(
            f"tell() got candidates of shape {candidates.shape}, "
            f"but ask() returned shape {pending.shape}"
        )
    if not np.array_equal(candidates, pending[: len(candidates)], equal_nan=True):
        raise ValueError("tell() got candidates that differ from those that ask() returned")
    fitness = np.asarray(fitness, dtype=float)
    if fitness.shape != (len(candidates),):
        raise ValueError(
            f"tell() got fitness of shape {fitness.shape}, expected ({len(candidates)},): "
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
        """Fitness (higher is better, -inf for a failure) of the candidates of the last ask,
        or of its first rows only (a generation cut short)."""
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


class AskTellOptimiser:
    """Bookkeeping every optimiser here shares: counters and the ask/tell alternation.

    The best candidate so far is the caller's to keep: it sees each fitness first (the
    black-box algorithms keep it, :class:`~baselines.black_box.BlackBoxAlgorithm`).
    Subclasses call :meth:`_check_ask` at the start of ``ask``, :meth:`_record` at the
    end of ``tell``, and save and restore :meth:`_counters` with their own state.
    """

    def __init__(self) -> None:
        self._num_evaluations = 0
        self._generation = 0
        self._pending = None

    @property
    def num_evaluations(self) -> int:
        """Number of fitness values told so far."""
        return self._num_evaluations

    @property
    def generation(self) -> int:
        """Number of generations told so far (the index of the next generation to ask)."""
        return self._generation

    def _check_ask(self) -> None:
        if self._pending is not None:
            raise RuntimeError("ask() called twice without tell(); ask and tell must alternate")

    def _record(self, fitness: np.ndarray) -> None:
        self._num_evaluations += len(fitness)
        self._generation += 1

    def _counters(self) -> dict[str, Any]:
        return {
            "num_evaluations": self._num_evaluations,
            "generation": self._generation,
        }

    def _load_counters(self, state: dict[str, Any]) -> None:
        self._num_evaluations = int(state["num_evaluations"])
        self._generation = int(state["generation"])
