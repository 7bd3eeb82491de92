"""Tests of the ask/tell optimisers in baselines.optimisers."""

from __future__ import annotations

import itertools
from collections.abc import Callable

import numpy as np
import pytest

from baselines.optimisers import CMAESOptimiser, Optimiser, RevDEOptimiser, revde_children

DIM = 10


def sphere(candidates: np.ndarray) -> np.ndarray:
    """The negated sphere, maximal (0) at the origin."""
    return -np.sum(candidates**2, axis=1)


def make_revde(seed: int = 0, mu: int = 10, dim: int = DIM, **kwargs) -> RevDEOptimiser:
    population = np.random.default_rng(1000 + seed).uniform(-1.0, 1.0, (mu, dim))
    return RevDEOptimiser(population, seed=seed, **kwargs)


def make_cmaes(seed: int = 0, dim: int = DIM, **kwargs) -> CMAESOptimiser:
    return CMAESOptimiser(np.full(dim, 0.5), 0.3, seed=seed, **kwargs)


FACTORIES = {"revde": make_revde, "cmaes": make_cmaes}
factories = pytest.mark.parametrize("make", FACTORIES.values(), ids=FACTORIES.keys())


def run(optimiser: Optimiser, generations: int) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Ask and tell ``generations`` times on the sphere; return what was asked and told."""
    asked, told = [], []
    for _ in range(generations):
        candidates = optimiser.ask()
        fitness = sphere(candidates)
        optimiser.tell(candidates, fitness)
        asked.append(candidates)
        told.append(fitness)
    return asked, told


# --- RevDE mutation and crossover ---------------------------------------------------------

PARENTS = np.array([[0.0, 0.0], [1.0, 2.0], [3.0, 5.0]])
PARTNERS = np.array([[1, 2], [2, 0], [0, 1]])
# Triplet 0 is (a, b, c) = ((0, 0), (1, 2), (3, 5)), so with F = 0.5:
# y1 = a + F(b - c) = (-1, -1.5); y2 = b + F(c - y1) = (3, 5.25); y3 = c + F(y1 - y2) = (1, 1.625).
TRIPLET_0 = np.array([[-1.0, -1.5], [3.0, 5.25], [1.0, 1.625]])


def test_revde_children_follow_the_three_formulas_without_crossover():
    masks = np.ones((3, 3, 2), dtype=bool)

    children = revde_children(PARENTS, PARTNERS, masks, 0.5)

    assert children.shape == (9, 2)
    np.testing.assert_array_equal(children[:3], TRIPLET_0)
    # Triplet 1 is (b, c, a) of triplet 0: y1 = (1, 2) + 0.5·((3, 5) − (0, 0)) = (2.5, 4.5),
    # y2 = (3, 5) + 0.5·((0, 0) − y1) = (1.75, 2.75), y3 = (0, 0) + 0.5·(y1 − y2) = (0.375, 0.875).
    np.testing.assert_array_equal(children[3:6], [[2.5, 4.5], [1.75, 2.75], [0.375, 0.875]])


def test_revde_children_cross_each_mutant_with_its_own_parent():
    masks = np.ones((3, 3, 2), dtype=bool)
    masks[0] = [[True, False], [False, True], [False, False]]

    children = revde_children(PARENTS, PARTNERS, masks, 0.5)

    # y1 keeps a's second coordinate, y2 keeps b's first, y3 is c unchanged.
    np.testing.assert_array_equal(children[:3], [[-1.0, 0.0], [1.0, 5.25], [3.0, 5.0]])


def test_revde_children_use_the_parents_partners_in_the_optimiser():
    optimiser = make_revde(cr=1.0, f=0.5)
    run(optimiser, 1)
    parents = optimiser.population

    no_crossover = np.ones((optimiser.mu, 3, DIM), dtype=bool)

    children = optimiser.ask()

    # Every pair (j, k) as the partners of every member: the triplet that optimiser made
    # for member i must be among them, exactly once, and without i itself.
    by_pair = {
        (j, k): revde_children(parents, np.tile([j, k], (optimiser.mu, 1)), no_crossover, 0.5)
        for j, k in itertools.permutations(range(optimiser.mu), 2)
    }
    for i in range(optimiser.mu):
        triplet = children[3 * i : 3 * i + 3]
        found = [
            pair for pair, c in by_pair.items() if np.array_equal(c[3 * i : 3 * i + 3], triplet)
        ]
        assert len(found) == 1
        assert i not in found[0]


def test_crossover_rate_zero_gives_the_parents_back():
    optimiser = make_revde(cr=0.0)
    run(optimiser, 1)
    parents = optimiser.population

    children = optimiser.ask()

    np.testing.assert_array_equal(children[0::3], parents)
    for child in children:
        assert any(np.array_equal(child, parent) for parent in parents)


def test_bounds_clip_every_revde_child():
    optimiser = make_revde(f=2.0, bounds=(-0.5, 0.5))
    run(optimiser, 1)

    children = optimiser.ask()

    assert children.min() >= -0.5 and children.max() <= 0.5
    assert np.isin([-0.5, 0.5], children).all()


# --- RevDE generations and selection ------------------------------------------------------


def test_revde_first_generation_is_the_initial_population():
    population = np.random.default_rng(3).normal(size=(10, DIM))
    optimiser = RevDEOptimiser(population, seed=0)

    np.testing.assert_array_equal(optimiser.ask(), population)


def test_revde_survivors_are_the_best_mu_of_parents_and_children():
    optimiser = make_revde()
    run(optimiser, 1)
    best_so_far = optimiser.population_fitness.max()
    for _ in range(20):
        parents, parents_fitness = optimiser.population, optimiser.population_fitness
        children = optimiser.ask()
        fitness = sphere(children)

        optimiser.tell(children, fitness)

        pool_fitness = np.concatenate([parents_fitness, fitness])
        expected = np.sort(pool_fitness)[::-1][: optimiser.mu]
        np.testing.assert_array_equal(optimiser.population_fitness, expected)
        for x, fx in zip(optimiser.population, optimiser.population_fitness, strict=True):
            assert sphere(x[None])[0] == fx
        assert np.isin(optimiser.population, np.concatenate([parents, children])).all()
        assert optimiser.population_fitness.max() >= best_so_far
        best_so_far = optimiser.population_fitness.max()


def test_revde_ties_keep_the_parents():
    optimiser = make_revde()
    candidates = optimiser.ask()
    optimiser.tell(candidates, np.zeros(10))
    parents = optimiser.population

    children = optimiser.ask()
    optimiser.tell(children, np.zeros(30))

    np.testing.assert_array_equal(optimiser.population, parents)


def test_revde_failed_children_never_displace_parents():
    optimiser = make_revde()
    run(optimiser, 1)
    parents = optimiser.population

    children = optimiser.ask()
    optimiser.tell(children, np.full(30, -np.inf))

    np.testing.assert_array_equal(optimiser.population, parents)
    assert np.isfinite(optimiser.population_fitness).all()


def test_revde_mu_10_for_34_generations_is_1000_evaluations():
    optimiser = make_revde(mu=10)

    asked, _ = run(optimiser, 34)

    assert [len(c) for c in asked] == [10] + [30] * 33
    assert optimiser.num_evaluations == 1000
    assert optimiser.generation == 34


# --- both optimisers ----------------------------------------------------------------------


def test_revde_solves_the_10d_sphere():
    # The paper's F = 0.5 collapses the population before the optimum on this problem;
    # F = 0.7 with mu = 30 converges for every seed tried.
    population = np.random.default_rng(0).uniform(-1.0, 1.0, (30, DIM))
    optimiser = RevDEOptimiser(population, f=0.7, cr=0.9, seed=0)

    run(optimiser, 200)

    assert optimiser.population_fitness[0] >= -1e-6  # the best so far: RevDE is elitist
    assert sphere(optimiser.population[:1])[0] == optimiser.population_fitness[0]


def test_cmaes_solves_the_10d_sphere():
    optimiser = CMAESOptimiser(np.random.default_rng(0).uniform(-1.0, 1.0, DIM), 0.5, seed=0)

    _, told = run(optimiser, 150)

    assert np.concatenate(told).max() >= -1e-6
    assert sphere(optimiser.mean[None])[0] >= -1e-6


@factories
def test_optimisers_satisfy_the_protocol(make: Callable[..., Optimiser]):
    assert isinstance(make(), Optimiser)


@factories
def test_restored_state_continues_identically(make: Callable[..., Optimiser]):
    optimiser = make(seed=1)
    run(optimiser, 3)
    state = optimiser.state_dict()
    expected_asked, expected_told = run(optimiser, 4)

    restored = make(seed=2)
    restored.load_state_dict(state)
    asked, told = run(restored, 4)

    for a, b in zip(asked + told, expected_asked + expected_told, strict=True):
        np.testing.assert_array_equal(a, b)
    assert restored.num_evaluations == optimiser.num_evaluations
    assert restored.generation == optimiser.generation


@factories
def test_restored_state_keeps_the_pending_candidates(make: Callable[..., Optimiser]):
    optimiser = make(seed=1)
    run(optimiser, 2)
    candidates = optimiser.ask()
    state = optimiser.state_dict()
    optimiser.tell(candidates, sphere(candidates))
    expected_asked, _ = run(optimiser, 2)

    restored = make(seed=2)
    restored.load_state_dict(state)
    restored.tell(candidates, sphere(candidates))
    asked, _ = run(restored, 2)

    for a, b in zip(asked, expected_asked, strict=True):
        np.testing.assert_array_equal(a, b)


def test_revde_state_is_plain_data():
    optimiser = make_revde()
    run(optimiser, 2)
    optimiser.ask()

    def plain(value) -> bool:
        if isinstance(value, dict):
            return all(isinstance(k, str) and plain(v) for k, v in value.items())
        if isinstance(value, tuple | list):
            return all(plain(v) for v in value)
        return value is None or isinstance(value, np.ndarray | int | float | str)

    assert plain(optimiser.state_dict())


def test_revde_state_of_another_shape_is_refused():
    state = make_revde(mu=10).state_dict()

    with pytest.raises(ValueError, match="shape"):
        make_revde(mu=12).load_state_dict(state)


def test_states_of_the_other_optimiser_are_refused():
    with pytest.raises(ValueError, match="not a RevDE state"):
        make_revde().load_state_dict(make_cmaes().state_dict())
    with pytest.raises(ValueError, match="not a CMA-ES state"):
        make_cmaes().load_state_dict(make_revde().state_dict())


@factories
def test_the_seed_determines_the_run(make: Callable[..., Optimiser]):
    first, _ = run(make(seed=5), 4)
    again, _ = run(make(seed=5), 4)
    other, _ = run(make(seed=6), 4)

    for a, b in zip(first, again, strict=True):
        np.testing.assert_array_equal(a, b)
    assert not np.array_equal(first[-1], other[-1])


@factories
def test_nan_fitness_is_refused(make: Callable[..., Optimiser]):
    optimiser = make()
    candidates = optimiser.ask()
    fitness = sphere(candidates)
    fitness[1] = np.nan

    with pytest.raises(ValueError, match="NaN"):
        optimiser.tell(candidates, fitness)


@factories
def test_tell_without_ask_is_refused(make: Callable[..., Optimiser]):
    optimiser = make()
    with pytest.raises(RuntimeError, match="without a pending ask"):
        optimiser.tell(np.zeros((10, DIM)), np.zeros(10))

    run(optimiser, 1)
    with pytest.raises(RuntimeError, match="without a pending ask"):
        optimiser.tell(np.zeros((10, DIM)), np.zeros(10))


@factories
def test_ask_twice_is_refused(make: Callable[..., Optimiser]):
    optimiser = make()
    optimiser.ask()

    with pytest.raises(RuntimeError, match="twice"):
        optimiser.ask()


@factories
def test_tell_refuses_other_candidates_or_a_wrong_fitness_shape(make: Callable[..., Optimiser]):
    optimiser = make()
    candidates = optimiser.ask()
    fitness = sphere(candidates)

    with pytest.raises(ValueError, match="shape"):
        optimiser.tell(candidates[:, :-1], fitness)
    with pytest.raises(ValueError, match="differ"):
        optimiser.tell(candidates + 1.0, fitness)
    with pytest.raises(ValueError, match="differ"):
        optimiser.tell(candidates[1:], fitness[1:])  # a partial tell is the first rows
    with pytest.raises(ValueError, match="one value per candidate"):
        optimiser.tell(candidates, fitness[:-1])
    optimiser.tell(candidates, fitness)
    assert optimiser.num_evaluations == len(candidates)


# --- CMA-ES specifics ---------------------------------------------------------------------


def test_cmaes_accepts_failed_candidates():
    optimiser = make_cmaes()
    candidates = optimiser.ask()
    fitness = sphere(candidates)
    fitness[::2] = -np.inf

    optimiser.tell(candidates, fitness)
    run(optimiser, 3)

    assert np.isfinite(optimiser.mean).all() and np.isfinite(optimiser.sigma)
    assert np.isfinite(optimiser.ask()).all()


def test_cmaes_writes_no_files_and_prints_nothing(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)

    optimiser = make_cmaes()
    run(optimiser, 5)
    optimiser.load_state_dict(optimiser.state_dict())
    run(optimiser, 1)

    assert list(tmp_path.iterdir()) == []
    assert capsys.readouterr() == ("", "")


def test_cmaes_neither_uses_nor_changes_the_global_numpy_generator():
    # The legacy global generator is what cma's own seed option would use.
    saved = np.random.get_state()  # noqa: NPY002
    try:
        np.random.seed(0)  # noqa: NPY002
        first, _ = run(make_cmaes(seed=3), 3)
        after = np.random.get_state()[1]  # noqa: NPY002
        np.random.seed(0)  # noqa: NPY002
        np.testing.assert_array_equal(after, np.random.get_state()[1])  # noqa: NPY002

        np.random.seed(1)  # noqa: NPY002
        again, _ = run(make_cmaes(seed=3), 3)
    finally:
        np.random.set_state(saved)  # noqa: NPY002

    for a, b in zip(first, again, strict=True):
        np.testing.assert_array_equal(a, b)


def test_cmaes_bounds_and_popsize_reach_cma():
    optimiser = make_cmaes(popsize=7, bounds=(0.0, 0.6))

    asked, _ = run(optimiser, 5)

    assert all(c.shape == (7, DIM) for c in asked)
    assert min(c.min() for c in asked) >= 0.0 and max(c.max() for c in asked) <= 0.6


def test_cmaes_refuses_options_that_undo_the_seeding():
    with pytest.raises(ValueError, match="seed"):
        make_cmaes(randn=np.random.randn)


@factories
@pytest.mark.parametrize("told", [0, 2, 7])
def test_a_generation_cut_short_is_told_its_first_rows_and_the_run_goes_on(
    make: Callable[..., Optimiser], told: int
):
    optimiser = make()
    run(optimiser, 2)
    candidates = optimiser.ask()
    optimiser.tell(candidates[:told], sphere(candidates[:told]))
    assert optimiser.num_evaluations == sum(len(c) for c in run(make(), 2)[0]) + told
    # the state after a partial tell saves and restores: both continue identically
    restored = make(seed=99)
    restored.load_state_dict(optimiser.state_dict())
    np.testing.assert_array_equal(restored.ask(), optimiser.ask())


def test_revde_keeps_mu_members_when_its_first_generation_is_cut_short():
    optimiser = make_revde(mu=10)
    initial = optimiser.ask()
    optimiser.tell(initial[:4], sphere(initial[:4]))
    fitness = optimiser.population_fitness
    assert optimiser.population.shape == (10, DIM)
    np.testing.assert_array_equal(np.sort(fitness[:4])[::-1], np.sort(sphere(initial[:4]))[::-1])
    assert np.isneginf(fitness[4:]).all()
    assert len(optimiser.ask()) == 30
