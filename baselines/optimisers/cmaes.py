"""CMA-ES (pycma's ``cma.CMAEvolutionStrategy``) as an ask/tell optimiser that maximises."""

from __future__ import annotations

from typing import Any

import cma
import numpy as np
from cma.utilities.utils import BlancClass, ElapsedWCTime, SolutionDict

from baselines.optimisers.base import AskTellOptimiser, validate_tell

STATE_KIND = "cma-es"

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
        self._pending = None
        self._record(fitness)

    def state_dict(self) -> dict[str, Any]:
        """The whole state as plain data: numpy arrays, numbers, strings, lists and dicts.

        It holds the settings this optimiser was made with, the random generator's state,
        every number of cma's strategy (mean, step size, covariance, evolution paths,
        counters, archives) and any asked-but-not-told candidates, so that
        :meth:`load_state_dict` continues the run bit-identically. Nothing in it is pickled:
        a state read from an untrusted file can at worst fail to load.
        """
        memo: dict[int, int] = {}
        return {
            "kind": STATE_KIND,
            "settings": dict(self._settings, x0=self._settings["x0"].copy()),
            "rng_state": self._randn.rng.bit_generator.state,
            "strategy": _encode(self._es, memo),
            "pending": _encode(self._pending, memo),
            **self._counters(),
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore a state from :meth:`state_dict`; the run then continues identically.

        A fresh cma strategy is made from the state's settings (so they replace this
        optimiser's) and its numbers are overwritten with the state's; cma's options are
        never read from the state, and option values that cma would evaluate as Python
        expressions (strings) are refused.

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
        memo: dict[int, Any] = {}
        try:
            _decode(state["strategy"], fresh._es, memo)
            pending = _decode(state["pending"], None, memo)
        except (KeyError, TypeError, AttributeError) as exc:
            raise ValueError(
                f"the CMA-ES state does not fit cma {cma.__version__}: {exc}"
            ) from None
        self._es, self._randn, self._settings = fresh._es, fresh._randn, fresh._settings
        self._pending = pending
        self._load_counters(state)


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


#: Values of cma's strategy that are not state: its options (made again from the settings,
#: and evaluated by cma, so never read back), its logger and the random generator (whose
#: state is saved on its own).
_SKIPPED_TYPES = ("CMAOptions", "CMADataLogger", "_StandardNormal")
_SKIPPED_ATTRIBUTES = frozenset({"opts", "inopts", "inputargs", "logger"})
#: The cma classes that a strategy creates only once it runs (its timer, plain records),
#: made here with no arguments where a fresh strategy has none yet.
_CREATED_LATER = {"ElapsedWCTime": ElapsedWCTime, "BlancClass": BlancClass}


def _encode(value: Any, memo: dict[int, int]) -> Any:
    """``value`` (a cma object graph) as nested plain data; shared objects become refs.

    Numbers, strings and None stay as they are; every array, list, dict and cma object
    gets an ``id``, and a later occurrence of the same object is ``{"ref": id}``, so that
    objects cma shares (one covariance array seen from two places) stay shared. Functions,
    classes and the skipped types are ``{"skip": name}``: the fresh strategy's are kept.
    """
    if value is None or isinstance(value, bool | int | float | str):
        return value
    if isinstance(value, np.generic):
        return {"scalar": value.dtype.str, "value": value.item()}
    if isinstance(value, range):  # cma keeps some index sets as ranges
        return {"range": [value.start, value.stop, value.step]}
    kind = type(value)
    ours = kind.__module__.split(".")[0] == "cma" and hasattr(value, "__dict__")
    if kind.__name__ in _SKIPPED_TYPES or (callable(value) and not ours):
        return {"skip": kind.__qualname__}
    if id(value) in memo:
        return {"ref": memo[id(value)]}
    key = memo[id(value)] = len(memo)
    if isinstance(value, np.ndarray):
        root = value
        while isinstance(root.base, np.ndarray):
            root = root.base
        if root is not value and root.base is None and root.flags.c_contiguous:
            # A view (cma's dC is the diagonal of its C): saved as the place it has in its
            # base array, so that updating one in place still updates the other.
            return {
                "id": key,
                "view": _encode(root, memo),
                "offset": value.__array_interface__["data"][0]
                - root.__array_interface__["data"][0],
                "shape": list(value.shape),
                "strides": list(value.strides),
                "dtype": value.dtype.str,
                "writeable": bool(value.flags.writeable),
            }
        if value.dtype.hasobject:
            return {
                "id": key,
                "list": [_encode(v, memo) for v in value.tolist()],
                "object_array": True,
            }
        return {"id": key, "array": value.copy()}
    if kind in (list, tuple):
        return {"id": key, kind.__name__: [_encode(v, memo) for v in value]}
    if kind is dict:
        return {"id": key, "dict": [[_encode(k, memo), _encode(v, memo)] for k, v in value.items()]}
    if ours:
        attrs = {
            name: _encode(v, memo)
            for name, v in vars(value).items()
            if name not in _SKIPPED_ATTRIBUTES
        }
        node = {"id": key, "object": kind.__qualname__, "attrs": attrs}
        if isinstance(value, list):  # cma's recombination weights are a list subclass
            node["items"] = [_encode(v, memo) for v in value]
        elif isinstance(value, dict):
            node["dict"] = [[_encode(k, memo), _encode(v, memo)] for k, v in value.items()]
        return node
    raise TypeError(f"cannot save a {kind.__module__}.{kind.__qualname__} of cma's state")


def _decode(node: Any, fresh: Any, memo: dict[int, Any]) -> Any:
    """The value of an :func:`_encode` node, written into ``fresh`` where it is an object.

    Objects are never created from the state: a cma object node must match the class of
    the fresh strategy's object at the same place, whose attributes are then overwritten.
    """
    if not isinstance(node, dict):
        if node is None or isinstance(node, bool | int | float | str):
            return node
        raise TypeError(f"unexpected {type(node).__name__} in the state")
    if "skip" in node:
        return fresh
    if "ref" in node:
        return memo[node["ref"]]
    if "scalar" in node:
        return np.dtype(node["scalar"]).type(node["value"])
    if "range" in node:
        return range(*(int(v) for v in node["range"]))
    key = node["id"]
    if "view" in node:
        base = _decode(node["view"], None, memo)
        view = np.ndarray(
            tuple(node["shape"]),
            np.dtype(node["dtype"]),
            buffer=base,
            offset=int(node["offset"]),
            strides=tuple(node["strides"]),
        )
        view.flags.writeable = bool(node["writeable"]) and base.flags.writeable
        memo[key] = view
        return view
    if "array" in node:
        array = np.array(node["array"])
        if array.dtype.hasobject:
            raise TypeError("an array of Python objects in the state")
        memo[key] = array
        return array
    if "list" in node:
        items: list[Any] = []
        memo[key] = items
        olds = fresh if isinstance(fresh, list) else []
        items.extend(
            _decode(v, olds[i] if i < len(olds) else None, memo) for i, v in enumerate(node["list"])
        )
        if node.get("object_array"):
            memo[key] = np.array(items, dtype=object)
            return memo[key]
        return items
    if "tuple" in node:
        olds = fresh if isinstance(fresh, tuple) else ()
        memo[key] = tuple(
            _decode(v, olds[i] if i < len(olds) else None, memo)
            for i, v in enumerate(node["tuple"])
        )
        return memo[key]
    if "dict" in node and "object" not in node:
        out: dict[Any, Any] = {}
        memo[key] = out
        olds = fresh if isinstance(fresh, dict) else {}
        for k, v in node["dict"]:
            k = _decode(k, None, memo)
            out[k] = _decode(v, olds.get(k), memo)
        return out
    if fresh is None and node["object"] in _CREATED_LATER:
        fresh = _CREATED_LATER[node["object"]]()
    if type(fresh).__qualname__ != node["object"]:
        raise TypeError(
            f"the state has a {node['object']} where cma has {type(fresh).__qualname__}"
        )
    memo[key] = fresh
    attributes = vars(fresh)
    for name, v in node["attrs"].items():
        attributes[name] = _decode(v, attributes.get(name), memo)
    if "items" in node:
        olds = list(fresh)
        fresh[:] = [
            _decode(v, olds[i] if i < len(olds) else None, memo)
            for i, v in enumerate(node["items"])
        ]
    if "dict" in node:
        olds = dict(fresh)
        fresh.clear()
        for k, v in node["dict"]:
            k = _decode(k, None, memo)
            fresh[k] = _decode(v, olds.get(k), memo)
    if isinstance(fresh, SolutionDict):
        _rehash(fresh)
    return fresh


def _rehash(archive: SolutionDict) -> None:
    """Key a loaded cma archive by this process's hashes of its solutions.

    cma keys its archives of sent solutions by ``hash(x.tobytes())``, which Python salts
    per process; with the saving process's keys, ``tell`` would not find the genotypes it
    sent and would recompute them, ending bit-identical continuation.
    """
    new = {old: archive.key(x) for old, x in archive._unhashed_keys.items()}
    archive.data = {new.get(k, k): v for k, v in archive.data.items()}
    archive.data_with_same_key = {new.get(k, k): v for k, v in archive.data_with_same_key.items()}
    archive._unhashed_keys = {new[k]: x for k, x in archive._unhashed_keys.items()}
