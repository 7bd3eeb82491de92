"""The reader of CMA-ES states saved before they were plain data (pycma's object graph).

Until then :meth:`CMAESOptimiser.state_dict
<baselines.optimisers.cmaes.CMAESOptimiser.state_dict>` saved the whole
``cma.CMAEvolutionStrategy`` by reflection: every attribute of every pycma object,
arrays as arrays, shared objects as references (``{"id": n}`` and ``{"ref": n}``). Model
files (``model.zip``) of such runs still load: :func:`load_legacy_strategy` writes such
a state into a fresh strategy of the same settings, the way it was read then. Nothing is
created from the state but numbers, arrays, lists and dicts: each pycma object node must
match the class of the fresh strategy's object at its place. New states are never
written in this format.
"""

from __future__ import annotations

from typing import Any

import cma
import numpy as np
from cma.utilities.utils import BlancClass, ElapsedWCTime, SolutionDict

__all__ = ["is_legacy_state", "load_legacy_strategy"]

#: The pycma classes that a strategy creates only once it runs (its timer, plain records),
#: made here with no arguments where a fresh strategy has none yet.
_CREATED_LATER = {"ElapsedWCTime": ElapsedWCTime, "BlancClass": BlancClass}


def is_legacy_state(state: dict[str, Any]) -> bool:
    """Whether a CMA-ES state is of the object-graph format (it has no ``version``)."""
    return "version" not in state and isinstance(state.get("strategy"), dict)


def load_legacy_strategy(state: dict[str, Any], es: cma.CMAEvolutionStrategy) -> Any:
    """Write a legacy state's strategy into ``es``; returns its pending candidates.

    Args:
        state: a CMA-ES state of the object-graph format (:func:`is_legacy_state`).
        es: a fresh strategy made from the state's settings; it is overwritten.

    Returns:
        The list of candidates asked and not told when it was saved, or None.

    Raises:
        ValueError: the state does not fit the strategy of the installed pycma.
    """
    memo: dict[int, Any] = {}
    try:
        _decode(state["strategy"], es, memo)
        return _decode(state["pending"], None, memo)
    except (KeyError, TypeError, AttributeError, ValueError) as exc:
        raise ValueError(f"the CMA-ES state does not fit cma {cma.__version__}: {exc}") from None


def _decode(node: Any, fresh: Any, memo: dict[int, Any]) -> Any:
    """The value of a node, written into ``fresh`` where it is a pycma object."""
    if not isinstance(node, dict):
        if node is None or isinstance(node, bool | int | float | str):
            return node
        raise TypeError(f"unexpected {type(node).__name__} in the state")
    if "skip" in node:  # options, logger, functions: the fresh strategy's are kept
        return fresh
    if "ref" in node:
        return memo[node["ref"]]
    if "scalar" in node:
        return np.dtype(node["scalar"]).type(node["value"])
    if "range" in node:
        return range(*(int(v) for v in node["range"]))
    key = node["id"]
    if "view" in node:  # a view of another array (cma's dC, the diagonal of its C)
        return _decode_view(node, memo)
    if "array" in node:
        array = np.array(node["array"])
        if array.dtype.hasobject:
            raise TypeError("an array of Python objects in the state")
        memo[key] = array
        return array
    if "list" in node:
        return _decode_list(node, fresh, memo)
    if "tuple" in node:
        olds = fresh if isinstance(fresh, tuple) else ()
        memo[key] = tuple(_decode(v, _at(olds, i), memo) for i, v in enumerate(node["tuple"]))
        return memo[key]
    if "dict" in node and "object" not in node:
        out: dict[Any, Any] = {}
        memo[key] = out
        _decode_items(node["dict"], fresh if isinstance(fresh, dict) else {}, out, memo)
        return out
    return _decode_object(node, fresh, memo)


def _at(olds: Any, i: int) -> Any:
    return olds[i] if i < len(olds) else None


def _decode_view(node: dict[str, Any], memo: dict[int, Any]) -> np.ndarray:
    base = _decode(node["view"], None, memo)
    view = np.ndarray(
        tuple(node["shape"]),
        np.dtype(node["dtype"]),
        buffer=base,
        offset=int(node["offset"]),
        strides=tuple(node["strides"]),
    )
    view.flags.writeable = bool(node["writeable"]) and base.flags.writeable
    memo[node["id"]] = view
    return view


def _decode_list(node: dict[str, Any], fresh: Any, memo: dict[int, Any]) -> Any:
    items: list[Any] = []
    memo[node["id"]] = items
    olds = fresh if isinstance(fresh, list) else []
    items.extend(_decode(v, _at(olds, i), memo) for i, v in enumerate(node["list"]))
    if node.get("object_array"):
        memo[node["id"]] = np.array(items, dtype=object)
    return memo[node["id"]]


def _decode_items(pairs: list, olds: dict, out: dict, memo: dict[int, Any]) -> None:
    for k, v in pairs:
        k = _decode(k, None, memo)
        out[k] = _decode(v, olds.get(k), memo)


def _decode_object(node: dict[str, Any], fresh: Any, memo: dict[int, Any]) -> Any:
    if fresh is None and node["object"] in _CREATED_LATER:
        fresh = _CREATED_LATER[node["object"]]()
    if type(fresh).__qualname__ != node["object"]:
        raise TypeError(
            f"the state has a {node['object']} where cma has {type(fresh).__qualname__}"
        )
    memo[node["id"]] = fresh
    attributes = vars(fresh)
    for name, v in node["attrs"].items():
        attributes[name] = _decode(v, attributes.get(name), memo)
    if "items" in node:  # cma's recombination weights are a list subclass
        olds = list(fresh)
        fresh[:] = [_decode(v, _at(olds, i), memo) for i, v in enumerate(node["items"])]
    if "dict" in node:
        olds = dict(fresh)
        fresh.clear()
        _decode_items(node["dict"], olds, fresh, memo)
    if isinstance(fresh, SolutionDict):
        _rehash(fresh)
    return fresh


def _rehash(archive: SolutionDict) -> None:
    """Key a loaded pycma archive by this process's hashes of its solutions.

    pycma keys its archives of sent solutions by ``hash(x.tobytes())``, which Python
    salts per process; with the saving process's keys, ``tell`` would not find the
    genotypes it sent and would recompute them, ending bit-identical continuation.
    """
    new = {old: archive.key(x) for old, x in archive._unhashed_keys.items()}
    archive.data = {new.get(k, k): v for k, v in archive.data.items()}
    archive.data_with_same_key = {new.get(k, k): v for k, v in archive.data_with_same_key.items()}
    archive._unhashed_keys = {new[k]: x for k, x in archive._unhashed_keys.items()}
