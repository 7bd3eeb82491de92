"""Model files that hold only arrays and JSON, so that loading one never runs code.

A model file is a zip of two members:

================  ==================================================================
member            what it holds
================  ==================================================================
``state.json``    everything but arrays: settings, counters, random generator states
``params.npz``    every array, read with ``np.load(allow_pickle=False)``
================  ==================================================================

Arrays inside the state are replaced by ``{"__array__": "<name>"}`` and the name's entry
of ``params.npz`` (:func:`split_arrays`, :func:`join_arrays`). Neither member can hold
a Python object, so a doctored file can at worst fail to load, with a ``ValueError``
that names it. SB3's own ``save``/``load`` pickle part of the model instead.
"""

from __future__ import annotations

import io
import json
import zipfile
from pathlib import Path
from typing import Any, BinaryIO

import numpy as np

from modbot_gym.files import RefusedFileError, loads_json, open_regular, write_file

__all__ = [
    "MAX_MEMBER_BYTES",
    "MAX_STATE_BYTES",
    "join_arrays",
    "read_archive",
    "read_member",
    "split_arrays",
]

#: The largest member read from a model file, and the largest model file: CMA-ES's
#: covariance for the ANN of the largest suite robot (about 3000 parameters) is 74 MB.
MAX_MEMBER_BYTES = 256 << 20
#: The largest ``state.json`` read: settings and counters, arrays apart, are a few KiB.
MAX_STATE_BYTES = 16 << 20

STATE, PARAMS = "state.json", "params.npz"


def split_arrays(tree: Any) -> tuple[Any, dict[str, np.ndarray]]:
    """``tree`` with every numpy array replaced by a reference, and the arrays by name.

    Raises:
        TypeError: the tree holds something that is neither JSON nor an array of numbers
            (named by its path in the tree).
    """
    arrays: dict[str, np.ndarray] = {}

    def walk(value: Any, where: str) -> Any:
        if isinstance(value, np.ndarray):
            if value.dtype.hasobject:
                raise TypeError(f"{where}: an array of Python objects cannot be saved")
            name = f"a{len(arrays)}"
            arrays[name] = value
            return {"__array__": name}
        if isinstance(value, np.generic):
            return value.item()
        if isinstance(value, dict):
            for key in value:
                if not isinstance(key, str):
                    raise TypeError(f"{where}: dict key {key!r} is not a string")
            return {key: walk(v, f"{where}.{key}") for key, v in value.items()}
        if isinstance(value, list | tuple):
            return [walk(v, f"{where}[{i}]") for i, v in enumerate(value)]
        if value is None or isinstance(value, bool | int | float | str):
            return value
        raise TypeError(f"{where}: a {type(value).__name__} cannot be saved as JSON")

    return walk(tree, "state"), arrays


def join_arrays(tree: Any, arrays: dict[str, np.ndarray]) -> Any:
    """The inverse of :func:`split_arrays`.

    Raises:
        ValueError: a reference names an array that is not there.
    """
    if isinstance(tree, dict):
        if set(tree) == {"__array__"}:
            name = tree["__array__"]
            if not isinstance(name, str) or name not in arrays:
                raise ValueError(f"the state refers to a missing array {name!r}")
            return arrays[name]
        return {key: join_arrays(v, arrays) for key, v in tree.items()}
    if isinstance(tree, list):
        return [join_arrays(v, arrays) for v in tree]
    return tree


def write_archive(path: str | Path | BinaryIO, state: Any) -> None:
    """Write ``state`` (JSON and numpy arrays, nested) as a model file at ``path``."""
    if isinstance(path, str | Path):  # whole or not at all, never through a link
        write_file(path, lambda file: write_archive(file, state))
        return
    tree, arrays = split_arrays(state)
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        archive.writestr(STATE, json.dumps(tree))
        archive.writestr(PARAMS, buffer.getvalue())


def read_member(path: str | Path | BinaryIO, name: str, limit: int = MAX_MEMBER_BYTES) -> bytes:
    """The bytes of member ``name`` of the zip file at ``path``, at most ``limit``.

    A path is opened only if it is a regular file of at most :data:`MAX_MEMBER_BYTES`
    (:func:`modbot_gym.files.open_regular`: a FIFO is never opened); the member's size
    is checked before it is decompressed.

    Raises:
        ValueError: ``path`` is not such a zip file, has no member ``name``, or the
            member is larger than ``limit``; the message names the file.
    """
    label = path if isinstance(path, str | Path) else "the model file"
    try:
        file = open_regular(path, MAX_MEMBER_BYTES) if isinstance(path, str | Path) else path
        with file, zipfile.ZipFile(file) as archive:
            info = archive.getinfo(name)
            if info.file_size > limit:
                raise ValueError(
                    f"{label}: {name} has {info.file_size} bytes, more than a model's {limit}"
                )
            with archive.open(info) as member:
                data = member.read(limit + 1)
    except KeyError:
        raise ValueError(f"{label}: no {name} in it (not a model file of this project)") from None
    except RefusedFileError as exc:
        raise ValueError(f"{exc} (not a model file)") from None
    except (OSError, zipfile.BadZipFile, EOFError, zipfile.LargeZipFile) as exc:
        raise ValueError(f"{label}: not a readable zip file ({exc})") from None
    if len(data) > limit:
        raise ValueError(f"{label}: {name} is larger than a model's {limit} bytes")
    return data


def read_archive(path: str | Path | BinaryIO) -> Any:
    """The state written by :func:`write_archive` at ``path``; nothing is unpickled.

    Raises:
        ValueError: the file is not such a model file or is damaged; the message names it.
    """
    label = path if isinstance(path, str | Path) else "the model file"
    tree = loads_json(read_member(path, STATE, MAX_STATE_BYTES), f"{label}: {STATE}")
    try:
        with np.load(io.BytesIO(read_member(path, PARAMS)), allow_pickle=False) as npz:
            arrays = {name: npz[name] for name in npz.files}
    except (ValueError, OSError, zipfile.BadZipFile, EOFError) as exc:
        raise ValueError(f"{label}: {PARAMS} is not an archive of plain arrays ({exc})") from None
    try:
        return join_arrays(tree, arrays)
    except ValueError as exc:
        raise ValueError(f"{label}: {exc}") from None
