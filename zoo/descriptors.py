"""Morphological descriptors of a body: the eight measures of Miras et al. (2018).

The measures that Revolve used to describe (and, with novelty search, to spread out)
evolved bodies — K. Miras, E. Haasdijk, K. Glette, A. E. Eiben, "Search for
potential morphological differences in evolved modular robots" / "Effects of selection
preferences on evolved robot morphologies and behaviours" (ALIFE 2018) — written as
Revolve's ``MeasureBody`` computes them. Every descriptor is a number in [0, 1] and a
pure function of the body: nothing is cached between calls or shared between bodies.

Notation: ``m`` is the number of modules (core, bricks and hinges); a module's
*children* are the modules on its faces (a hinge has at most one, the core at most four,
a brick at most three); every module but the core also touches its parent.

=================  ============================================================
descriptor         formula (a ratio whose denominator is 0 is 0)
=================  ============================================================
branching          b / floor((m - 2) / 3); b = core with 4 children + bricks with
                   3 children; 0 when m < 5
limbs              l / l_max; l = modules other than the core with no child;
                   l_max = m - 1 if m < 6 else 2 floor((m - 6) / 3) + (m - 6) mod 3 + 4
length_of_limbs    e / (m - 2); e = modules other than the core with exactly one
                   child; 0 when m < 3
coverage           cells / (w · h) of the horizontal projection (below)
joints             j / (m - 2); j = hinges that carry a child (a hinge always has a
                   parent, so these are the hinges attached on both ends); 0 when m < 3
proportion         min(w, h) / max(w, h) of the horizontal projection
symmetry           max(S_x, S_y), mirror symmetry of the projection through the core
size               m / max_modules
=================  ============================================================

**Grid and projection.** The definitions of Miras et al. are 2D (Revolve's bodies of
then were planar). Here every module sits in its integer cell of
:meth:`modbot_gym.body.Body.grid_cells`; the 2D descriptors (coverage, proportion,
symmetry) use the set of occupied cells projected on the horizontal plane, ``(x, y)``,
dropping ``z``. ``w`` and ``h`` are the numbers of columns and rows of the smallest
axis-aligned rectangle of cells that holds the projection (the core's cell included).
For a planar body (all of the paper's 20) the projection loses nothing and coverage is
Revolve's ``m / (w · h)``; where modules stand above one another the projection counts
their column once, which keeps coverage in [0, 1].

The denominators of branching, limbs, length of limbs and joints are the largest
count that any tree of ``m`` such modules can reach (Revolve's "practical limits"),
so each ratio is at most 1. ``max_modules`` (default :data:`MAX_MODULES`) is the
largest body the descriptors are meant for; a larger body is an error, not a size > 1.
"""

from __future__ import annotations

import numpy as np

from modbot_gym.body import Body
from modbot_gym.cli import ArgumentError, Parser, command

__all__ = [
    "DESCRIPTOR_NAMES",
    "MAX_MODULES",
    "branching",
    "coverage",
    "descriptor_vector",
    "descriptors",
    "joints",
    "length_of_limbs",
    "limbs",
    "proportion",
    "size",
    "symmetry",
]

#: Default largest number of modules in a body (core included): the denominator of size.
MAX_MODULES = 30

#: The descriptors, in the order of :func:`descriptors` and :func:`descriptor_vector`.
DESCRIPTOR_NAMES: tuple[str, ...] = (
    "branching",
    "limbs",
    "length_of_limbs",
    "coverage",
    "joints",
    "proportion",
    "symmetry",
    "size",
)

# Children a module must carry to count as fully branching.
_FULL = {"core": 4, "brick": 3}


def _ratio(count: int, limit: int) -> float:
    return count / limit if limit > 0 else 0.0


def _projection(body: Body) -> set[tuple[int, int]]:
    """The occupied cells seen from above: ``(x, y)`` of every module's grid cell."""
    return {(x, y) for x, y, _ in body.grid_cells().values()}


def _extent(cells: set[tuple[int, int]]) -> tuple[int, int]:
    """Columns (along x) and rows (along y) of the bounding rectangle of ``cells``."""
    xs = [x for x, _ in cells]
    ys = [y for _, y in cells]
    return max(xs) - min(xs) + 1, max(ys) - min(ys) + 1


def branching(body: Body) -> float:
    """Fully branching modules over the most that ``m`` modules allow.

    ``b / floor((m - 2) / 3)``, where ``b`` counts the core if all 4 of its faces carry a
    module and every brick whose 3 faces all carry one; 0 when ``m < 5`` (no module can
    be fully branching). Each fully branching module has 4 neighbours, and a tree with
    ``b`` such modules has at least ``2b + 2`` leaves, hence the limit.
    """
    m = len(body.modules)
    b = sum(1 for mod in body.modules.values() if len(mod.children) == _FULL.get(mod.kind, -1))
    return _ratio(b, (m - 2) // 3) if m >= 5 else 0.0


def limbs(body: Body) -> float:
    """Extremities (modules with only one neighbour) over the most that ``m`` allow.

    ``l / l_max``, where ``l`` counts the modules other than the core that carry
    nothing (hinges included), and ``l_max = m - 1`` for ``m < 6`` (a core with up to four
    leaves) and ``2 floor((m - 6) / 3) + (m - 6) mod 3 + 4`` from there on; 0 for a lone core.
    """
    m = len(body.modules)
    leaves = sum(1 for path, mod in body.modules.items() if path and not mod.children)
    limit = m - 1 if m < 6 else 2 * ((m - 6) // 3) + (m - 6) % 3 + 4
    return _ratio(leaves, limit)


def length_of_limbs(body: Body) -> float:
    """Extensiveness (modules with exactly two neighbours) over the most that ``m`` allow.

    ``e / (m - 2)``, where ``e`` counts the modules other than the core that carry exactly
    one module (they touch their parent and that child); 0 when ``m < 3``. A straight
    chain from the core reaches 1.
    """
    m = len(body.modules)
    e = sum(1 for path, mod in body.modules.items() if path and len(mod.children) == 1)
    return _ratio(e, m - 2) if m >= 3 else 0.0


def coverage(body: Body) -> float:
    """Share of the bounding rectangle that the body fills, seen from above.

    ``cells / (w · h)``: ``cells`` the number of distinct occupied ``(x, y)`` cells of
    the horizontal projection (= ``m`` for a planar body), ``w · h`` the area in cells of
    its bounding rectangle. A lone core is 1.
    """
    cells = _projection(body)
    w, h = _extent(cells)
    return len(cells) / (w * h)


def joints(body: Body) -> float:
    """Effective joints over the most that ``m`` modules allow.

    ``j / (m - 2)``, where ``j`` counts the hinges that carry a module, i.e. that are
    attached on both ends (a hinge with nothing on it moves nothing); 0 when ``m < 3``.
    """
    m = len(body.modules)
    j = sum(1 for mod in body.modules.values() if mod.kind == "hinge" and mod.children)
    return _ratio(j, m - 2) if m >= 3 else 0.0


def proportion(body: Body) -> float:
    """Short side over long side of the bounding rectangle seen from above: ``min(w, h) /
    max(w, h)``; 1 for a lone core or any square footprint."""
    w, h = _extent(_projection(body))
    return min(w, h) / max(w, h)


def symmetry(body: Body) -> float:
    """Mirror symmetry of the projection about the two grid axes through the core.

    ``max(S_x, S_y)``. ``S_x`` mirrors ``x -> -x`` (about the y axis through the core):
    of the projected cells with ``x != 0``, the fraction whose mirror cell ``(-x, y)`` is
    occupied too; ``S_y`` likewise mirrors ``y -> -y`` over the cells with ``y != 0``.
    Cells on the mirror axis are left out (they mirror onto themselves), and the kind of
    module in a cell does not matter, as in Revolve. A side with no cell off its axis
    scores 0, so a lone core and a straight chain from the core score 0.
    """
    cells = _projection(body)

    def mirrored(flip: tuple[int, int]) -> float:
        off_axis = [(x, y) for x, y in cells if (x, y) != (flip[0] * x, flip[1] * y)]
        hits = sum(1 for x, y in off_axis if (flip[0] * x, flip[1] * y) in cells)
        return _ratio(hits, len(off_axis))

    return max(mirrored((-1, 1)), mirrored((1, -1)))


def size(body: Body, max_modules: int = MAX_MODULES) -> float:
    """Number of modules over the most allowed: ``m / max_modules``.

    Raises:
        ValueError: if ``max_modules < 1`` or the body has more than ``max_modules``.
    """
    m = len(body.modules)
    if max_modules < 1:
        raise ValueError(f"max_modules must be at least 1, not {max_modules}")
    if m > max_modules:
        raise ValueError(f"the body has {m} modules, more than max_modules={max_modules}")
    return m / max_modules


def descriptors(body: Body, max_modules: int = MAX_MODULES) -> dict[str, float]:
    """All eight descriptors by name, in the order of :data:`DESCRIPTOR_NAMES`."""
    values = {
        "branching": branching(body),
        "limbs": limbs(body),
        "length_of_limbs": length_of_limbs(body),
        "coverage": coverage(body),
        "joints": joints(body),
        "proportion": proportion(body),
        "symmetry": symmetry(body),
        "size": size(body, max_modules),
    }
    return {name: values[name] for name in DESCRIPTOR_NAMES}


def descriptor_vector(body: Body, max_modules: int = MAX_MODULES) -> np.ndarray:
    """The descriptors as a float64 vector of length 8, in :data:`DESCRIPTOR_NAMES` order."""
    return np.array(list(descriptors(body, max_modules).values()), dtype=np.float64)


def markdown_table(specs: dict[str, str], max_modules: int = MAX_MODULES) -> str:
    """The descriptors of every body of ``specs`` (name -> spec) as a Markdown table."""
    head = "| robot | " + " | ".join(n.replace("_", " ") for n in DESCRIPTOR_NAMES) + " |"
    rule = "|---|" + "---:|" * len(DESCRIPTOR_NAMES)
    rows = [
        f"| {name} | "
        + " | ".join(f"{v:.3f}" for v in descriptor_vector(Body.parse(spec), max_modules))
        + " |"
        for name, spec in specs.items()
    ]
    return "\n".join([head, rule, *rows])


@command
def main(argv: list[str] | None = None) -> str:
    """``python -m zoo.descriptors [--suite DIR]``: print the suite's descriptor table."""
    from zoo import SUITE_DIR, load_suite

    parser = Parser(
        prog="python -m zoo.descriptors",
        description="Print the descriptors of a suite as Markdown.",
    )
    parser.add_argument("--suite", default=str(SUITE_DIR), help="folder of *.txt body specs")
    parser.add_argument("--max-modules", type=int, default=MAX_MODULES)
    args = parser.parse_args(argv)
    if args.max_modules < 1:
        parser.error(f"--max-modules must be >= 1, got {args.max_modules}")
    try:
        table = markdown_table(load_suite(args.suite), args.max_modules)
    except (FileNotFoundError, ValueError) as exc:
        raise ArgumentError(f"--suite {args.suite}: {exc}") from None
    print(table)
    return table


if __name__ == "__main__":
    main()
