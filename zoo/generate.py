"""Generate a new test suite: evolve bodies for speed and novelty, keep the most spread out.

    python -m zoo.generate --population 500 --generations 10 --select 15 --seed 0 --out DIR

and then ``modbot_gym.register_suite("DIR")`` makes ``gym.make("Suite-Gen000-v0")`` work.

The recipe of the paper's section "Test suite of robot morphologies": a population of
500 bodies evolved for speed (viability) and novelty (diversity) with respect to the k
nearest neighbours in the morphological space of Miras et al. (2018)
(:mod:`zoo.descriptors`); after the last generation, 15 bodies picked to be far apart in
that space. What the paper leaves open is fixed here as follows.

====================  ======================================================================
step                  what it does
====================  ======================================================================
initial population    ``--population`` distinct random bodies (:func:`zoo.variation.random_body`)
speed                 the best of ``--random-cpgs`` K random CPG controllers
                      (:class:`baselines.controllers.cpg.CpgController`, weights N(0, 1)) on
                      one ``--speed-seconds`` episode each, in cm/s (xy displacement of the
                      core / episode length). The K weight vectors come from a generator
                      seeded by ``--seed`` alone, so a body's speed is a function of the
                      body and the seed, and each distinct body is simulated once. All K
                      episodes of a body are one :class:`baselines.evaluation.BatchEvaluator`
                      call. A diverged episode scores 0, and so does one faster than
                      ``--speed-limit`` (an exploding simulation can stay finite)
novelty               mean Euclidean distance of a body's descriptor vector to its k =
                      ``--neighbours`` nearest neighbours among the other bodies of the
                      population (with the offspring, when choosing survivors) and the
                      archive (:func:`novelty`)
ranking               rank-sum: a body's rank by speed plus its rank by novelty (1 = best,
                      ties share the mean rank); a lower sum is better, ties go to the faster
                      (:func:`rank_sum`)
offspring             ``--offspring`` distinct new bodies per generation: two parents by
                      binary tournament on the rank-sum, with probability ``--crossover`` a
                      :func:`zoo.variation.crossover` of the two, then always one
                      :func:`zoo.variation.mutate`; a child already in the population is
                      drawn again
survivors             (mu + lambda): the ``--population`` best by rank-sum of the population
                      and its offspring together
archive               after each generation the ``--archive-add`` most novel offspring join
                      the archive (descriptor vectors only), which keeps the newest
                      ``--archive-size``
final selection       greedy max-min in descriptor space (:func:`max_min_selection`) over
                      the fastest ``--viable-fraction`` of the final population (default
                      half; 1 is the paper's whole population): start from the fastest
                      body, then add the body whose smallest distance to those already
                      chosen is largest (ties: the faster); ``--select`` bodies, named
                      ``gen000``, ``gen001``, ... in the order chosen
====================  ======================================================================

Outputs in ``--out`` (which must not already hold ``*.txt`` body specs):

=================  ============================================================
file               what it holds
=================  ============================================================
``<name>.txt``     the body's one-line spec (:func:`zoo.load_suite` reads them)
``suite.csv``      per body: name, speed (cm/s), novelty, modules, hinges, the eight
                   descriptors (:data:`zoo.descriptors.DESCRIPTOR_NAMES`), spec
``evolution.csv``  per generation (0 = the initial population): distinct bodies
                   simulated so far, best and mean speed (cm/s), mean novelty,
                   archive size
``suite.png``      the contact sheet of the suite (:func:`zoo.draw.contact_sheet`)
=================  ============================================================

The same ``--seed`` and flags give the same suite, file for file.

**Why only the faster part.** Max-min favours the corners of descriptor space, and the
smallest bodies sit there (a core and one hinge has limbs, coverage and symmetry 1):
over a whole population of 50 after 2 generations, 7 of the 15 picks had at most 5
modules and 5 moved under 0.12 cm/s. The paper asks for viable and diverse bodies.

**Physics.** The default is the package's default preset (``"paper"``).
An evolution for speed selects any body whose simulation blows up while staying finite,
so the speed test needs a physics under which random bodies do not: the paper's model
(no armature, no torque limit) at RK4 1 ms flung a third of random bodies, and 5 of the
paper's 20, off within a second (cores at 10 to 700 m/s); the real servo's armature and
torque limit remove that stiffness, and no episode of random CPGs on random bodies
diverges under it (``tests/zoo/test_generate.py`` checks 60 episodes on 20 bodies).

**Cost** is proportional to the bodies simulated, population + generations x offspring
(more if evolution grows the bodies, up to 30 modules), to ``--speed-seconds``, to the
physics preset's cost per step and, less than linearly on a few cores, to K, the random
CPGs per body. ``benchmarks/results/notes.md`` has a measured run.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from numbers import Real
from pathlib import Path

import numpy as np
from tqdm import tqdm

from modbot_gym.body import MAX_MODULES as MAX_BODY_MODULES
from modbot_gym.body import Body
from modbot_gym.cli import (
    ArgumentError,
    FieldError,
    Interrupted,
    Parser,
    add_options,
    check_physics,
    command,
    from_args,
    integer,
    integrator_option,
    option,
    output_path,
    physics_option,
    signal_of,
    sigterm_as_ctrl_c,
    timestep_option,
)
from modbot_gym.env import ModBotEnv
from modbot_gym.files import make_folder, write_file
from modbot_gym.model import DEFAULT_PHYSICS
from modbot_gym.task import CONTROL_FREQUENCY, speed_cm_s
from zoo.descriptors import DESCRIPTOR_NAMES, MAX_MODULES, descriptor_vector
from zoo.variation import crossover, mutate, random_body

__all__ = [
    "DEFAULT_PHYSICS",
    "EvolvedPopulation",
    "GeneratorSettings",
    "SettingsError",
    "body_speed",
    "evolve",
    "main",
    "max_min_selection",
    "novelty",
    "rank_sum",
    "select_suite",
    "write_suite",
]

#: The physics preset of the speed evaluation (see the module docstring).
#: The longest speed test, control steps (an hour): a bound, so that a typo is an error.
MAX_SPEED_STEPS = 18_000


class SettingsError(FieldError):
    """Settings that no run can satisfy (more distinct bodies than ``max_modules`` allow)."""


#: The least and the largest value of each integer setting. The largest are bounds on
#: the memory and time a run can take (a novelty of 100 000 bodies is a 100 000 x 100 000
#: distance matrix, 80 GB), so that a typo fails here and not after hours.
BOUNDS = {
    "population": (2, 20_000),
    "generations": (0, 100_000),
    "select": (1, 20_000),
    "seed": (0, 2**32 - 1),
    "offspring": (1, 20_000),
    "max_modules": (2, MAX_BODY_MODULES),  # modbot_gym's MAX_MODULES
    "random_cpgs": (1, 1_000),
    "neighbours": (1, 20_000),
    "archive_add": (0, 20_000),
    "archive_size": (0, 100_000),
}


@dataclass(frozen=True)
class GeneratorSettings:
    """Every setting of a generator run, checked when made; the command line's flags are
    made from these fields, one to one.

    Attributes:
        population: bodies in the population (mu).
        generations: generations after the initial population.
        select: bodies of the suite, chosen from the final population.
        seed: seeds the evolution and, separately, the random CPGs of the speed test.
        offspring: new distinct bodies per generation (lambda).
        max_modules: most modules of a body, core included; also the denominator of
            the ``size`` descriptor.
        physics: a preset of :data:`modbot_gym.model.PHYSICS_PRESETS`.
        speed_seconds: length of the speed test's episode, s (whole control steps of 0.2 s).
        random_cpgs: K, random CPG controllers per body; the speed is the best of them.
        speed_limit: speeds above this, cm/s, count as a blown-up simulation (0).
        viable_fraction: the fastest share of the final population the suite is chosen from.
        neighbours: k of the k-nearest-neighbour novelty.
        archive_add: most novel offspring added to the archive per generation.
        archive_size: most descriptor vectors the archive keeps (the newest).
        crossover: chance that a child is a crossover of two parents before its mutation.
        timestep, integrator: overrides of the preset's integration (None: the preset's).

    Raises:
        FieldError: a setting out of its range, named.
    """

    population: int = option(500, help="bodies in the population, mu (default %(default)s)")
    generations: int = option(10, help="generations after the initial one (default %(default)s)")
    select: int = option(15, help="bodies in the suite (default %(default)s)")
    seed: int = option(0, help="seeds the evolution and the random CPGs (default %(default)s)")
    offspring: int = option(100, help="new bodies per generation, lambda (default %(default)s)")
    max_modules: int = option(
        MAX_MODULES, help="most modules a body has, core included (default %(default)s)"
    )
    physics: str = physics_option()
    speed_seconds: float = option(5.0, help="speed-test episode, s (default %(default)s)")
    random_cpgs: int = option(
        3, help="K: the speed is the best of K random CPGs (default %(default)s)"
    )
    speed_limit: float = option(
        100.0, help="faster than this, cm/s, counts as blown up (default %(default)s)"
    )
    viable_fraction: float = option(
        0.5,
        help="choose the suite from this fastest share of the population (default %(default)s)",
    )
    neighbours: int = option(15, help="k of the novelty (default %(default)s)")
    archive_add: int = option(
        10, help="most novel offspring archived per generation (default %(default)s)"
    )
    archive_size: int = option(500, help="most bodies the archive keeps (default %(default)s)")
    crossover: float = option(
        0.5, help="chance of a crossover before the mutation (default %(default)s)"
    )
    timestep: float | None = timestep_option()
    integrator: str | None = integrator_option()

    def __post_init__(self) -> None:
        for name, (least, most) in BOUNDS.items():
            integer(name, getattr(self, name), least, most + 1)
        for name in ("speed_seconds", "speed_limit", "viable_fraction", "crossover"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, Real) or not math.isfinite(value):
                raise FieldError(f"{{{name}}} must be a finite number, got {value!r}", name)
        if self.select > self.population:
            raise FieldError(
                f"{{select}} {self.select} is larger than {{population}} {self.population}",
                "select",
                "population",
            )
        if not 0.0 < self.viable_fraction <= 1.0:
            raise FieldError(
                f"{{viable_fraction}} must be in (0, 1], got {self.viable_fraction}",
                "viable_fraction",
            )
        if self.select > self.viable:
            raise FieldError(
                f"{{select}} {self.select} is more than the {self.viable} fastest bodies it is "
                f"chosen from ({{viable_fraction}} {self.viable_fraction} of {{population}} "
                f"{self.population})",
                "select",
                "viable_fraction",
                "population",
            )
        check_physics(self.physics, self.timestep, self.integrator)
        steps = self.speed_seconds * CONTROL_FREQUENCY
        if not (1 <= steps <= MAX_SPEED_STEPS and abs(steps - round(steps)) < 1e-9):
            raise FieldError(
                f"{{speed_seconds}} must be a positive multiple of {1 / CONTROL_FREQUENCY} s, "
                f"at most {MAX_SPEED_STEPS / CONTROL_FREQUENCY:.0f} s, got {self.speed_seconds}",
                "speed_seconds",
            )
        if not self.speed_limit > 0:
            raise FieldError(
                f"{{speed_limit}} must be > 0 cm/s, got {self.speed_limit}", "speed_limit"
            )
        if not 0.0 <= self.crossover <= 1.0:
            raise FieldError(f"{{crossover}} must be in [0, 1], got {self.crossover}", "crossover")

    @property
    def speed_steps(self) -> int:
        """Control steps of the speed test's episode."""
        return round(self.speed_seconds * CONTROL_FREQUENCY)

    @property
    def viable(self) -> int:
        """Bodies of the final population that the suite is chosen from (the fastest)."""
        return math.ceil(self.viable_fraction * self.population)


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


def evolve(
    settings: GeneratorSettings,
    *,
    progress: bool = True,
    log: Callable[[dict[str, float]], None] | None = None,
) -> EvolvedPopulation:
    """Run the evolution of the module docstring; returns an :class:`EvolvedPopulation`.

    ``log``, if given, is called with each row of the history as it is made.
    """
    evolution_seed, cpg_seed = np.random.SeedSequence(settings.seed).spawn(2)
    rng = np.random.default_rng(evolution_seed)
    speed_of = _Evaluator(settings, cpg_seed, progress)
    k, max_modules = settings.neighbours, settings.max_modules

    population = _initial_population(rng, settings)
    speeds = speed_of(population)
    descriptors = np.array([descriptor_vector(b, max_modules) for b in population])
    archive = np.empty((0, len(DESCRIPTOR_NAMES)))
    history: list[dict[str, float]] = []

    def record(generation: int, novelties: np.ndarray) -> dict[str, float]:
        row = {
            "generation": generation,
            "bodies_simulated": len(speed_of.cache),
            "best_speed_cm_s": float(speeds.max()),
            "mean_speed_cm_s": float(speeds.mean()),
            "mean_novelty": float(novelties.mean()),
            "archive_size": len(archive),
        }
        history.append(row)
        if log is not None:
            log(row)
        return row

    novelties = novelty(descriptors, archive, k)
    record(0, novelties)
    bar = tqdm(range(1, settings.generations + 1), desc="generation", disable=not progress)
    for generation in bar:
        children = _offspring(rng, population, rank_sum(speeds, novelties), speeds, settings)
        pool = population + children
        pool_speeds = np.concatenate([speeds, speed_of(children)])
        pool_descriptors = np.vstack(
            [descriptors, *(descriptor_vector(b, max_modules)[None] for b in children)]
        )
        pool_novelty = novelty(pool_descriptors, archive, k)
        keep = _best_first(rank_sum(pool_speeds, pool_novelty), pool_speeds)
        keep = np.sort(keep[: settings.population])  # population order stays pool order

        newest = len(population) + np.argsort(-pool_novelty[len(population) :], kind="stable")
        archive = np.vstack([archive, pool_descriptors[newest[: settings.archive_add]]])
        archive = archive[max(0, len(archive) - settings.archive_size) :]

        population = [pool[i] for i in keep]
        speeds, descriptors = pool_speeds[keep], pool_descriptors[keep]
        novelties = novelty(descriptors, archive, k)
        row = record(generation, novelties)
        bar.set_postfix(
            best=f"{row['best_speed_cm_s']:.2f} cm/s", novelty=f"{row['mean_novelty']:.3f}"
        )

    order = np.argsort(-speeds, kind="stable")
    return EvolvedPopulation(
        bodies=tuple(population[i] for i in order),
        speeds=speeds[order],
        descriptors=descriptors[order],
        novelty=novelties[order],
        history=tuple(history),
    )


# ------------------------------------------------------------------------------ outputs
def suite_names(count: int) -> list[str]:
    """``gen000``, ``gen001``, ...: at least three digits, more if ``count`` needs them."""
    width = max(3, len(str(count - 1)))
    return [f"gen{i:0{width}d}" for i in range(count)]


def select_suite(evolved: EvolvedPopulation, select: int, viable: int) -> list[int]:
    """Indices of ``select`` bodies by max-min among the ``viable`` fastest, fastest first."""
    return max_min_selection(evolved.descriptors[:viable], select, first=0)


def write_suite(
    out: str | Path, evolved: EvolvedPopulation, chosen: Sequence[int], *, sheet: bool = True
) -> dict[str, str]:
    """Write the bodies ``chosen`` (indices into ``evolved``) as a suite folder.

    Writes ``<name>.txt``, ``suite.csv`` and (``sheet=True``) ``suite.png`` into ``out``;
    returns name -> spec, in the order of ``chosen``.
    """
    out = make_folder(out)
    specs = {
        name: str(evolved.bodies[i])
        for name, i in zip(suite_names(len(chosen)), chosen, strict=True)
    }
    for name, spec in specs.items():
        write_file(out / f"{name}.txt", spec + "\n")
    table = io.StringIO(newline="")
    writer = csv.writer(table)
    writer.writerow(
        ["name", "speed_cm_s", "novelty", "modules", "hinges", *DESCRIPTOR_NAMES, "spec"]
    )
    for name, i in zip(specs, chosen, strict=True):
        body = evolved.bodies[i]
        writer.writerow(
            [
                name,
                f"{evolved.speeds[i]:.6f}",
                f"{evolved.novelty[i]:.6f}",
                len(body.modules),
                body.num_hinges,
                *(f"{v:.6f}" for v in evolved.descriptors[i]),
                str(body),
            ]
        )
    write_file(out / "suite.csv", table.getvalue())
    if sheet:
        from zoo.draw import contact_sheet  # renders with OpenGL: imported only when drawing

        contact_sheet(specs, out / "suite.png")
    return specs


# ------------------------------------------------------------------------- command line
def build_parser() -> Parser:
    """``--out``, the :class:`GeneratorSettings`, ``--no-sheet`` and ``--quiet``."""
    p = Parser(prog="python -m zoo.generate", description=__doc__.splitlines()[0])
    p.add_argument("--out", required=True, help="folder to write the suite into")
    add_options(p, GeneratorSettings)
    p.add_argument("--no-sheet", action="store_true", help="skip the contact sheet suite.png")
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    return p


def check_out(value: str) -> Path:
    """``--out`` as a folder to be, or one without body specs, whose outputs are no
    links; or exit 2."""
    if not value.strip():
        raise ArgumentError(f"--out {value!r} names no folder")
    out = Path(value)
    if out.is_symlink():
        raise ArgumentError(f"--out: {out} is a symbolic link: not written through")
    if out.exists() and not out.is_dir():
        raise ArgumentError(f"--out {out} is a file, not a folder")
    if out.is_dir() and any(out.glob("*.txt")):
        raise ArgumentError(f"--out {out} already holds *.txt body specs; choose another folder")
    for name in OUTPUTS:
        output_path("--out", out / name)
    return out


#: The files of ``--out`` other than the bodies' specs.
OUTPUTS = ("evolution.csv", "suite.csv", "suite.png")
#: The columns of ``evolution.csv``, one row per generation.
EVOLUTION_COLUMNS = (
    "generation",
    "bodies_simulated",
    "best_speed_cm_s",
    "mean_speed_cm_s",
    "mean_novelty",
    "archive_size",
)


def evolution_log(path: Path) -> Callable[[dict[str, float]], None]:
    """A ``log`` for :func:`evolve` that rewrites ``evolution.csv`` at ``path`` (whole,
    :func:`~modbot_gym.files.write_file`) with each row: a run ended early keeps every
    generation it finished."""
    table = io.StringIO(newline="")
    writer = csv.DictWriter(table, EVOLUTION_COLUMNS)
    writer.writeheader()

    def log(row: dict[str, float]) -> None:
        writer.writerow({key: f"{v:.6f}" if isinstance(v, float) else v for key, v in row.items()})
        write_file(path, table.getvalue())

    write_file(path, table.getvalue())
    return log


@command
def main(argv: list[str] | None = None) -> dict[str, str]:
    """The command line; returns the suite (name -> spec) it wrote.

    Ctrl-C or SIGTERM ends it with one line and exit status 130 or 143; ``evolution.csv``
    then holds every generation finished, and no body spec is written.
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    settings = from_args(GeneratorSettings, args, parser)
    out = check_out(args.out)
    try:
        with sigterm_as_ctrl_c():
            try:
                log = evolution_log(make_folder(out) / "evolution.csv")
            except OSError as exc:
                raise ArgumentError(f"--out {out}: {exc.strerror or exc}") from None
            evolved = evolve(settings, progress=not args.quiet, log=log)
    except SettingsError as exc:
        raise parser.fail(exc) from None
    except KeyboardInterrupt as exc:
        raise Interrupted(
            f"interrupted: {out / 'evolution.csv'} holds the generations finished; "
            "no suite written",
            signal_of(exc),
        ) from None
    chosen = select_suite(evolved, settings.select, settings.viable)
    try:
        specs = write_suite(out, evolved, chosen, sheet=not args.no_sheet)
    except OSError as exc:
        raise ArgumentError(f"--out {out}: {exc.strerror or exc}") from None
    if not args.quiet:
        print(f"wrote {len(specs)} bodies to {out}")
    return specs


if __name__ == "__main__":
    main()
