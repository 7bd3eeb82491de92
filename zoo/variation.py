"""Random bodies and variation operators that only ever produce valid bodies.

A body is *valid* here when :class:`modbot_gym.body.Body` accepts it (no two modules in
one grid cell), it has at most ``max_modules`` modules (core included) and at least one
hinge, and — with ``planar=True``, the default — every module lies in the core's
horizontal layer (grid ``z = 0``), as all of the paper's 20 bodies do. A brick or hinge
may still be rolled (90, -90, 180 degrees); in a planar body a face that a roll turns up
or down simply carries nothing.

========================  ===================================================================
function                  what it does
========================  ===================================================================
:func:`random_body`       grows a body from a lone core by adding modules at free faces
:func:`mutate`            one of: add a module at a free face, remove a subtree, re-rotate
                          a module (the operator drawn uniformly among those that apply)
:func:`crossover`         puts a subtree of ``b`` in place of a subtree of ``a``
:func:`replace_subtree`   the tree edit the others are made of
:func:`free_faces`        the faces where a module could be added
========================  ===================================================================

Everything random is drawn from the :class:`numpy.random.Generator` passed in, in a
fixed order, so the same seed gives the same bodies. Each operator lists its possible
edits, shuffles them and takes the first that gives a valid body, so an edit that would
collide is replaced by another rather than failing.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator

import numpy as np

from modbot_gym.body import FACES, ROTATIONS, Body, BodySpecError, Module
from zoo.descriptors import MAX_MODULES

__all__ = [
    "MUTATIONS",
    "crossover",
    "free_faces",
    "is_valid",
    "mutate",
    "random_body",
    "replace_subtree",
]

Path = tuple[str, ...]

#: The mutation operators, in the order they are drawn from.
MUTATIONS: tuple[str, ...] = ("add", "remove", "rotate")


def replace_subtree(root: Module, path: Path, new: Module | None) -> Module:
    """``root`` with the module at ``path`` (and all it carries) replaced by ``new``.

    ``new=None`` removes the subtree; a path whose last face is empty adds ``new`` there.
    The modules are immutable, so only the modules on the way to ``path`` are rebuilt.

    Raises:
        ValueError: for the empty path (the core cannot be replaced) or a path whose
            parent module does not exist or lacks that face.
    """
    if not path:
        raise ValueError("the core is the root of every body and cannot be replaced")
    face, rest = path[0], path[1:]
    if face not in FACES[root.kind]:
        raise ValueError(f"a {root.kind} has no face {face!r}")
    child = root.child(face)
    if rest:
        if child is None:
            raise ValueError(f"no module on face {face!r} to descend into")
        new = replace_subtree(child, rest, new)
    children = [(f, c) for f, c in root.children if f != face]
    if new is not None:
        children.append((face, new))
    return Module(root.kind, root.rotation, tuple(children))


def is_valid(body: Body, max_modules: int = MAX_MODULES, planar: bool = True) -> bool:
    """Whether ``body`` has ``<= max_modules`` modules, a hinge, and (if ``planar``) z = 0."""
    return (
        len(body.modules) <= max_modules
        and body.num_hinges >= 1
        and (not planar or all(z == 0 for _, _, z in body.grid_cells().values()))
    )


def free_faces(body: Body, planar: bool = True) -> list[tuple[Path, str]]:
    """``(path, face)`` of every empty face whose neighbouring grid cell is free.

    A module added there cannot collide. With ``planar``, faces whose cell lies above or
    below the core's layer are left out. Pre-order of the modules, faces in
    :data:`modbot_gym.body.FACES` order.
    """
    occupied = set(body.grid_cells().values())
    out = []
    for path, module in body.modules.items():
        for face in FACES[module.kind]:
            if module.child(face) is not None:
                continue
            cell = body.cell_beyond(path, face)
            if cell not in occupied and not (planar and cell[2] != 0):
                out.append((path, face))
    return out


def _new_module(rng: np.random.Generator, hinge_probability: float) -> Module:
    kind = "hinge" if rng.random() < hinge_probability else "brick"
    return Module(kind, int(rng.choice(ROTATIONS)))


def _first_valid(roots: Iterable[Module], max_modules: int, planar: bool) -> Body | None:
    for root in roots:
        try:
            body = Body(root)
        except BodySpecError:  # two modules in one cell
            continue
        if is_valid(body, max_modules, planar):
            return body
    return None


def _check(body: Body, max_modules: int, planar: bool, what: str) -> None:
    if max_modules < 2:
        raise ValueError(f"max_modules must be at least 2 (a core and a hinge), not {max_modules}")
    if not is_valid(body, max_modules, planar):
        raise ValueError(
            f"{what} {body} is not valid here: it needs at most {max_modules} modules, a hinge"
            + (" and all modules at z = 0" if planar else "")
        )


def _check_probability(hinge_probability: float) -> None:
    if not 0.0 < hinge_probability <= 1.0:
        raise ValueError(f"hinge_probability must be in (0, 1], not {hinge_probability}")


def random_body(
    rng: np.random.Generator,
    max_modules: int = MAX_MODULES,
    *,
    min_modules: int = 2,
    hinge_probability: float = 0.5,
    planar: bool = True,
) -> Body:
    """A random valid body of between ``min_modules`` and ``max_modules`` modules.

    Draws a target size uniformly in ``[min_modules, max_modules]``, then from a lone core
    adds one module at a time at a free face drawn uniformly (:func:`free_faces`): a
    hinge with probability ``hinge_probability``, else a brick, its rotation uniform in
    0, 90, -90, 180 degrees. If no hinge was placed, a leaf brick drawn uniformly becomes a
    hinge of the same rotation (a leaf carries nothing, so no cell changes). Growth stops
    early, below the target, only if no free face is left (possible only in rare packed
    shapes).

    Args:
        rng: the source of all randomness.
        max_modules: most modules, core included (at least 2).
        min_modules: fewest modules of the drawn target, core included (2 to max_modules).
        hinge_probability: chance that an added module is a hinge, in (0, 1].
        planar: keep every module in the core's horizontal layer.
    """
    if not 2 <= min_modules <= max_modules:
        raise ValueError(
            f"need 2 <= min_modules <= max_modules, got {min_modules} and {max_modules}"
        )
    _check_probability(hinge_probability)
    target = int(rng.integers(min_modules, max_modules + 1))
    body = Body(Module("core"))
    while len(body.modules) < target:
        faces = free_faces(body, planar)
        if not faces:
            break
        path, face = faces[int(rng.integers(len(faces)))]
        body = Body(replace_subtree(body.root, (*path, face), _new_module(rng, hinge_probability)))
    if body.num_hinges == 0:
        leaves = [p for p, m in body.modules.items() if p and not m.children]
        path = leaves[int(rng.integers(len(leaves)))]
        body = Body(replace_subtree(body.root, path, Module("hinge", body.modules[path].rotation)))
    return body


def _subtree_sizes(body: Body) -> dict[Path, tuple[int, int]]:
    """``(modules, hinges)`` in the subtree at every path."""
    sizes = {path: [0, 0] for path in body.modules}
    for path, module in body.modules.items():
        for k in range(len(path) + 1):
            sizes[path[:k]][0] += 1
            sizes[path[:k]][1] += module.kind == "hinge"
    return {path: (n, h) for path, (n, h) in sizes.items()}


def _shuffled(rng: np.random.Generator, items: list) -> Iterator:
    """The items in an order drawn from ``rng``, so edits are tried uniformly at random."""
    return (items[i] for i in rng.permutation(len(items)))


def _adds(
    body: Body, rng: np.random.Generator, max_modules: int, planar: bool, hinge_probability: float
) -> Iterator[Module]:
    if len(body.modules) >= max_modules:
        return
    for path, face in _shuffled(rng, free_faces(body, planar)):
        yield replace_subtree(body.root, (*path, face), _new_module(rng, hinge_probability))


def _removals(body: Body, rng: np.random.Generator) -> Iterator[Module]:
    sizes = _subtree_sizes(body)
    total_hinges = sizes[()][1]
    paths = [p for p in body.modules if p and sizes[p][1] < total_hinges]
    for path in _shuffled(rng, paths):
        yield replace_subtree(body.root, path, None)


def _rotations(body: Body, rng: np.random.Generator) -> Iterator[Module]:
    edits = [
        (path, r)
        for path, module in body.modules.items()
        if path
        for r in ROTATIONS
        if r != module.rotation
    ]
    for path, r in _shuffled(rng, edits):
        module = body.modules[path]
        yield replace_subtree(body.root, path, Module(module.kind, r, module.children))


def mutate(
    body: Body,
    rng: np.random.Generator,
    max_modules: int = MAX_MODULES,
    *,
    hinge_probability: float = 0.5,
    planar: bool = True,
) -> Body:
    """A valid body one edit away from ``body`` (which must be valid itself).

    The operator is drawn uniformly among :data:`MUTATIONS` that have a valid edit:

    - ``add``: a new module (hinge with probability ``hinge_probability``, else a brick;
      rotation uniform) on a free face drawn uniformly (:func:`free_faces`); applies
      while the body has fewer than ``max_modules`` modules.
    - ``remove``: the subtree at a non-core module drawn uniformly (so most often a
      leaf), among those whose removal leaves a hinge.
    - ``rotate``: a non-core module, drawn uniformly, gets one of its three other
      rotations; a rotation that makes its subtree collide or (planar) leave the layer
      is skipped. Re-rotating a leaf is always valid, so this operator always applies.

    Within an operator the edits are tried in a random order until one is valid. The
    result always differs from ``body``.

    Raises:
        ValueError: if ``body`` is not valid for ``max_modules`` and ``planar``.
    """
    _check(body, max_modules, planar, "the body")
    _check_probability(hinge_probability)
    operators = list(MUTATIONS)
    while operators:
        name = operators.pop(int(rng.integers(len(operators))))
        if name == "add":
            edits = _adds(body, rng, max_modules, planar, hinge_probability)
        elif name == "remove":
            edits = _removals(body, rng)
        else:
            edits = _rotations(body, rng)
        child = _first_valid(edits, max_modules, planar)
        if child is not None:
            return child
    raise AssertionError("re-rotating a leaf is always valid")  # pragma: no cover


def crossover(
    a: Body,
    b: Body,
    rng: np.random.Generator,
    max_modules: int = MAX_MODULES,
    *,
    planar: bool = True,
) -> Body:
    """``a`` with one of its non-core subtrees replaced by a non-core subtree of ``b``.

    The subtree of ``b`` (a module of ``b`` other than its core and everything it carries,
    rotations kept) goes onto the same face of the same parent in ``a`` where the removed
    subtree hung. The pair ``(subtree of a, subtree of b)`` is drawn uniformly among all
    pairs; pairs whose result would be invalid (a collision, too many modules, no hinge,
    out of the layer) are skipped for another draw. If no pair gives a valid body, the
    result is ``a`` itself.

    Raises:
        ValueError: if ``a`` or ``b`` is not valid for ``max_modules`` and ``planar``.
    """
    _check(a, max_modules, planar, "parent a")
    _check(b, max_modules, planar, "parent b")
    size_a, size_b = _subtree_sizes(a), _subtree_sizes(b)
    m, hinges = size_a[()]
    pairs = [
        (pa, pb)
        for pa in a.modules
        if pa
        for pb in b.modules
        if pb
        and m - size_a[pa][0] + size_b[pb][0] <= max_modules
        and hinges - size_a[pa][1] + size_b[pb][1] >= 1
    ]
    children = (replace_subtree(a.root, pa, b.modules[pb]) for pa, pb in _shuffled(rng, pairs))
    child = _first_valid(children, max_modules, planar)
    return a if child is None else child
