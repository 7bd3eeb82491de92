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

from pathlib import Path

from modbot_gym.cli import (
    ArgumentError,
    Interrupted,
    Parser,
    add_options,
    command,
    from_args,
    output_path,
    signal_of,
    sigterm_as_ctrl_c,
)
from modbot_gym.files import make_folder
from modbot_gym.model import DEFAULT_PHYSICS
from zoo.evolution import (
    EvolvedPopulation,
    body_speed,
    evolve,
    max_min_selection,
    novelty,
    rank_sum,
    select_suite,
)
from zoo.generator_settings import BOUNDS as BOUNDS
from zoo.generator_settings import MAX_SPEED_STEPS as MAX_SPEED_STEPS
from zoo.generator_settings import GeneratorSettings, SettingsError
from zoo.suite_files import EVOLUTION_COLUMNS as EVOLUTION_COLUMNS
from zoo.suite_files import OUTPUTS, evolution_log, write_suite
from zoo.suite_files import suite_names as suite_names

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
