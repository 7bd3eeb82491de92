"""What 15 gaits can tell: how firm each pass or fail of the convergence benchmark is.

    python -m benchmarks.convergence_power --model paper --candidates euler:0.001 euler:0.0005
    python -m benchmarks.convergence_power --model as-run --robots babya babyb blokky

:mod:`benchmarks.convergence` judges a candidate integration robot by robot on a handful
of gaits per family (15 by default): a rank correlation of at least 0.9 with the
reference and a median difference of at most 10%, or as close as the paper's own step.
On 15 gaits a rank correlation is a noisy figure, so this reads the stored results again
(nothing is simulated) and resamples each robot's gaits with replacement
(``--resamples`` bootstrap draws, the same gaits for the candidate, the reference, the
paper step and the chaos floor, and the same draws of a robot for every candidate),
applying the benchmark's own rule (:func:`benchmarks.convergence.passes`) to every draw.
A robot's verdict is *firm* where at least ``--firm`` of the draws agree with it (0.9 by
default), else *undecided*: more gaits would be needed to tell. The distribution test
is taken as the benchmark gives it (Holm-adjusted over the candidate's robots and
families), not resampled.

It prints, per candidate, the robots it passes and fails firmly and those undecided,
each undecided one with the share of draws that pass, and per robot and family the 90%
bootstrap interval of the candidate's and the paper step's rank correlation.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from scipy.stats import ConstantInputWarning, rankdata

from baselines.study.stats import holm
from benchmarks.convergence import (
    CHAOS,
    MIN_DISTANCE,
    MIN_MANN_WHITNEY_P,
    PAPER,
    agreement,
    held_reference,
    passes,
    references_of,
    stored_results,
    with_option,
)
from modbot_gym import SUITE
from modbot_gym.cli import Parser, add_robots, command

__all__ = ["bootstrap_agreements", "firmness", "main"]


def _spearman_rows(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Spearman's rho of each row of ``x`` against the same row of ``y`` (ties averaged);
    NaN where a row is constant."""
    rx, ry = rankdata(x, axis=1), rankdata(y, axis=1)
    rx -= rx.mean(axis=1, keepdims=True)
    ry -= ry.mean(axis=1, keepdims=True)
    denominator = np.sqrt((rx**2).sum(axis=1) * (ry**2).sum(axis=1))
    with np.errstate(invalid="ignore", divide="ignore"):
        return (rx * ry).sum(axis=1) / denominator


def bootstrap_agreements(fitness, reference, diverged, draws: np.ndarray) -> list[dict]:
    """:func:`benchmarks.convergence.agreement`'s gait-by-gait figures on each resample of
    ``draws`` (resamples x gaits, indices into the gaits); the distribution test's p is
    left at 1 (the caller applies the benchmark's own)."""
    fitness, reference = np.asarray(fitness)[draws], np.asarray(reference)[draws]
    relative = np.abs(fitness - reference) / np.maximum(reference, MIN_DISTANCE)
    rho = _spearman_rows(fitness, reference)
    median = np.median(relative, axis=1)
    diverged = int(np.sum(diverged))
    return [
        {
            "spearman": float(r),
            "median_relative_difference": float(m),
            "mann_whitney_p": 1.0,
            "diverged": diverged,
        }
        for r, m in zip(rho, median)
    ]


def firmness(
    runs: dict, setting: str, reference: str, mann_whitney_ok: bool, draws: np.ndarray
) -> float:
    """The share of resamples (rows of ``draws``) on which ``setting`` passes one family of
    one robot (``runs``, its stored results), by :func:`benchmarks.convergence.passes`;
    0 where the benchmark's distribution test failed it (``mann_whitney_ok`` False)."""
    if not mann_whitney_ok:
        return 0.0

    def resampled(candidate: str, against: str) -> list[dict]:
        return bootstrap_agreements(
            runs[candidate]["fitness"],
            runs[against]["fitness"],
            runs[candidate]["diverged"],
            draws,
        )

    candidate = resampled(setting, reference)
    paper = resampled(PAPER, reference)
    chaos = resampled(with_option(setting, CHAOS), setting)
    return float(np.mean([passes(c, p, x) for c, p, x in zip(candidate, paper, chaos)]))


def _adjusted_ok(
    results: dict, names: Sequence[str], kinds: Sequence[str], setting: str, used: dict
):
    """Whether the benchmark's Holm-adjusted distribution test passes each (robot, kind),
    against its reference ``used[robot, kind]``."""
    pairs = [(n, k) for n in names for k in kinds]
    p = [
        agreement(
            results["robots"][n][k][setting]["fitness"],
            results["robots"][n][k][used[n, k]]["fitness"],
            results["robots"][n][k][setting]["diverged"],
        )["mann_whitney_p"]
        for n, k in pairs
    ]
    return {pair: q >= MIN_MANN_WHITNEY_P for pair, q in zip(pairs, holm(p))}


def _interval(runs: dict, setting: str, reference: str, draws: np.ndarray) -> str:
    """The 90% bootstrap interval of ``setting``'s rho against ``reference``; "undefined"
    where every resample's is (a setting that diverged on every gait scores all 0)."""
    rho = _spearman_rows(
        np.asarray(runs[setting]["fitness"])[draws], np.asarray(runs[reference]["fitness"])[draws]
    )
    if np.isnan(rho).all():
        return "undefined"
    low, high = np.nanpercentile(rho, [5, 95])
    return f"{low:.2f}-{high:.2f}"


def report(
    results: dict,
    names: Sequence[str],
    candidates: Sequence[str],
    kinds: Sequence[str],
    resamples: int,
    firm: float,
    seed: int,
) -> list[str]:
    """The lines printed: per candidate its firm passes and fails and the undecided robots,
    then per robot and family the 90% intervals of rho (the candidate's, the paper step's)."""
    references = references_of(results)
    lines = [
        f"model {results['model']!r}, reference {' then '.join(references)}, {resamples} "
        f"resamples of {results['controllers']} gaits per family; firm: >= {firm:.0%} of "
        "them agree"
    ]
    # each family judged against the first reference that held its every gait, as the
    # benchmark judges it; robots where none held are not judged
    used = {
        (n, k): held_reference(results["robots"].get(n, {}).get(k, {}), references)
        for n in names
        for k in kinds
    }
    for setting in candidates:
        needs = (PAPER, setting, with_option(setting, CHAOS))
        robots = [
            n
            for n in names
            if all(used[n, k] for k in kinds)
            and all(s in results["robots"][n][k] for k in kinds for s in needs)
        ]
        if not robots:
            continue
        with warnings.catch_warnings():  # a setting that diverged on every gait: constant
            warnings.simplefilter("ignore", ConstantInputWarning)
            ok = _adjusted_ok(results, robots, kinds, setting, used)
        counts = {"passes": [], "fails": [], "undecided": []}
        intervals = []
        for name in robots:
            runs = results["robots"][name]
            n = len(runs[kinds[0]][used[name, kinds[0]]]["fitness"])
            # the same resamples of a robot for every candidate, whichever others are asked
            rng = np.random.default_rng([seed, SUITE.index(name) if name in SUITE else 0])
            draws = rng.integers(0, n, size=(resamples, n))
            shares = [firmness(runs[k], setting, used[name, k], ok[name, k], draws) for k in kinds]
            # a robot passes a resample when every family does; the families' gaits are
            # different controllers, so their resamples are independent
            share = float(np.prod(shares))
            verdict = "passes" if share >= firm else "fails" if share <= 1 - firm else "undecided"
            counts[verdict].append(f"{name}({share:.2f})" if verdict == "undecided" else name)
            intervals.append(
                f"  {name:<11}"
                + " | ".join(
                    f"{k} {_interval(runs[k], setting, used[name, k], draws)}"
                    f" (paper step {_interval(runs[k], PAPER, used[name, k], draws)})"
                    for k in kinds
                )
            )
        lines.append("")
        lines.append(
            f"{setting}: of {len(robots)} robots, passes firmly {len(counts['passes'])}, "
            f"fails firmly {len(counts['fails'])}, undecided {len(counts['undecided'])}"
        )
        for verdict, found in counts.items():
            if found:
                lines.append(f"  {verdict}: {' '.join(found)}")
        lines.append("  90% interval of rho against the reference, per family:")
        lines.extend(intervals)
    return lines


@command
def main(argv: list[str] | None = None) -> list[str]:
    parser = Parser(
        prog="python -m benchmarks.convergence_power", description=__doc__.splitlines()[0]
    )
    parser.add_argument("--model", default="paper", help="whose stored results (default paper)")
    add_robots(parser)
    parser.add_argument("--candidates", nargs="+", required=True, metavar="INTEGRATOR:TIMESTEP")
    parser.add_argument("--kinds", nargs="+", default=["cpg", "ann", "periodic"])
    parser.add_argument("--resamples", type=int, default=1000, help="bootstrap draws (1000)")
    parser.add_argument("--firm", type=float, default=0.9, help="share that makes a verdict firm")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", help="default benchmarks/results/convergence_<model>.json")
    args = parser.parse_args(argv)
    if args.resamples < 10:
        parser.error(f"--resamples must be at least 10, got {args.resamples}")
    if not 0.5 < args.firm < 1:
        parser.error(f"--firm must lie between 0.5 and 1, got {args.firm}")
    out = Path(args.out or f"benchmarks/results/convergence_{args.model}.json")
    results = stored_results(out, parser)
    if not results:
        parser.error(f"--out {out}: no stored results (run benchmarks.convergence first)")
    stored = {kind for row in results["robots"].values() for kind in row}
    kinds = [kind for kind in args.kinds if kind in stored]
    lines = report(
        results, args.robots, args.candidates, kinds, args.resamples, args.firm, args.seed
    )
    print("\n".join(lines))
    return lines


if __name__ == "__main__":
    main()
