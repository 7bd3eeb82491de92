"""Random bodies, mutation and crossover: always valid, reproducible from a seed."""

from __future__ import annotations

import numpy as np
import pytest

from modbot_gym.body import Body, brick, core, hinge
from zoo import load_suite
from zoo.variation import (
    crossover,
    free_faces,
    is_valid,
    mutate,
    random_body,
    replace_subtree,
)

MAX = 20
SUITE = load_suite()


def assert_valid(body: Body, max_modules: int = MAX) -> None:
    assert isinstance(body, Body)
    assert Body.parse(str(body)) == body
    assert len(body.modules) <= max_modules
    assert body.num_hinges >= 1
    assert all(z == 0 for _, _, z in body.grid_cells().values())


def variation_run(seed: int, steps: int) -> list[Body]:
    """Mutations and crossovers of a population of random bodies, all results kept."""
    rng = np.random.default_rng(seed)
    population = [random_body(rng, MAX) for _ in range(20)]
    out = list(population)
    for _ in range(steps):
        a = population[int(rng.integers(len(population)))]
        b = population[int(rng.integers(len(population)))]
        child = mutate(a, rng, MAX) if rng.random() < 0.5 else crossover(a, b, rng, MAX)
        population[int(rng.integers(len(population)))] = child
        out.append(child)
    return out


def test_replace_subtree_replaces_removes_and_adds():
    root = Body.parse("C[F:H0-B0[L:H90]]").root
    assert replace_subtree(root, ("F", "F"), hinge(90)) == Body.parse("C[F:H0-H90]").root
    assert replace_subtree(root, ("F", "F", "L"), None) == Body.parse("C[F:H0-B0]").root
    assert replace_subtree(root, ("Bk",), brick(0)) == Body.parse("C[F:H0-B0[L:H90],Bk:B0]").root
    with pytest.raises(ValueError, match="core"):
        replace_subtree(root, (), brick(0))
    with pytest.raises(ValueError, match="no module"):
        replace_subtree(root, ("L", "F"), brick(0))


def test_free_faces_leave_out_occupied_cells_and_other_layers():
    # Bricks at (1,0), (1,1) and, turning left twice, (0,1): in front of the core's left face.
    body = Body(core(F=brick(0, L=brick(0, L=brick(0)))))
    faces = free_faces(body)
    assert ((), "L") not in faces  # (0,1) is taken by C.F.L.L
    assert ((), "Bk") in faces
    rolled = Body(core(F=hinge(0, brick(90))))  # the brick's side faces point up/down
    assert (("F", "F"), "L") not in free_faces(rolled)
    assert (("F", "F"), "L") in free_faces(rolled, planar=False)


def test_random_bodies_are_valid_and_respect_the_size_bounds():
    rng = np.random.default_rng(1)
    sizes = []
    for _ in range(300):
        body = random_body(rng, MAX, min_modules=5)
        assert_valid(body)
        sizes.append(len(body.modules))
    assert min(sizes) >= 5
    assert max(sizes) == MAX
    smallest = random_body(np.random.default_rng(0), max_modules=2)
    assert len(smallest.modules) == 2 and smallest.num_hinges == 1


def test_random_body_is_reproducible_from_a_seed():
    first = [str(random_body(np.random.default_rng(7))) for _ in range(3)]
    again = [str(random_body(np.random.default_rng(7))) for _ in range(3)]
    assert first == again
    assert str(random_body(np.random.default_rng(8))) != first[0]


def test_thousands_of_mutations_and_crossovers_stay_valid():
    bodies = variation_run(seed=0, steps=3000)
    for body in bodies:
        assert_valid(body)
    assert len({str(b) for b in bodies}) > 1000


def test_the_same_seed_gives_the_same_sequence():
    assert [str(b) for b in variation_run(3, 300)] == [str(b) for b in variation_run(3, 300)]
    assert [str(b) for b in variation_run(3, 300)] != [str(b) for b in variation_run(4, 300)]


def test_mutation_uses_all_three_operators_and_always_changes_the_body():
    rng = np.random.default_rng(5)
    parent = Body.parse(SUITE["gecko"])  # 13 modules
    deltas = set()
    for _ in range(200):
        child = mutate(parent, rng, MAX)
        assert_valid(child)
        assert child != parent
        deltas.add(np.sign(len(child.modules) - len(parent.modules)))
    assert deltas == {-1, 0, 1}  # remove, rotate, add


def test_mutation_at_max_modules_never_grows_and_keeps_a_hinge():
    rng = np.random.default_rng(2)
    body = Body.parse("C[F:H0]")
    for _ in range(50):
        body = mutate(body, rng, max_modules=2)
        assert len(body.modules) == 2 and body.num_hinges == 1


def test_crossover_puts_a_subtree_of_b_where_a_subtree_of_a_hung():
    a, b = Body.parse("C[F:H0]"), Body.parse("C[R:B0[F:H90]]")
    rng = np.random.default_rng(0)
    children = {str(crossover(a, b, rng)) for _ in range(50)}
    # a's only subtree is C.F; b's are B0[F:H90] and H90, either goes onto a's front face.
    assert children == {"C[F:B0[F:H90]]", "C[F:H90]"}


def test_invalid_parents_are_rejected():
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match="not valid"):
        mutate(Body.parse("C[F:B0]"), rng)  # no hinge
    with pytest.raises(ValueError, match="not valid"):
        mutate(Body.parse(SUITE["salamander"]), rng, max_modules=MAX)  # 25 modules
    with pytest.raises(ValueError, match="not valid"):
        crossover(Body.parse("C[F:H0]"), Body.parse("C[F:B90[L:H0]]"), rng)  # not planar
    assert is_valid(Body.parse("C[F:B90[L:H0]]"), planar=False)
