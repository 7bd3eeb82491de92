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
"""

from __future__ import annotations

import itertools
from collections import deque
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any, Literal

import numpy as np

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

Kind = Literal["core", "brick", "hinge"]
Path = tuple[str, ...]

#: The faces of each kind of module, in the order used for printing and traversal.
FACES: dict[str, tuple[str, ...]] = {
    "core": ("F", "R", "Bk", "L"),
    "brick": ("F", "R", "L"),
    "hinge": ("F",),
}
#: The allowed rotations, in degrees.
ROTATIONS: tuple[int, ...] = (0, 90, -90, 180)
#: Yaw of each face about the parent's up axis, in degrees (+90 turns +x into +y).
FACE_YAW: dict[str, int] = {"F": 0, "L": 90, "Bk": 180, "R": -90}

#: Most modules of a body, core included. The suite's largest robot has 25 and
#: ``zoo.generate`` makes at most 30 by default; at 64 every body builds and steps in
#: the arena :func:`modbot_gym.model.build_spec` sizes (a 63-hinge chain, the worst case:
#: 191 geoms, 69 dofs, under 3 MB of arena while it walks), and a body's collision
#: pairs (MuJoCo's memory grows with their square) stay a few thousand.
MAX_MODULES = 64
#: Deepest module, in faces from the core. The suite's deepest is 15. Each level costs
#: the parser and the model builder a few Python frames (far from the recursion limit
#: of 1000) and MuJoCo, where it is a hinge, one more nested body.
MAX_DEPTH = 32

_LETTER = {"core": "C", "brick": "B", "hinge": "H"}
_KIND = {letter: kind for kind, letter in _LETTER.items()}


class BodySpecError(ValueError):
    """An invalid body: the message says what is wrong and where.

    Attributes:
        position: character position in the one-line spec (0-based), if known.
        path: path of the offending module (``"C.R.F"``), if known.
    """

    def __init__(self, message: str, *, position: int | None = None, path: str | None = None):
        where = []
        if position is not None:
            where.append(f"at position {position}")
        if path is not None:
            where.append(f"at {path}")
        super().__init__(f"{message} ({', '.join(where)})" if where else message)
        self.position = position
        self.path = path


def _path_str(path: Path) -> str:
    return ".".join(("C", *path))


def _too_large() -> BodySpecError:
    return BodySpecError(f"the body has more than MAX_MODULES = {MAX_MODULES} modules")


def _too_deep(path: Path, position: int | None = None) -> BodySpecError:
    return BodySpecError(
        f"the body is deeper than MAX_DEPTH = {MAX_DEPTH} modules from the core",
        position=position,
        path=_path_str(path[: MAX_DEPTH + 1]) if position is None else None,
    )


def check_limits(root: Module) -> None:
    """Refuse a tree of more than MAX_MODULES modules or deeper than MAX_DEPTH.

    Iterative, so that a tree of any depth gets this error and not a RecursionError.

    Raises:
        BodySpecError: naming the limit.
    """
    stack: list[tuple[Module, Path]] = [(root, ())]
    count = 0
    while stack:
        module, path = stack.pop()
        count += 1
        if count > MAX_MODULES:
            raise _too_large()
        if len(path) > MAX_DEPTH:
            raise _too_deep(path)
        stack.extend((child, (*path, face)) for face, child in module.children)


@dataclass(frozen=True)
class Module:
    """One module and the subtree it carries.

    Attributes:
        kind: ``"core"``, ``"brick"`` or ``"hinge"``.
        rotation: degrees about the module's outward axis (0 for the core).
        children: ``(face, module)`` pairs in the order of :data:`FACES`.
    """

    kind: Kind
    rotation: int = 0
    children: tuple[tuple[str, Module], ...] = ()

    def __post_init__(self) -> None:
        # Validation that needs the position in a tree is done by Body; here only the
        # local facts, so that a Module is always well formed.
        if self.kind not in FACES:
            raise BodySpecError(
                f"unknown module kind {self.kind!r} (expected core, brick or hinge)"
            )
        bad_type = isinstance(self.rotation, bool) or not isinstance(self.rotation, int)
        if bad_type or self.rotation not in ROTATIONS or (self.kind == "core" and self.rotation):
            allowed = "0" if self.kind == "core" else "0, 90, -90, 180"
            raise BodySpecError(f"{self.kind} rotation {self.rotation!r} is not one of {allowed}")
        faces = [face for face, _ in self.children]
        for face in faces:
            if face not in FACES[self.kind]:
                raise BodySpecError(
                    f"a {self.kind} has no face {face!r} (it has {', '.join(FACES[self.kind])})"
                )
        if len(set(faces)) != len(faces):
            dup = next(f for f in faces if faces.count(f) > 1)
            raise BodySpecError(f"face {dup!r} of a {self.kind} is used twice")
        for _, child in self.children:
            if child.kind == "core":
                raise BodySpecError("a core can only be the root of a body")
        order = FACES[self.kind]
        object.__setattr__(
            self, "children", tuple(sorted(self.children, key=lambda fc: order.index(fc[0])))
        )

    def child(self, face: str) -> Module | None:
        """The module on ``face``, or None."""
        return dict(self.children).get(face)


def core(**faces: Module) -> Module:
    """A core with modules on its faces: ``core(F=hinge(0, brick(0)))``."""
    return Module("core", 0, tuple(faces.items()))


def brick(rotation: int = 0, **faces: Module) -> Module:
    """A brick at ``rotation`` degrees with modules on its faces ``F``, ``R``, ``L``."""
    return Module("brick", rotation, tuple(faces.items()))


def hinge(rotation: int = 0, child: Module | None = None) -> Module:
    """An active hinge at ``rotation`` degrees, optionally carrying ``child``."""
    return Module("hinge", rotation, (("F", child),) if child is not None else ())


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
                    f"two modules in grid cell {cell}: {_path_str(occupied[cell])} and "
                    f"{_path_str(path)}",
                    position=pos,
                    path=_path_str(path),
                )
            occupied[cell] = path

    # ------------------------------------------------------------------ construction
    @classmethod
    def parse(cls, spec: str) -> Body:
        """Parse the one-line notation; raises :class:`BodySpecError` naming the position."""
        if not isinstance(spec, str):
            raise BodySpecError(f"a body spec must be a string, not {type(spec).__name__}")
        parser = _Parser(spec.strip())
        root = parser.parse()
        return cls(root, parser.positions)

    @classmethod
    def from_dict(cls, data: Any) -> Body:
        """Build from the form :meth:`to_dict` returns.

        Raises:
            BodySpecError: for any other value, JSON's or not, naming the path in the
                tree (``C.F.R``) where it goes wrong.
        """
        return cls(_module_from_dict(data, (), [0]))

    def to_dict(self) -> dict[str, Any]:
        """A JSON-able dict: ``{"module": "core", "children": {"F": {...}}}``.

        Bricks and hinges also carry ``"rotation"`` in degrees; a hinge's one child is
        under the face ``"F"``.
        """
        return _module_to_dict(self.root)

    def __str__(self) -> str:
        return _format(self.root)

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
                raise BodySpecError("no module at this path", path=_path_str(tuple(p)))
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


# ------------------------------------------------------------------------- notation
def _format(module: Module) -> str:
    letter = _LETTER[module.kind]
    if module.kind == "core":
        head = letter
    else:
        head = f"{letter}{module.rotation}"
    if module.kind == "hinge":
        child = module.child("F")
        return head if child is None else f"{head}-{_format(child)}"
    if not module.children:
        return head
    return head + "[" + ",".join(f"{face}:{_format(c)}" for face, c in module.children) + "]"


class _Parser:
    """Recursive-descent parser that records where every module starts."""

    def __init__(self, text: str):
        self.text = text
        self.i = 0
        self.positions: dict[Path, int] = {}

    def error(self, message: str, position: int | None = None) -> BodySpecError:
        return BodySpecError(message, position=self.i if position is None else position)

    def peek(self) -> str:
        return self.text[self.i] if self.i < len(self.text) else ""

    def expect(self, char: str, what: str) -> None:
        if self.peek() != char:
            found = repr(self.peek()) if self.peek() else "end of input"
            raise self.error(f"expected {char!r} {what}, found {found}")
        self.i += 1

    def parse(self) -> Module:
        if not self.text:
            raise BodySpecError("empty body spec", position=0)
        if self.peek() != "C":
            raise self.error("a body must start with the core 'C'")
        root = self.module((), parent=None)
        if self.i != len(self.text):
            raise self.error(f"unexpected {self.peek()!r} after the end of the body")
        return root

    def module(self, path: Path, parent: str | None) -> Module:
        start = self.i
        # The limits before the recursion goes deeper: no spec reaches a RecursionError.
        if len(path) > MAX_DEPTH:
            raise _too_deep(path, start)
        if len(self.positions) >= MAX_MODULES:
            raise BodySpecError(_too_large().args[0], position=start)
        letter = self.peek()
        if letter not in _KIND:
            found = repr(letter) if letter else "end of input"
            raise self.error(f"expected a module letter (C, B or H), found {found}")
        kind = _KIND[letter]
        if kind == "core" and parent is not None:
            raise self.error("a core can only be the root of a body")
        self.positions[path] = start
        self.i += 1
        rotation = 0 if kind == "core" else self.rotation(kind)
        children: list[tuple[str, Module]] = []
        if kind == "hinge":
            if self.peek() == "[":
                raise self.error("a hinge carries one module, written after '-', not a [...] list")
            if self.peek() == "-":
                self.i += 1
                children.append(("F", self.module((*path, "F"), parent=kind)))
        elif self.peek() == "[":
            self.i += 1
            used: set[str] = set()
            while True:
                face_pos = self.i
                face = self.face(kind)
                if face in used:
                    raise self.error(f"face {face!r} of this {kind} is used twice", face_pos)
                used.add(face)
                self.expect(":", f"after face {face!r}")
                children.append((face, self.module((*path, face), parent=kind)))
                if self.peek() == ",":
                    self.i += 1
                    continue
                self.expect("]", f"or ',' to close the faces of the {kind}")
                break
        try:
            return Module(kind, rotation, tuple(children))
        except BodySpecError as exc:  # local facts already checked; keep the position
            raise BodySpecError(str(exc), position=start) from None

    def rotation(self, kind: str) -> int:
        start = self.i
        if self.peek() == "-":
            self.i += 1
        while self.peek().isdigit():
            self.i += 1
        token = self.text[start : self.i]
        if token not in {str(r) for r in ROTATIONS}:
            shown = repr(token) if token else "nothing"
            raise self.error(
                f"{kind} rotation must be 0, 90, -90 or 180 degrees, found {shown}", start
            )
        return int(token)

    def face(self, kind: str) -> str:
        start = self.i
        if self.text.startswith("Bk", self.i):
            face = "Bk"
        else:
            face = self.peek()
        if face not in FACE_YAW:
            found = repr(face) if face else "end of input"
            raise self.error(f"expected a face (F, R, Bk or L), found {found}", start)
        if face not in FACES[kind]:
            raise self.error(
                f"a {kind} has no face {face!r} (it has {', '.join(FACES[kind])})", start
            )
        self.i += len(face)
        return face


# ------------------------------------------------------------------------ dict form
def _module_to_dict(module: Module) -> dict[str, Any]:
    out: dict[str, Any] = {"module": module.kind}
    if module.kind != "core":
        out["rotation"] = module.rotation
    if module.children:
        out["children"] = {face: _module_to_dict(c) for face, c in module.children}
    return out


def _module_from_dict(data: Any, path: Path, count: list[int]) -> Module:
    """The module of ``data`` at ``path``; ``count`` holds the modules read so far.

    Any value (what ``json.load`` gives, a dict with other keys or values than strings)
    is either a module or a :class:`BodySpecError` naming the path. The limits are
    checked as the modules are read, so that a dict sharing one subtree between many
    faces (3 ** MAX_DEPTH modules to visit) is refused at once too.
    """
    if len(path) > MAX_DEPTH:
        raise _too_deep(path)
    count[0] += 1
    if count[0] > MAX_MODULES:
        raise _too_large()
    where = _path_str(path)
    if not isinstance(data, dict):
        raise BodySpecError(f"a module must be a dict, not {type(data).__name__}", path=where)
    unknown = [key for key in data if key not in ("module", "rotation", "children")]
    if unknown:
        names = ", ".join(sorted(repr(key) for key in unknown))
        raise BodySpecError(
            f"unknown keys {names} (a module has 'module', 'rotation', 'children')", path=where
        )
    kind = data.get("module")
    if not isinstance(kind, str) or kind not in FACES:
        raise BodySpecError(f"unknown module {kind!r} (expected core, brick or hinge)", path=where)
    if kind == "core" and path:
        raise BodySpecError("a core can only be the root of a body", path=where)
    rotation = data.get("rotation", 0)
    children = data.get("children", {})
    if not isinstance(children, dict):
        raise BodySpecError("'children' must be a dict of face to module", path=where)
    for face in children:
        if not isinstance(face, str) or face not in FACES[kind]:
            raise BodySpecError(
                f"a {kind} has no face {face!r} (it has {', '.join(FACES[kind])})", path=where
            )
    try:
        return Module(
            kind,
            rotation,
            tuple((f, _module_from_dict(c, (*path, f), count)) for f, c in children.items()),
        )
    except BodySpecError as exc:
        if exc.path is not None:
            raise
        raise BodySpecError(str(exc), path=where) from None
