"""Which integrator and time step converge: every candidate against a finer step of the same model.

    python -m benchmarks.convergence                          # the fast preset's model, 20 robots
    python -m benchmarks.convergence --model paper --robots linkin zappa
    python -m benchmarks.convergence --report                 # the table from the stored results

A physics preset is a model (servo, springs, damping, masses) plus an integration
(integrator, time step). For one model (``--model``, a preset whose model is kept) and
every robot, ``--controllers`` controllers of each family are evaluated for 30 s: random
CPGs (N(0, 1) weights) and random ANNs (U(-1, 1) weights), the paper's initial
populations, and aggressive open-loop periodic gaits
(:class:`~baselines.controllers.PeriodicController`: every hinge a sine of up to its
whole range at 0.4-1.6 Hz, random phases), which stand in for the violent gaits an
optimiser finds. Each family is evaluated under:

- the **reference**: RK4 at half the paper's step (0.25 ms) of the same model, or where
  RK4 blows up at that step (under the damping of the paper's CPG runs, ``as-run-cpg``)
  the largest step at which it holds (``--reference rk4:0.0001``). Finer steps after the
  first (``--reference rk4:0.0001 rk4:0.00005``) are fallbacks: a family of a robot on
  which a reference diverges on any gait is evaluated at the next one, and judged against
  the first that holds every gait; where none holds, the robot is not judged (a reference
  that blows up scores every gait 0, and a candidate would fail against it for holding);
- the **paper step**: RK4 at 0.5 ms, the step the paper ran, against the reference (the
  discretisation error the paper's own runs carried; no floor where it blows up);
- the **chaos floor** of every candidate: the same integration with the core's mass
  changed by 1e-6 (relative), against it unchanged: how far two runs of one gait drift
  apart by chaos alone;
- each **candidate** ``integrator:timestep``, optionally with MuJoCo options that change
  the per-step cost (``implicitfast:0.004:iterations=20,cone=elliptic``,
  ``euler:0.0005:disable=warmstart``, or ``self_collision=0``: no contacts between the
  robot's own parts, only with the floor);
- optionally the **backlash floor** of an integration, ``rk4:0.0005:start_noise=0.01``
  among the candidates: its gaits from starts with every hinge within ±0.01 rad (the
  honest score's, :mod:`baselines.scoring`) against the same integration from rest, how
  far a real servo's backlash alone moves a gait. It is shown, not a criterion.

Agreement is the Spearman rank correlation of the displacements and the median relative
difference |d - d_ref| / max(d_ref, 1 cm), for each family separately (the ANN's closed
loop and the periodic gaits' jumps are where a coarse step shows first). A candidate
passes a robot when, for every family, no evaluation diverges, the displacements are not
distinguishable from the reference's as a distribution (two-sided Mann-Whitney U,
Holm-adjusted p >= 0.05 over the candidate's robots and families: a family of 20
robots and 3 families is 60 tests, and chaotic gaits, whose distributions a 1e-6 change
of one mass leaves alone, still fall under an unadjusted 0.05 in one test of 20), and
the gaits agree one by one: rho >= 0.9 with a median difference <= 10%,
or at least as close to the reference (rho no lower, median difference no higher) as the
paper step is. Where neither
floor reaches rho 0.9 (the paper step against the reference, and the candidate against
itself with one mass changed by 1e-6), the gaits are chaotic: no step, the paper's
included, reproduces them one by one, and only the distribution test applies. Random
ANNs are chaotic on most robots; random CPGs on none. All controllers of one kind and one
setting are one batched call on ``--threads`` cores; the seconds per evaluation of each
setting are measured in the same run. Results are stored per robot as they finish (``--out``), so an
interrupted run resumes where it stopped, and new candidates reuse the stored references.
How firm each verdict is on ``--controllers`` gaits, :mod:`benchmarks.convergence_power`
tells from the stored results.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Sequence
from pathlib import Path

import mujoco
import numpy as np
from scipy.stats import mannwhitneyu, spearmanr

from baselines.controllers import AnnController, CpgController, PeriodicController
from baselines.evaluation import BatchEvaluator
from baselines.scoring import NOISE_RAD, start_offsets
from baselines.study.stats import holm
from benchmarks._machine import machine_line
from modbot_gym import PHYSICS_PRESETS, SUITE, SUITE_SPECS, ModBotEnv
from modbot_gym.cli import Parser, add_robots, command, parse_integration
from modbot_gym.files import check_output, read_json, write_file

CANDIDATES = [
    "implicitfast:0.002",
    "euler:0.002",
    "euler:0.004",
    "implicitfast:0.004",
    "implicitfast:0.005",
    "implicitfast:0.008",
    "implicitfast:0.01",
]
MIN_SPEARMAN = 0.9
MAX_MEDIAN_RELATIVE_DIFFERENCE = 0.10
MIN_MANN_WHITNEY_P = 0.05
#: Displacements below this (m) count as this in a relative difference.
MIN_DISTANCE = 0.01
PAPER_STEP = PHYSICS_PRESETS["paper"].timestep
REFERENCE = f"rk4:{PAPER_STEP / 2}"
PAPER = f"rk4:{PAPER_STEP}"
#: The chaos floor's perturbation: a 1e-6 relative change of the core's mass.
CHAOS = "core_mass=1.000001"
#: A setting's option that starts every hinge within ±value rad (seeded,
#: :func:`baselines.scoring.start_offsets`): ``euler:0.001:start_noise=0.01`` against
#: ``euler:0.001`` is the backlash floor, how far the honest score's own starts move a gait.
START_NOISE = "start_noise"
#: The backlash floor's start noise, rad: the honest score's (baselines.scoring.NOISE_RAD).
BACKLASH = NOISE_RAD
KINDS = {"cpg": CpgController, "ann": AnnController, "periodic": PeriodicController}

#: A setting's option that builds the robot without contacts between its own parts
#: (``self_collision=0``): what the contact pairs of touching modules cost per step.
SELF_COLLISION = "self_collision"
#: Options of a setting that shape the evaluation rather than ``env.model.opt``.
_BUILD_OPTIONS = (START_NOISE, SELF_COLLISION)

_CONES = {"pyramidal": 0, "elliptic": 1}
_SOLVERS = {"pgs": 0, "cg": 1, "newton": 2}


def apply_options(env: ModBotEnv, options: dict[str, str]) -> None:
    """Set MuJoCo options (or the chaos floor's mass change) on ``env.model``."""
    opt = env.model.opt
    for key, value in options.items():
        if key in _BUILD_OPTIONS:
            continue  # a start or a build argument, not an option: see evaluate
        if key == "core_mass":
            env.model.body_mass[env.model.body("core").id] *= float(value)
        elif key in ("iterations", "ls_iterations"):
            setattr(opt, key, int(value))
        elif key in ("tolerance", "ls_tolerance"):
            setattr(opt, key, float(value))
        elif key == "cone":
            opt.cone = _CONES[value]
        elif key == "solver":
            opt.solver = _SOLVERS[value]
        elif key == "disable":
            for flag in value.split("+"):
                opt.disableflags |= int(getattr(mujoco.mjtDisableBit, f"mjDSBL_{flag.upper()}"))
        else:
            raise ValueError(f"unknown option {key!r} in a candidate")


def evaluate(spec: str, model: str, kind: str, params: np.ndarray, setting: str, threads: int = 0):
    """Displacements (m), divergences and seconds of one core per evaluation.

    ``threads`` MuJoCo threads step the batch (0: every core).
    """
    integrator, timestep, options = parse_integration(setting)
    self_collision = options.get(SELF_COLLISION, "1") not in ("0", "false")
    env = ModBotEnv(
        spec,
        physics=model,
        integrator=integrator,
        timestep=timestep,
        self_collision=self_collision,
    )
    apply_options(env, options)
    controller = KINDS[kind].from_body(env.body)
    evaluator = BatchEvaluator(env, nthread=threads)
    offsets = None
    if START_NOISE in options:  # the honest score's starts: every hinge within ±noise rad
        offsets = start_offsets(len(params), env.num_hinges, float(options[START_NOISE]))
    start = time.perf_counter()
    result = evaluator.evaluate(controller, params, hinge_offsets=offsets)
    # Core-seconds: the batch keeps its threads busy.
    seconds = (time.perf_counter() - start) * (threads or os.cpu_count()) / len(params)
    return result.fitness, result.diverged, seconds


def with_option(setting: str, option: str) -> str:
    """``setting`` with one more ``key=value`` option (``euler:0.001`` + ``core_mass=2``
    is ``euler:0.001:core_mass=2``; ``euler:0.001:cone=elliptic`` + it joins with a comma).
    """
    return f"{setting}{',' if setting.count(':') == 2 else ':'}{option}"


def agreement(fitness, reference, diverged) -> dict:
    fitness, reference = np.asarray(fitness), np.asarray(reference)
    relative = np.abs(fitness - reference) / np.maximum(reference, MIN_DISTANCE)
    return {
        "spearman": float(spearmanr(fitness, reference).statistic),
        "median_relative_difference": float(np.median(relative)),
        "mean_ratio": float(fitness.mean() / max(reference.mean(), MIN_DISTANCE)),
        "mann_whitney_p": float(mannwhitneyu(fitness, reference).pvalue),
        "diverged": int(np.sum(diverged)),
    }


def passes(candidate: dict, paper: dict, chaos: dict) -> bool:
    """Whether a candidate's agreement (one kind, one robot) passes, see the module doc."""
    if candidate["diverged"] or candidate["mann_whitney_p"] < MIN_MANN_WHITNEY_P:
        return False
    good = (
        candidate["spearman"] >= MIN_SPEARMAN
        and candidate["median_relative_difference"] <= MAX_MEDIAN_RELATIVE_DIFFERENCE
    )
    # The paper's step is a floor only where it holds the model (RK4 at 0.5 ms blows up
    # under the damping of the paper's CPG runs); else the chaos floor decides alone.
    paper_holds = not paper["diverged"]
    as_close_as_paper = (
        paper_holds
        and candidate["spearman"] >= paper["spearman"]
        and candidate["median_relative_difference"] <= paper["median_relative_difference"]
    )
    # Neither the paper's own step nor a 1e-6 change of one mass reproduces these gaits one
    # by one: only their distribution is defined, and the Mann-Whitney test judged it.
    chaotic = chaos["spearman"] < MIN_SPEARMAN and (
        not paper_holds or paper["spearman"] < MIN_SPEARMAN
    )
    return good or as_close_as_paper or chaotic


def judge(setting: str, names: list[str], kinds: Sequence[str], score) -> list[str]:
    """The robots of ``names`` that the candidate ``setting`` fails, each with its
    agreement per family (rho / median difference / Holm-adjusted Mann-Whitney p);
    ``score(name, kind, setting, against=None)`` gives an agreement (:func:`agreement`).
    """
    agreements = {(n, k): score(n, k, setting) for n in names for k in kinds}
    adjusted = holm([a["mann_whitney_p"] for a in agreements.values()])
    for a, p in zip(agreements.values(), adjusted):
        a["mann_whitney_p"] = float(p)
    failed = []
    for name in names:
        ok = all(
            passes(
                agreements[name, k],
                score(name, k, PAPER),
                score(name, k, with_option(setting, CHAOS), against=setting),
            )
            for k in kinds
        )
        if not ok:
            detail = ",".join(
                f"{w['spearman']:.2f}/{100 * w['median_relative_difference']:.0f}%"
                f"/p{w['mann_whitney_p']:.2f}" + (f"/{w['diverged']}div" if w["diverged"] else "")
                for w in (agreements[name, k] for k in kinds)
            )
            failed.append(f"{name}({detail})")
    return failed


def references_of(results: dict) -> list[str]:
    """The stored file's reference and its fallbacks, coarsest first."""
    return [results.get("reference", REFERENCE), *results.get("fallback_references", [])]


def held_reference(runs: dict, references: Sequence[str]) -> str | None:
    """The first of ``references`` stored in ``runs`` (one family of one robot) that held
    every gait, or None where none stored did."""
    for reference in references:
        if reference in runs and not any(runs[reference]["diverged"]):
            return reference
    return None


def run_robot(name: str, index: int, args, row: dict, save) -> dict:
    """Fill ``row`` (the stored results of one robot) with what is missing: the references
    in order until one holds every gait of a family, then the paper step, the candidates
    and their chaos floors."""
    spec = SUITE_SPECS[name]
    body = ModBotEnv(spec, physics=args.model).body

    def measure(results: dict, kind: str, params: np.ndarray, setting: str) -> None:
        if setting in results:
            return
        fitness, diverged, seconds = evaluate(spec, args.model, kind, params, setting, args.threads)
        results[setting] = {
            "fitness": fitness.tolist(),
            "diverged": diverged.tolist(),
            "seconds": seconds,
            # the date and load they were timed under (absent in entries before it)
            "measured": machine_line("at the end"),
        }
        print(f"  {name} {kind} {setting}: {seconds:.2f} s per evaluation", flush=True)
        save()

    for kind in args.kinds:
        controller = KINDS[kind].from_body(body)
        params = controller.sample_initial_population(
            np.random.default_rng(index), args.controllers
        )
        results = row.setdefault(kind, {})
        for reference in args.reference:  # a fallback only where the one before diverged
            measure(results, kind, params, reference)
            if not any(results[reference]["diverged"]):
                break
        chaos = [with_option(setting, CHAOS) for setting in args.chaos]
        for setting in [PAPER, *args.candidates, *args.chaos, *chaos]:
            measure(results, kind, params, setting)
    return row


def summarise(
    results: dict,
    names: list[str],
    candidates: list[str],
    chaos: list[str],
    kinds: Sequence[str] = tuple(KINDS),
) -> list[str]:
    """The report's lines: floors per robot, then each candidate's pass count and cost.

    Only robots of ``names`` whose paper step and a reference that held every gait
    (:func:`held_reference`) are stored for every family of ``kinds`` are summarised, and
    a candidate passes a robot when it passes every family. Robots on which every stored
    reference diverged are named, not judged.
    """
    references = references_of(results)
    lines = []
    robots, unheld, used = {}, [], {}
    for name in names:
        row = results["robots"].get(name, {})
        if not all(PAPER in row.get(kind, {}) for kind in kinds):
            continue  # the references come first, so a robot with its paper step has them
        held = {(name, kind): held_reference(row[kind], references) for kind in kinds}
        if None in held.values():
            unheld.append(name)
            continue
        robots[name] = row
        used |= held

    def score(name: str, kind: str, setting: str, against: str | None = None) -> dict:
        against = against or used[name, kind]
        runs = results["robots"][name][kind]
        return agreement(
            runs[setting]["fitness"], runs[against]["fitness"], runs[setting]["diverged"]
        )

    def cost(setting: str) -> float:
        return float(np.mean([robots[n][k][setting]["seconds"] for n in robots for k in kinds]))

    lines.append(
        f"model {results['model']!r}, {results['controllers']} controllers per family "
        f"({', '.join(kinds)}) and robot, reference {' then '.join(references)}"
    )
    for reference in references[1:]:
        at = sorted({f"{n} {k}" for (n, k), r in used.items() if r == reference})
        if at:
            lines.append(
                f"judged against {reference}, the references before it diverging: " + ", ".join(at)
            )
    if unheld:
        lines.append(f"not judged, every reference stored diverged: {' '.join(unheld)}")
    lines.append("")
    lines.append(f"floors: rho / median difference, {' | '.join(kinds)}")
    preset = PHYSICS_PRESETS[results["model"]]
    own = f"{preset.integrator}:{preset.timestep}"
    pairs = [(PAPER, None, "paper step vs reference")]
    if all(with_option(own, CHAOS) in robots[n][k] for n in robots for k in kinds):
        pairs.append((with_option(own, CHAOS), own, f"chaos at {own}"))
    # backlash floors: an integration's gaits from the honest score's starts, against
    # the same integration from rest, wherever every robot has both
    for setting in dict.fromkeys([PAPER, *candidates]):
        noisy = with_option(setting, f"{START_NOISE}={BACKLASH}")
        if all(noisy in robots[n][k] and setting in robots[n][k] for n in robots for k in kinds):
            pairs.append((noisy, setting, f"backlash at {setting}"))
    width = 16 * len(kinds)
    lines.append(f"{'robot':<11}" + "".join(f"{label:>{width}}" for *_, label in pairs))
    for name in robots:
        cells = []
        for setting, against, _ in pairs:
            parts = [score(name, k, setting, against) for k in kinds]
            cells.append(
                " | ".join(
                    f"{p['spearman']:.2f}/{100 * p['median_relative_difference']:.0f}%"
                    for p in parts
                )
            )
        lines.append(f"{name:<11}" + "".join(f"{cell:>{width}}" for cell in cells))
    lines.append("")
    lines.append(f"{'candidate':<40}{'s/eval':>8}{'vs paper':>10}{'passes':>8}  fails on")
    paper_held = not any(any(robots[n][k][PAPER]["diverged"]) for n in robots for k in kinds)
    for setting in candidates:
        needs = (setting, with_option(setting, CHAOS))
        if not all(s in robots[n][k] for n in robots for k in kinds for s in needs):
            continue
        failed = judge(setting, list(robots), kinds, score)
        # a paper step that blew up stopped early: its seconds are no cost to compare
        speedup = f"{cost(PAPER) / cost(setting):9.1f}x" if paper_held else f"{'-':>10}"
        lines.append(
            f"{setting:<40}{cost(setting):8.3f}{speedup}"
            f"{len(robots) - len(failed):>5}/{len(robots)}  {' '.join(failed)}"
        )
    for reference in references:
        seconds = [
            robots[n][k][reference]["seconds"] for (n, k), r in used.items() if r == reference
        ]
        if seconds:
            lines.append(f"(reference {reference}: {np.mean(seconds):.3f} s per evaluation)")
    return lines


def save(out: Path, results: dict) -> None:
    """Write the results whole, replacing the file only once written (a kill loses none),
    never through a link (:func:`modbot_gym.files.write_file`)."""
    out.parent.mkdir(parents=True, exist_ok=True)
    write_file(out, json.dumps(results))


#: The largest results file a benchmark resumes from (the convergence of all 20 robots
#: with every candidate is a few MB).
MAX_RESULTS_BYTES = 256 << 20


def stored_results(out: Path, parser: Parser) -> dict:
    """The results a benchmark stored in ``out`` to resume from (``{}`` where there are
    none), ``out`` checked as an output first: a link, a folder, a damaged file or one that
    cannot be written is one line (exit 2) before any work."""
    try:
        check_output(out)
        return read_json(out, MAX_RESULTS_BYTES) if out.exists() else {}
    except (OSError, ValueError) as error:
        parser.error(f"--out: {error}")


def load_results(
    out: Path,
    model: str,
    controllers: int,
    parser: Parser,
    reference: str | Sequence[str] = REFERENCE,
) -> dict:
    """The stored results of ``out`` to resume, or new ones; another model's, count's or
    (first) reference's file is refused (exit 2). A file without a reference has the
    default's. Fallback references (``reference``'s after the first) join the file's,
    coarsest first."""
    primary, *fallbacks = [reference] if isinstance(reference, str) else reference
    results = stored_results(out, parser)
    if not results:
        results = {"model": model, "controllers": controllers, "reference": primary, "robots": {}}
    stored = (results["model"], results["controllers"], results.get("reference", REFERENCE))
    if stored != (model, controllers, primary):
        parser.error(
            f"{out} holds model {stored[0]!r} with {stored[1]} controllers per kind against "
            f"{stored[2]}: pass the same, or another --out"
        )
    merged = dict.fromkeys([*results.get("fallback_references", []), *fallbacks])
    if merged:
        results["fallback_references"] = sorted(merged, key=lambda s: -parse_integration(s)[1])
    return results


@command
def main(argv: list[str] | None = None) -> dict:
    parser = Parser(prog="python -m benchmarks.convergence", description=__doc__.splitlines()[0])
    parser.add_argument(
        "--model",
        default="fast",
        choices=list(PHYSICS_PRESETS),
        help="the preset whose servo model is tested (default %(default)s)",
    )
    add_robots(parser)
    parser.add_argument("--controllers", type=int, default=15, help="per family")
    parser.add_argument(
        "--kinds",
        nargs="+",
        default=list(KINDS),
        choices=list(KINDS),
        help="the controller families (default all)",
    )
    parser.add_argument(
        "--threads", type=int, default=0, help="MuJoCo threads per batch (default 0: every core)"
    )
    parser.add_argument(
        "--candidates",
        nargs="+",
        default=CANDIDATES,
        metavar="INTEGRATOR:TIMESTEP[:KEY=VALUE,...]",
        help="the integrations to test, space-separated (commas separate a candidate's options)",
    )
    parser.add_argument(
        "--chaos",
        nargs="+",
        metavar="INTEGRATOR:TIMESTEP[:KEY=VALUE,...]",
        help="integrations at which to measure the chaos floor (default: every candidate)",
    )
    parser.add_argument(
        "--reference",
        nargs="+",
        default=[REFERENCE],
        metavar="INTEGRATOR:TIMESTEP",
        help=f"what every setting is judged against (default {REFERENCE}, half the paper's "
        "step; as-run-cpg needs rk4:0.0001, RK4 blowing up under its damping at 0.25 ms), "
        "then finer fallbacks for a family on which the one before diverged "
        "(rk4:0.0001 rk4:0.00005)",
    )
    parser.add_argument("--out", help="default benchmarks/results/convergence_<model>.json")
    parser.add_argument("--report", action="store_true", help="print the stored results only")
    args = parser.parse_args(argv)
    args.chaos = args.candidates if args.chaos is None else args.chaos
    settings = (("--candidates", args.candidates), ("--chaos", args.chaos))
    for flag, candidates in (*settings, ("--reference", args.reference)):
        for candidate in candidates:
            try:
                parse_integration(candidate)
            except ValueError as error:
                parser.error(f"{flag}: {error}")
    out = Path(args.out or f"benchmarks/results/convergence_{args.model}.json")
    results = load_results(out, args.model, args.controllers, parser, args.reference)
    args.reference = references_of(results)  # the file's fallbacks too, coarsest first
    if not args.report:
        for name in args.robots:
            print(f"{name}:", flush=True)
            row = results["robots"].setdefault(name, {})
            run_robot(name, SUITE.index(name), args, row, save=lambda: save(out, results))
    # the families asked for that some robot has: a file made before a family existed
    # (the periodic gaits) still reports the families it holds
    stored = {kind for row in results["robots"].values() for kind in row}
    kinds = [kind for kind in args.kinds if kind in stored]
    lines = summarise(results, args.robots, args.candidates, args.chaos, kinds)
    print("\n".join(lines))
    return results


if __name__ == "__main__":
    main()
