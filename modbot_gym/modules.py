"""The modules a body is built of, and the trees they make: plain data, no MuJoCo.

The first part of :mod:`modbot_gym.body`, whose docstring is the manual of the three
kinds of module, their faces and rotations and the limits on a body: :class:`Module`
(one module and the subtree it carries) with its constructors :func:`core`,
:func:`brick` and :func:`hinge`, :data:`FACES` and :data:`ROTATIONS`, the limits
:data:`MAX_MODULES` and :data:`MAX_DEPTH` with :func:`check_limits`, and
:class:`BodySpecError`, the error of every invalid body. Every name of its ``__all__``
is importable from :mod:`modbot_gym.body` too, where the rest of the project imports it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

__all__ = [
    "FACES",
    "FACE_YAW",
    "MAX_DEPTH",
    "MAX_MODULES",
    "ROTATIONS",
    "BodySpecError",
    "Module",
    "brick",
    "check_limits",
    "core",
    "hinge",
]

Kind = Literal["core", "brick", "hinge"]
#: A module's path: the faces taken from the core (``()`` is the core).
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


def path_str(path: Path) -> str:
    """A path as the errors write it: ``("R", "F")`` is ``C.R.F``."""
    return ".".join(("C", *path))


def too_large() -> BodySpecError:
    """The error of a body of more than :data:`MAX_MODULES` modules."""
    return BodySpecError(f"the body has more than MAX_MODULES = {MAX_MODULES} modules")


def too_deep(path: Path, position: int | None = None) -> BodySpecError:
    """The error of a module deeper than :data:`MAX_DEPTH`, at ``path`` (or ``position``)."""
    return BodySpecError(
        f"the body is deeper than MAX_DEPTH = {MAX_DEPTH} modules from the core",
        position=position,
        path=path_str(path[: MAX_DEPTH + 1]) if position is None else None,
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
            raise too_large()
        if len(path) > MAX_DEPTH:
            raise too_deep(path)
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
