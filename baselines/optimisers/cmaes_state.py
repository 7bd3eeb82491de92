"""The numbers of a pycma strategy as plain data, and a fresh strategy set to them.

:class:`~baselines.optimisers.CMAESOptimiser` saves :func:`strategy_state` and, to
resume, makes a fresh ``cma.CMAEvolutionStrategy`` of the same options and calls
:func:`set_strategy_state`: the run then asks and is told bit-identically what the
uninterrupted run is. pycma documents few of these attributes; beyond the plain ones
(``countiter``, ``countevals``, ``mean``, ``sigma``, ``pc``, ``adapt_sigma.ps`` and the
sampler's ``C``, ``B`` and ``D``), exact resumption needs:

- the sampler's ``count_tell`` and ``last_update``: the eigen decomposition is lazy (in
  dimension 300 with 6 candidates, every 8.6 tells), and in between the candidates are
  drawn with the ``B`` and ``D`` of the last one, not from ``C``. ``B`` is saved in its
  memory order (Fortran, from ``eigh``): numpy's products with a C-ordered copy differ
  in the last bits, and so would the candidates;
- ``sp.weights``, whose negative part pycma sets at the first tell;
- ``mean_old``, which the next tell reads (and TPA's check of it);
- ``pc2`` and ``sigma_vec`` (``scaling``, ``is_identity``): diagonal decoding
  (``CMA_diagonal_decoding``, ``CMA_diagonal``, the ``maxstd`` of bounds);
- ``pop_injection_directions``, which each tell prepares for the next ask (TPA's two
  mean shift samples in dimension >= 300, selective mirrors with ``popsize`` < 6), TPA's
  ``adapt_sigma.s``, and the private ``_indices_of_selective_mirrors``: which members
  of the population were mirrors, which the next tell does not mirror back;
- a ``timer``, which pycma makes at the first ask only (a later ask restarts it).

Leaving out any of these fails a test of ``tests/baselines/test_cmaes_state.py``. The
strategy's own references to the sampler's matrices (``es.B``, ``es.D``, ``es.dC``, read
by the ``mindx`` option) are renewed by pycma's private ``_updateBDfromSM``, as pycma
does after each change of its sampler.
Not saved: the best solution, the fitness history, the archives of sent solutions and
the stopping criteria's records, which serve pycma's termination and reports, not used
by the optimiser (an ask pending is asked again, see
:meth:`~baselines.optimisers.CMAESOptimiser.state_dict`).
"""

from __future__ import annotations

from typing import Any

import cma
import numpy as np
from cma.utilities.utils import ElapsedWCTime

__all__ = ["set_strategy_state", "strategy_state"]


def strategy_state(es: cma.CMAEvolutionStrategy) -> dict[str, Any]:
    """The numbers of a pycma strategy that its next asks and tells depend on, as copies.

    Its counters, mean (and previous mean), step size, evolution paths, recombination
    weights (their negative part is set at the first tell), diagonal decoding, sampler
    (covariance, the eigen decomposition it samples with and the counters of its lazy
    updates), step-size adaptation (CSA's path, TPA's state) and the directions it
    prepared for the next ask (TPA's mean shift, selective mirrors). Its archives, best
    solution, fitness history and timer are not saved: they serve termination and
    reporting, which this optimiser does not use.

    Raises:
        TypeError: the strategy uses a sampler or step-size adaptation of another kind.
    """
    mirrors = getattr(es, "_indices_of_selective_mirrors", None)  # a range, or a list
    return {
        "countiter": int(es.countiter),
        "countevals": int(es.countevals),
        "mean": np.array(es.mean, dtype=float),
        "mean_old": None if not hasattr(es, "mean_old") else np.array(es.mean_old, dtype=float),
        "sigma": float(es.sigma),
        "pc": np.array(es.pc, dtype=float),
        "pc2": np.array(es.pc2, dtype=float),
        "weights": np.array(es.sp.weights, dtype=float),
        "sigma_vec": np.array(es.sigma_vec.scaling, dtype=float),
        "sigma_vec_is_identity": bool(es.sigma_vec.is_identity),
        "injection_directions": [np.array(d, dtype=float) for d in es.pop_injection_directions],
        "selective_mirrors": None if mirrors is None else [int(i) for i in mirrors],
        "sampler": _sampler_state(es.sm),
        "adapt_sigma": _adapt_sigma_state(es.adapt_sigma),
    }


def set_strategy_state(es: cma.CMAEvolutionStrategy, state: dict[str, Any]) -> None:
    """Set a fresh pycma strategy (of the same settings) to a :func:`strategy_state`.

    Raises:
        TypeError: the state's sampler or step-size adaptation is not the strategy's.
        KeyError: a number is missing from the state.
    """
    es.countiter = int(state["countiter"])
    es.countevals = int(state["countevals"])
    es.mean = _vector(state["mean"], es.N, "mean")
    es.mean_after_tell = es.mean.copy()
    if state["mean_old"] is not None:
        es.mean_old = _vector(state["mean_old"], es.N, "mean_old")
    es.sigma = float(state["sigma"])
    es.pc = _vector(state["pc"], es.N, "pc")
    es.pc2 = _vector(state["pc2"], es.N, "pc2")
    weights = np.asarray(state["weights"], dtype=float)
    if weights.shape != (len(es.sp.weights),):
        raise TypeError(f"weights: {weights.shape} where cma has {len(es.sp.weights)}")
    es.sp.weights[:] = weights.tolist()
    scaling = np.array(state["sigma_vec"], dtype=float)
    es.sigma_vec.scaling = scaling
    es.sigma_vec.is_identity = bool(state["sigma_vec_is_identity"])
    es.pop_injection_directions = [
        _vector(d, es.N, "injection_directions") for d in state["injection_directions"]
    ]
    if state["selective_mirrors"] is not None:
        es._indices_of_selective_mirrors = [int(i) for i in state["selective_mirrors"]]
    _set_sampler_state(es, state["sampler"])
    _set_adapt_sigma_state(es.adapt_sigma, state["adapt_sigma"])
    if es.countiter > 0:  # ask restarts the timer of a strategy that has run
        es.timer = ElapsedWCTime()


def _vector(value: Any, n: int, name: str) -> np.ndarray:
    array = np.array(value, dtype=float)
    if array.shape != (n,):
        raise TypeError(f"{name}: shape {array.shape}, expected ({n},)")
    return array


def _sampler_state(sm: Any) -> dict[str, Any]:
    if isinstance(sm, cma.sampler.GaussFullSampler):
        return {
            "kind": "full",
            # copies in the memory order of pycma's (eigh gives B in Fortran order):
            # numpy's products, and so the samples, differ in the last bits with another
            "C": np.array(sm.C, dtype=float, order="K"),
            "B": np.array(sm.B, dtype=float, order="K"),
            "D": np.array(sm.D, dtype=float),
            "count_tell": int(sm.count_tell),
            "last_update": int(sm.last_update),
            "count_eigen": int(sm.count_eigen),
        }
    if isinstance(sm, cma.sampler.GaussStandardConstant):
        deviations = getattr(sm, "standard_deviations", None)
        return {
            "kind": "diagonal",
            "standard_deviations": None
            if deviations is None
            else np.array(deviations, dtype=float),
        }
    raise TypeError(f"cannot save the state of a {type(sm).__name__} sampler")


def _set_sampler_state(es: cma.CMAEvolutionStrategy, state: dict[str, Any]) -> None:
    if state["kind"] == "full":
        if not isinstance(es.sm, cma.sampler.GaussFullSampler):  # CMA_diagonal ended
            es.sm = cma.sampler.GaussFullSampler(es.N)
        shape = (es.N, es.N)
        es.sm.C, es.sm.B = _matrix(state["C"], shape, "C"), _matrix(state["B"], shape, "B")
        es.sm.D = _vector(state["D"], es.N, "D")
        es.sm.count_tell = int(state["count_tell"])
        es.sm.last_update = int(state["last_update"])
        es.sm.count_eigen = int(state["count_eigen"])
    elif state["kind"] == "diagonal" and isinstance(es.sm, cma.sampler.GaussStandardConstant):
        if state["standard_deviations"] is not None:
            es.sm.standard_deviations = _vector(state["standard_deviations"], es.N, "sampler")
    else:
        raise TypeError(f"a {state['kind']} sampler where cma has a {type(es.sm).__name__}")
    es._updateBDfromSM(es.sm)  # the strategy's views of the sampler (B, D, C, dC)


def _matrix(value: Any, shape: tuple[int, int], name: str) -> np.ndarray:
    array = np.array(value, dtype=float, order="K")  # a copy in the state's memory order
    if array.shape != shape:
        raise TypeError(f"{name}: shape {array.shape}, expected {shape}")
    return array


def _adapt_sigma_state(adapt: Any) -> dict[str, Any]:
    ps = getattr(adapt, "ps", None)
    state = {
        "kind": type(adapt).__name__,
        "ps": None if ps is None else np.array(ps, dtype=float),
    }
    if isinstance(adapt, cma.sigma_adaptation.CMAAdaptSigmaTPA):
        state["s"] = float(adapt.s)
    elif not isinstance(
        adapt, cma.sigma_adaptation.CMAAdaptSigmaCSA | cma.sigma_adaptation.CMAAdaptSigmaNone
    ):
        raise TypeError(f"cannot save the state of a {type(adapt).__name__} step-size adaptation")
    return state


def _set_adapt_sigma_state(adapt: Any, state: dict[str, Any]) -> None:
    if state["kind"] != type(adapt).__name__:
        raise TypeError(
            f"a {state['kind']} step-size adaptation where cma has a {type(adapt).__name__}"
        )
    if state["ps"] is not None:
        adapt.ps = np.array(state["ps"], dtype=float)
    if "s" in state:
        adapt.s = float(state["s"])
