"""Does a physics preset change which framework wins? The same study under two presets.

    python -m baselines.study run --physics fast  --robots babyb,snake,gecko,spider \\
        --repetitions 3 --evaluations 100 --db fast.sqlite
    python -m baselines.study run --physics paper --robots babyb,snake,gecko,spider \\
        --repetitions 3 --evaluations 100 --db paper.sqlite
    python -m benchmarks.preset_study fast.sqlite paper.sqlite

What users take from the suite is which framework wins where. For every robot that both
databases hold, this prints the frameworks in the order of their mean best speed under each
preset, and the ratio of each pair's mean best speeds with a 95% bootstrap interval
(repetitions resampled within each framework). A robot agrees when the order is the same
under both presets; where it is not, the flipped pairs are checked for overlapping
intervals of their ratio. The check passes when the order agrees on at least 3 of 4
robots (the same share of more), or wherever it does not, the flipped pairs' intervals
overlap.
"""

from __future__ import annotations

import itertools
import sys

import numpy as np

from baselines.study.database import DatabaseError
from baselines.study.report import load
from modbot_gym.cli import ArgumentError, Parser, command

BOOTSTRAP = 10_000


def ratio_interval(x: np.ndarray, y: np.ndarray, rng: np.random.Generator) -> tuple[float, ...]:
    """mean(x) / mean(y) and its 95% percentile-bootstrap interval."""
    bx = rng.choice(x, size=(BOOTSTRAP, len(x))).mean(axis=1)
    by = rng.choice(y, size=(BOOTSTRAP, len(y))).mean(axis=1)
    ratios = bx / np.maximum(by, 1e-12)
    low, high = np.percentile(ratios, [2.5, 97.5])
    return float(x.mean() / y.mean()), float(low), float(high)


def physics_label(settings: dict) -> str:
    """``paper``, or ``paper:implicitfast:0.001`` where the study overrode the integration."""
    overrides = [str(settings[k]) for k in ("integrator", "timestep") if settings.get(k)]
    return ":".join([settings["physics"], *overrides])


def compare(paths: list[str], seed: int = 0) -> bool:
    studies = [load(path) for path in paths]
    labels = [physics_label(study.settings) for study in studies]
    robots = [r for r in studies[0].robots if all(r in s.robots for s in studies[1:])]
    frameworks = [f for f in studies[0].frameworks if all(f in s.frameworks for s in studies)]
    if not robots or len(frameworks) < 2:
        raise ValueError("the databases share no robot with two or more frameworks")
    budget = min(s.budget for s in studies)
    rng = np.random.default_rng(seed)

    def final(study, framework, robot):
        return study.curves[framework, robot][:, budget - 1]

    print(
        f"presets {' vs '.join(labels)}; best speed (cm/s) after {budget} evaluations, "
        f"{', '.join(f'{len(final(s, frameworks[0], robots[0]))} repetitions' for s in studies)}"
    )
    agree, flips_overlap = 0, True
    for robot in robots:
        print(f"\n{robot}")
        orders, ratios = [], []
        for label, study in zip(labels, studies):
            means = {f: final(study, f, robot).mean() for f in frameworks}
            order = sorted(frameworks, key=means.get, reverse=True)
            orders.append(order)
            cells = "  ".join(
                f"{f} {means[f]:.2f} ± {final(study, f, robot).std(ddof=1):.2f}" for f in order
            )
            print(f"  {label:<9} order {' > '.join(order)}:  {cells}")
            ratios.append(
                {
                    (f, g): ratio_interval(final(study, f, robot), final(study, g, robot), rng)
                    for f, g in itertools.permutations(frameworks, 2)
                }
            )
        for f, g in itertools.combinations(frameworks, 2):
            cells = "   ".join(
                f"{label} {r[f, g][0]:.2f} [{r[f, g][1]:.2f}, {r[f, g][2]:.2f}]"
                for label, r in zip(labels, ratios)
            )
            print(f"  {f}/{g}: {cells}")
        same = all(order == orders[0] for order in orders)
        agree += same
        if not same:
            flipped = [
                (f, g)
                for f, g in itertools.combinations(frameworks, 2)
                if len({order.index(f) < order.index(g) for order in orders}) > 1
            ]
            for f, g in flipped:
                (_, a_low, a_high), (_, b_low, b_high) = (r[f, g] for r in ratios[:2])
                overlap = a_low <= b_high and b_low <= a_high
                flips_overlap &= overlap
                print(
                    f"  flipped {f} vs {g}: intervals {'overlap' if overlap else 'do NOT overlap'}"
                )
        print(f"  order {'agrees' if same else 'differs'}")
    needed = int(np.ceil(0.75 * len(robots)))
    ok = agree >= needed or flips_overlap
    print(
        f"\norder agrees on {agree} of {len(robots)} robots (needed {needed}); "
        f"flipped pairs' intervals {'all overlap' if flips_overlap else 'do not all overlap'}: "
        f"{'PASS' if ok else 'FAIL'}"
    )
    return ok


@command
def main(argv: list[str] | None = None) -> int:
    parser = Parser(prog="python -m benchmarks.preset_study", description=__doc__.splitlines()[0])
    parser.add_argument("databases", nargs=2, help="two study databases, one per preset")
    parser.add_argument("--seed", type=int, default=0, help="of the bootstrap")
    args = parser.parse_args(argv)
    try:
        return 0 if compare(args.databases, args.seed) else 1
    except (ValueError, DatabaseError) as exc:  # each names the database
        raise ArgumentError(str(exc), "preset_study") from None


if __name__ == "__main__":
    sys.exit(main())
