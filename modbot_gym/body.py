"""Body trees of modular robots: plain data, no MuJoCo.

A body is a tree of three kinds of module (the v1 modules of Revolve2):

========  =======  ===================  ==========================================
module    letter   faces                rotation (degrees about its outward axis)
========  =======  ===================  ==========================================
core      ``C``    F, R, Bk, L          none: the core is the root, at the origin
brick     ``B``    F, R, L              0, 90, -90, 180
hinge     ``H``    F (straight ahead)   0, 90, -90, 180
========  =======  ===================  ==========================================

Core faces point front = +x, right = -y, back = -x, left = +y; a brick's faces are
front (straight on), right and left, its back being where it hangs; a hinge has one
slot straight ahead, called ``F`` here.

The one-line notation (that of ``modbot_gym/bodies/*.txt``)::

    module   := "C" children? | "B" rotation children? | "H" rotation ("-" module)?
    children := "[" face ":" module ("," face ":" module)* "]"
    rotation := "0" | "90" | "-90" | "180"

so ``C[F:H90-B-90[F:H0-B0]]`` is a core whose front face carries a hinge at 90 degrees,
which carries a brick at -90 degrees, whose front face carries a hinge at 0 degrees
carrying a brick at 0 degrees.

A body has at most :data:`MAX_MODULES` modules (core included), none deeper than
:data:`MAX_DEPTH` faces from the core; the parser, :class:`Body` and the MuJoCo builder
all refuse a larger one with a :class:`BodySpecError` naming the limit, before anything
recursive runs.

A module is addressed by its **path**: the faces taken from the core, written
``C.R.F.L`` (core, its right face, the front slot of what hangs there, then its left
face). Every invalid body raises :class:`BodySpecError`, a :class:`ValueError`, whose
message names the problem and where it is (a character position or a path).

This module is :class:`Body`, the whole tree and its geometry, on two parts:
:mod:`modbot_gym.modules` (:class:`Module`, its constructors, the faces, rotations and
limits, :class:`BodySpecError`) and :mod:`modbot_gym.notation` (the one-line notation
and the dict form, read and written). The parts' public names are importable from here,
where the project imports them.
"""

from __future__ import annotations

import itertools
from collections import deque
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

# The tree's parts, re-exported: FACE_YAW and check_limits for the model builder.
from modbot_gym.modules import (
    FACE_YAW,
    FACES,
    MAX_DEPTH,
    MAX_MODULES,
    ROTATIONS,
    BodySpecError,
    Module,
    Path,
    brick,
    check_limits,
    core,
    hinge,
    path_str,
)
from modbot_gym.notation import format_module, module_from_dict, module_to_dict, parse_module

__all__ = [
    "FACES",
    "MAX_DEPTH",
    "MAX_MODULES",
    "ROTATIONS",
    "Body",
    "BodySpecError",
    "Module",
    "brick",
    "core",
    "hinge",
]


def _rot_z(deg: int) -> np.ndarray:
    c, s = {0: (1, 0), 90: (0, 1), 180: (-1, 0), -90: (0, -1)}[deg]
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]], dtype=int)


def _rot_x(deg: int) -> np.ndarray:
    c, s = {0: (1, 0), 90: (0, 1), 180: (-1, 0), -90: (0, -1)}[deg]
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]], dtype=int)


@dataclass(frozen=True)
class Body:
    """A valid body tree with the queries controllers and models need.

    Build one with :meth:`parse` (the one-line notation), :meth:`from_dict` (the
    JSON-able form) or from a :class:`Module` tree whose root is a core. ``str(body)``
    prints the one-line notation; ``Body.parse(str(body)) == body``.
    """

    root: Module
    # Character position of each module in the string it was parsed from, so that
    # tree-level errors (two modules in one cell) can name the position too.
    _positions: dict[Path, int] | None = field(default=None, compare=False, repr=False)

    def __post_init__(self) -> None:
        if not isinstance(self.root, Module) or self.root.kind != "core":
            raise BodySpecError("the root of a body must be a core", path="C")
        check_limits(self.root)
        occupied: dict[tuple[int, int, int], Path] = {}
        for path, (cell, _) in self._cells_and_orientations.items():
            if cell in occupied:
                pos = self._positions.get(path) if self._positions else None
                raise BodySpecError(
                    f"two modules in grid cell {cell}: {path_str(occupied[cell])} and "
                    f"{path_str(path)}",
                    position=pos,
                    path=path_str(path),
                )
            occupied[cell] = path

    # ------------------------------------------------------------------ construction
    @classmethod
    def parse(cls, spec: str) -> Body:
        """Parse the one-line notation; raises :class:`BodySpecError` naming the position."""
        if not isinstance(spec, str):
            raise BodySpecError(f"a body spec must be a string, not {type(spec).__name__}")
        root, positions = parse_module(spec.strip())
        return cls(root, positions)

    @classmethod
    def from_dict(cls, data: Any) -> Body:
        """Build from the form :meth:`to_dict` returns.

        Raises:
            BodySpecError: for any other value, JSON's or not, naming the path in the
                tree (``C.F.R``) where it goes wrong.
        """
        return cls(module_from_dict(data))

    def to_dict(self) -> dict[str, Any]:
        """A JSON-able dict: ``{"module": "core", "children": {"F": {...}}}``.

        Bricks and hinges also carry ``"rotation"`` in degrees; a hinge's one child is
        under the face ``"F"``.
        """
        return module_to_dict(self.root)

    def __str__(self) -> str:
        return format_module(self.root)

    # ---------------------------------------------------------------------- queries
    @cached_property
    def modules(self) -> dict[Path, Module]:
        """Every module by path, in depth-first pre-order (faces in :data:`FACES` order)."""
        out: dict[Path, Module] = {}

        def walk(module: Module, path: Path) -> None:
            out[path] = module
            for face, child in module.children:
                walk(child, (*path, face))

        walk(self.root, ())
        return out

    @cached_property
    def hinges(self) -> tuple[Path, ...]:
        """Paths of the hinges, in the order of actions, observations and controllers.

        The order is depth-first pre-order from the core, faces in :data:`FACES`
        order: stable for a given body, whatever way it was written.
        """
        return tuple(p for p, m in self.modules.items() if m.kind == "hinge")

    @property
    def num_hinges(self) -> int:
        return len(self.hinges)

    def tree_distance(self, a: Path, b: Path) -> int:
        """Edges between two modules in the tree (every module on the way is a hop)."""
        for p in (a, b):
            if tuple(p) not in self.modules:
                raise BodySpecError("no module at this path", path=path_str(tuple(p)))
        common = len(list(itertools.takewhile(lambda ab: ab[0] == ab[1], zip(a, b))))
        return len(a) + len(b) - 2 * common

    def neighbour_pairs(self, max_distance: int = 2) -> tuple[tuple[int, int], ...]:
        """Pairs ``(i, j)``, ``i < j``, of hinge indices at tree distance <= max_distance."""
        hs = self.hinges
        return tuple(
            (i, j)
            for i, j in itertools.combinations(range(len(hs)), 2)
            if self.tree_distance(hs[i], hs[j]) <= max_distance
        )

    @cached_property
    def _cells_and_orientations(self) -> dict[Path, tuple[tuple[int, int, int], np.ndarray]]:
        out: dict[Path, tuple[tuple[int, int, int], np.ndarray]] = {}
        queue = deque([((), self.root, np.zeros(3, dtype=int), np.eye(3, dtype=int))])
        while queue:
            path, module, cell, orient = queue.popleft()
            out[path] = (tuple(int(c) for c in cell), orient)
            for face, child in module.children:
                facing = orient @ _rot_z(FACE_YAW[face])
                child_cell = cell + facing[:, 0]  # one step out of the face
                child_orient = facing @ _rot_x(child.rotation)
                queue.append(((*path, face), child, child_cell, child_orient))
        return out

    def cell_beyond(self, path: Path, face: str) -> tuple[int, int, int]:
        """The grid cell a module on ``face`` of the module at ``path`` occupies."""
        cell, orient = self._cells_and_orientations[tuple(path)]
        step = (orient @ _rot_z(FACE_YAW[face]))[:, 0]
        return tuple(int(c) for c in np.add(cell, step))

    def grid_cells(self) -> dict[Path, tuple[int, int, int]]:
        """The integer grid cell of every module; the core is ``(0, 0, 0)``.

        Every module is one cell from its parent in the direction of the face it
        hangs on (which the parent's rotations may turn up or down).
        """
        return {p: c for p, (c, _) in self._cells_and_orientations.items()}
