"""The suite generator's evolution: bodies evolved for speed and novelty, and the suite chosen.

The recipe, step by step, is :mod:`zoo.generate`'s docstring: :func:`evolve` runs it
from a :class:`~zoo.generator_settings.GeneratorSettings` to an
:class:`EvolvedPopulation`, and :func:`select_suite` picks the suite from that. The
measures it ranks by are here too: :func:`body_speed` (the speed test), :func:`novelty`,
:func:`rank_sum` and :func:`max_min_selection`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from tqdm import tqdm

from modbot_gym.body import Body
from modbot_gym.env import ModBotEnv
from modbot_gym.model import DEFAULT_PHYSICS
from modbot_gym.task import speed_cm_s
from zoo.descriptors import DESCRIPTOR_NAMES, descriptor_vector
from zoo.generator_settings import GeneratorSettings, SettingsError
from zoo.variation import crossover, mutate, random_body

__all__ = [
    "EvolvedPopulation",
    "body_speed",
    "evolve",
    "max_min_selection",
    "novelty",
    "rank_sum",
    "select_suite",
]


@dataclass(frozen=True)
class EvolvedPopulation:
    """The final population, fastest first.

    Attributes:
        bodies: the bodies, by speed, fastest first (ties: in population order).
        speeds: (n,) speed of each body, cm/s.
        descriptors: (n, 8) descriptor vectors, in :data:`DESCRIPTOR_NAMES` order.
        novelty: (n,) novelty of each body among the population and the archive.
        history: one row per generation, as written to ``evolution.csv``.
    """

    bodies: tuple[Body, ...]
    speeds: np.ndarray
    descriptors: np.ndarray
    novelty: np.ndarray
    history: tuple[dict[str, float], ...]


# ----------------------------------------------------------------------------- measures
def novelty(points: np.ndarray, archive: np.ndarray | None = None, k: int = 15) -> np.ndarray:
    """Mean Euclidean distance of each point to its ``k`` nearest other points.

    The neighbours are drawn from the other rows of ``points`` and all rows of
    ``archive``; a point is never its own neighbour, but a duplicate of it is one (at
    distance 0). With fewer than ``k`` others, the mean is over all of them.

    Args:
        points: (n, d) the points to score.
        archive: (m, d) further points that are neighbours but are not scored.
        k: the number of neighbours, at least 1.

    Returns:
        (n,) novelty of each point, in the units of the points.
    """
    if k < 1:
        raise ValueError(f"k must be at least 1, not {k}")
    points = np.atleast_2d(np.asarray(points, dtype=np.float64))
    reference = points if archive is None or len(archive) == 0 else np.vstack([points, archive])
    if len(reference) < 2:
        return np.zeros(len(points))
    distances = np.linalg.norm(points[:, None, :] - reference[None, :, :], axis=-1)
    distances[np.arange(len(points)), np.arange(len(points))] = np.inf  # not its own neighbour
    k = min(k, len(reference) - 1)
    return np.sort(distances, axis=1)[:, :k].mean(axis=1)


def rank_sum(speeds: np.ndarray, novelties: np.ndarray) -> np.ndarray:
    """Rank by speed plus rank by novelty, 1 = fastest / most novel; lower is better.

    Tied values share their mean rank (``scipy.stats.rankdata(method="average")``).
    """
    import scipy.stats

    return scipy.stats.rankdata(-np.asarray(speeds)) + scipy.stats.rankdata(-np.asarray(novelties))


def _best_first(scores: np.ndarray, speeds: np.ndarray) -> np.ndarray:
    """Indices by rank-sum, ties by speed (fastest first), then by index."""
    return np.lexsort((np.arange(len(scores)), -speeds, scores))


def max_min_selection(points: np.ndarray, count: int, first: int = 0) -> list[int]:
    """Greedy max-min (farthest-point) selection of ``count`` rows of ``points``.

    Starts from row ``first``; each next row is the one whose smallest Euclidean distance
    to the rows already chosen is largest, ties going to the lowest index (so order the
    rows by preference). Returns the chosen indices in the order chosen.
    """
    points = np.atleast_2d(np.asarray(points, dtype=np.float64))
    if not 1 <= count <= len(points):
        raise ValueError(f"count must be in 1..{len(points)}, not {count}")
    if not 0 <= first < len(points):
        raise ValueError(f"first must be a row index of 0..{len(points) - 1}, not {first}")
    chosen = [first]
    nearest = np.linalg.norm(points - points[first], axis=1)
    while len(chosen) < count:
        nearest[chosen] = -np.inf
        best = int(np.argmax(nearest))
        chosen.append(best)
        nearest = np.minimum(nearest, np.linalg.norm(points - points[best], axis=1))
    return chosen


def body_speed(
    body: Body,
    *,
    seed: np.random.SeedSequence | int = 0,
    random_cpgs: int = 3,
    steps: int = 25,
    physics: str = DEFAULT_PHYSICS,
    speed_limit: float = 100.0,
    timestep: float | None = None,
    integrator: str | None = None,
) -> float:
    """The best speed, cm/s, of ``random_cpgs`` random CPGs on ``body`` over ``steps``.

    The CPG weights are N(0, 1) (:meth:`CpgController.sample_initial_population`), drawn
    by a generator made from ``seed`` afresh for every body; all episodes are one
    :class:`BatchEvaluator` call on every core. A diverged episode scores 0 (the
    evaluator's convention), and so does one faster than ``speed_limit``, cm/s. The
    episodes run under the preset ``physics``, its time step or integrator replaced by
    ``timestep`` or ``integrator`` where given.
    """
    from baselines.controllers.cpg import CpgController  # torch comes with baselines.controllers
    from baselines.evaluation import BatchEvaluator

    env = ModBotEnv(body, physics=physics, timestep=timestep, integrator=integrator)
    evaluator = BatchEvaluator(env, episode_steps=steps)
    controller = CpgController.from_body(body, control_period=env.control_period)
    params = controller.sample_initial_population(np.random.default_rng(seed), random_cpgs)
    distance = evaluator.evaluate(controller, params).fitness
    speeds = speed_cm_s(distance, steps * env.control_period)
    return float(np.where(speeds > speed_limit, 0.0, speeds).max())


# ---------------------------------------------------------------------------- evolution
class _Evaluator:
    """Speeds of bodies, each distinct body simulated once."""

    def __init__(self, settings: GeneratorSettings, seed: np.random.SeedSequence, progress: bool):
        self.settings, self.seed, self.progress = settings, seed, progress
        self.cache: dict[str, float] = {}

    def __call__(self, bodies: Sequence[Body]) -> np.ndarray:
        s = self.settings
        todo = list(dict.fromkeys(str(b) for b in bodies if str(b) not in self.cache))
        for spec in tqdm(todo, desc="speed", unit="body", leave=False, disable=not self.progress):
            self.cache[spec] = body_speed(
                Body.parse(spec),
                seed=self.seed,
                random_cpgs=s.random_cpgs,
                steps=s.speed_steps,
                physics=s.physics,
                speed_limit=s.speed_limit,
                timestep=s.timestep,
                integrator=s.integrator,
            )
        return np.array([self.cache[str(b)] for b in bodies])


def _initial_population(rng: np.random.Generator, settings: GeneratorSettings) -> list[Body]:
    bodies: dict[str, Body] = {}
    for _ in range(100 * settings.population):
        body = random_body(rng, settings.max_modules)
        bodies.setdefault(str(body), body)
        if len(bodies) == settings.population:
            return list(bodies.values())
    raise SettingsError(
        f"could not draw {settings.population} distinct random bodies of at most "
        f"{settings.max_modules} modules; lower {{population}} or raise {{max_modules}}",
        "population",
        "max_modules",
    )


def _offspring(
    rng: np.random.Generator,
    population: list[Body],
    scores: np.ndarray,
    speeds: np.ndarray,
    settings: GeneratorSettings,
) -> list[Body]:
    preference = np.empty(len(population), dtype=np.int64)
    preference[_best_first(scores, speeds)] = np.arange(len(population))

    def tournament() -> Body:
        a, b = rng.choice(len(population), size=2, replace=False)
        return population[a if preference[a] < preference[b] else b]

    taken = {str(b) for b in population}
    children: list[Body] = []
    for _ in range(10 * settings.offspring):
        if len(children) == settings.offspring:
            break
        child = tournament()
        if rng.random() < settings.crossover:
            child = crossover(child, tournament(), rng, settings.max_modules)
        child = mutate(child, rng, settings.max_modules)
        if str(child) not in taken:
            taken.add(str(child))
            children.append(child)
    return children


@dataclass
class _Generation:
    """A population as the evolution carries it from one generation to the next."""

    bodies: list[Body]
    speeds: np.ndarray
    descriptors: np.ndarray
    novelties: np.ndarray
    archive: np.ndarray


def _first_generation(
    rng: np.random.Generator, settings: GeneratorSettings, speed_of: _Evaluator
) -> _Generation:
    """Generation 0: distinct random bodies, their speeds and novelty; no archive yet."""
    bodies = _initial_population(rng, settings)
    speeds = speed_of(bodies)
    descriptors = np.array([descriptor_vector(b, settings.max_modules) for b in bodies])
    archive = np.empty((0, len(DESCRIPTOR_NAMES)))
    novelties = novelty(descriptors, archive, settings.neighbours)
    return _Generation(bodies, speeds, descriptors, novelties, archive)


def _next_generation(
    rng: np.random.Generator,
    current: _Generation,
    settings: GeneratorSettings,
    speed_of: _Evaluator,
) -> _Generation:
    """One generation: offspring, (mu + lambda) survivors by rank-sum, the archive grown."""
    k, max_modules = settings.neighbours, settings.max_modules
    population, speeds, descriptors = current.bodies, current.speeds, current.descriptors
    scores = rank_sum(speeds, current.novelties)
    children = _offspring(rng, population, scores, speeds, settings)
    pool = population + children
    pool_speeds = np.concatenate([speeds, speed_of(children)])
    pool_descriptors = np.vstack(
        [descriptors, *(descriptor_vector(b, max_modules)[None] for b in children)]
    )
    pool_novelty = novelty(pool_descriptors, current.archive, k)
    keep = _best_first(rank_sum(pool_speeds, pool_novelty), pool_speeds)
    keep = np.sort(keep[: settings.population])  # population order stays pool order

    newest = len(population) + np.argsort(-pool_novelty[len(population) :], kind="stable")
    archive = np.vstack([current.archive, pool_descriptors[newest[: settings.archive_add]]])
    archive = archive[max(0, len(archive) - settings.archive_size) :]

    descriptors = pool_descriptors[keep]
    novelties = novelty(descriptors, archive, k)
    return _Generation([pool[i] for i in keep], pool_speeds[keep], descriptors, novelties, archive)


def _history_row(generation: int, current: _Generation, speed_of: _Evaluator) -> dict[str, float]:
    """The row of ``evolution.csv`` of a generation just made."""
    return {
        "generation": generation,
        "bodies_simulated": len(speed_of.cache),
        "best_speed_cm_s": float(current.speeds.max()),
        "mean_speed_cm_s": float(current.speeds.mean()),
        "mean_novelty": float(current.novelties.mean()),
        "archive_size": len(current.archive),
    }


def evolve(
    settings: GeneratorSettings,
    *,
    progress: bool = True,
    log: Callable[[dict[str, float]], None] | None = None,
) -> EvolvedPopulation:
    """Run the evolution of :mod:`zoo.generate`'s recipe; returns an :class:`EvolvedPopulation`.

    ``log``, if given, is called with each row of the history as it is made.
    """
    evolution_seed, cpg_seed = np.random.SeedSequence(settings.seed).spawn(2)
    rng = np.random.default_rng(evolution_seed)
    speed_of = _Evaluator(settings, cpg_seed, progress)
    history: list[dict[str, float]] = []

    def record(generation: int, current: _Generation) -> dict[str, float]:
        history.append(_history_row(generation, current, speed_of))
        if log is not None:
            log(history[-1])
        return history[-1]

    current = _first_generation(rng, settings, speed_of)
    record(0, current)
    bar = tqdm(range(1, settings.generations + 1), desc="generation", disable=not progress)
    for generation in bar:
        current = _next_generation(rng, current, settings, speed_of)
        row = record(generation, current)
        bar.set_postfix(
            best=f"{row['best_speed_cm_s']:.2f} cm/s", novelty=f"{row['mean_novelty']:.3f}"
        )

    order = np.argsort(-current.speeds, kind="stable")
    return EvolvedPopulation(
        bodies=tuple(current.bodies[i] for i in order),
        speeds=current.speeds[order],
        descriptors=current.descriptors[order],
        novelty=current.novelties[order],
        history=tuple(history),
    )


def select_suite(evolved: EvolvedPopulation, select: int, viable: int) -> list[int]:
    """Indices of ``select`` bodies by max-min among the ``viable`` fastest, fastest first."""
    return max_min_selection(evolved.descriptors[:viable], select, first=0)
