"""The one-line notation of a body, and its dict form: reading and writing them.

The second part of :mod:`modbot_gym.body` (whose docstring gives the notation's grammar),
on the modules of :mod:`modbot_gym.modules`: :func:`parse_module` reads a one-line spec
into a :class:`~modbot_gym.modules.Module` tree and the character position of every
module in it, :func:`format_module` writes one, and :func:`module_from_dict` and
:func:`module_to_dict` do the same for the JSON-able dict form. Every error is a
:class:`~modbot_gym.modules.BodySpecError` naming where it is: a character position in
the spec, or a path in the dict. :class:`~modbot_gym.body.Body` reads and writes through
these functions (:meth:`~modbot_gym.body.Body.parse`, ``str(body)``,
:meth:`~modbot_gym.body.Body.from_dict`, :meth:`~modbot_gym.body.Body.to_dict`).
"""

from __future__ import annotations

from typing import Any

from modbot_gym.modules import (
    FACE_YAW,
    FACES,
    MAX_DEPTH,
    MAX_MODULES,
    ROTATIONS,
    BodySpecError,
    Module,
    Path,
    path_str,
    too_deep,
    too_large,
)

__all__ = ["format_module", "module_from_dict", "module_to_dict", "parse_module"]

_LETTER = {"core": "C", "brick": "B", "hinge": "H"}
_KIND = {letter: kind for kind, letter in _LETTER.items()}


def parse_module(spec: str) -> tuple[Module, dict[Path, int]]:
    """Read the one-line notation.

    Args:
        spec: a body's one-line spec, without surrounding white space.

    Returns:
        The tree's root (a core), and the character position (0-based) where each
        module starts in ``spec``, by path.

    Raises:
        BodySpecError: naming the position of the first error.
    """
    parser = _Parser(spec)
    root = parser.parse()
    return root, parser.positions


def format_module(module: Module) -> str:
    """The one-line notation of ``module`` and the subtree it carries."""
    letter = _LETTER[module.kind]
    if module.kind == "core":
        head = letter
    else:
        head = f"{letter}{module.rotation}"
    if module.kind == "hinge":
        child = module.child("F")
        return head if child is None else f"{head}-{format_module(child)}"
    if not module.children:
        return head
    return head + "[" + ",".join(f"{face}:{format_module(c)}" for face, c in module.children) + "]"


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
            raise too_deep(path, start)
        if len(self.positions) >= MAX_MODULES:
            raise BodySpecError(too_large().args[0], position=start)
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


def module_from_dict(data: Any) -> Module:
    """The module tree of the dict form (:meth:`Body.to_dict <modbot_gym.body.Body.to_dict>`).

    Raises:
        BodySpecError: for any other value, JSON's or not, naming the path in the tree
            (``C.F.R``) where it goes wrong.
    """
    return _module_from_dict(data, (), [0])


def module_to_dict(module: Module) -> dict[str, Any]:
    """The dict form of ``module`` and the subtree it carries (:meth:`Body.to_dict
    <modbot_gym.body.Body.to_dict>`)."""
    out: dict[str, Any] = {"module": module.kind}
    if module.kind != "core":
        out["rotation"] = module.rotation
    if module.children:
        out["children"] = {face: module_to_dict(c) for face, c in module.children}
    return out


def _module_from_dict(data: Any, path: Path, count: list[int]) -> Module:
    """The module of ``data`` at ``path``; ``count`` holds the modules read so far.

    Any value (what ``json.load`` gives, a dict with other keys or values than strings)
    is either a module or a :class:`BodySpecError` naming the path. The limits are
    checked as the modules are read, so that a dict sharing one subtree between many
    faces (3 ** MAX_DEPTH modules to visit) is refused at once too.
    """
    if len(path) > MAX_DEPTH:
        raise too_deep(path)
    count[0] += 1
    if count[0] > MAX_MODULES:
        raise too_large()
    where = path_str(path)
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
