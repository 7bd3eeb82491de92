"""Validate a faster physics preset against the paper's: same ranking, same distances.

    python -m benchmarks.fast_preset                     # all robots, 30 CPGs, every candidate
    python -m benchmarks.fast_preset --robots gecko spider --controllers 10

For every robot, ``--controllers`` random CPG controllers (N(0, 1) weights, seed 0 for
the first robot, 1 for the second, ...) are evaluated for 30 s under the reference
preset (``paper``: RK4, 0.0005 s) and under each candidate integrator and time step,
all candidates of one robot in one batched call on every core. A candidate passes on a
robot when the Spearman rank correlation of its displacements with the reference is at
least 0.9, the median relative difference |d - d_ref| / d_ref is at most 10%, and no
evaluation diverges. Prints a table per candidate, and the cost of each relative to the
reference, measured in the same run.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
from scipy.stats import spearmanr

from baselines.controllers import CpgController
from baselines.evaluation import BatchEvaluator
from modbot_gym import SUITE, SUITE_SPECS, ModBotEnv

#: Candidates as integrator:timestep.
CANDIDATES = ["rk4:0.001", "implicitfast:0.001", "implicitfast:0.002", "euler:0.002",
              "implicitfast:0.004"]  # fmt: skip
MIN_SPEARMAN = 0.9
MAX_MEDIAN_RELATIVE_DIFFERENCE = 0.10


def evaluate(spec: str, params: np.ndarray, integrator: str, timestep: float):
    env = ModBotEnv(spec, integrator=integrator, timestep=timestep)
    controller = CpgController.from_body(env.body)
    start = time.perf_counter()
    result = BatchEvaluator(env).evaluate(controller, params)
    return result, time.perf_counter() - start


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", nargs="+", default=list(SUITE), choices=SUITE)
    parser.add_argument("--controllers", type=int, default=30)
    parser.add_argument("--reference", default="rk4:0.0005")
    parser.add_argument("--candidates", nargs="+", default=CANDIDATES)
    parser.add_argument("--out", default="benchmarks/results/fast_preset.json")
    parser.add_argument(
        "--reuse",
        action="store_true",
        help="take the reference fitness, and earlier candidates, from --out instead of rerunning",
    )
    args = parser.parse_args(argv)
    earlier = json.loads(Path(args.out).read_text()) if args.reuse else None
    if earlier is not None and earlier["reference"] != args.reference:
        parser.error(f"--reuse: {args.out} has reference {earlier['reference']}")

    def split(item: str) -> tuple[str, float]:
        integrator, _, step = item.partition(":")
        return integrator, float(step)

    results: dict = {"reference": args.reference, "robots": {}}
    if earlier is not None:  # keep the earlier candidates in the file and the table
        args.candidates = list(
            dict.fromkeys([*next(iter(earlier["robots"].values()))["candidates"], *args.candidates])
        )
    seconds = {c: 0.0 for c in [args.reference, *args.candidates]}
    for index, name in enumerate(args.robots):
        spec = SUITE_SPECS[name]
        controller = CpgController.from_body(ModBotEnv(spec).body)
        params = controller.sample_initial_population(
            np.random.default_rng(index), args.controllers
        )
        old = earlier["robots"].get(name) if earlier else None
        if old is not None and len(old["reference"]) == args.controllers:
            reference = np.array(old["reference"])
            seconds[args.reference] += earlier["seconds"][args.reference] / len(earlier["robots"])
        else:
            result, took = evaluate(spec, params, *split(args.reference))
            reference = result.fitness
            seconds[args.reference] += took
        row = {"reference": reference.tolist(), "candidates": {}}
        for candidate in args.candidates:
            if old is not None and candidate in old["candidates"]:
                row["candidates"][candidate] = old["candidates"][candidate]
                seconds[candidate] += earlier["seconds"][candidate] / len(earlier["robots"])
                continue
            result, took = evaluate(spec, params, *split(candidate))
            seconds[candidate] += took
            rho = float(spearmanr(result.fitness, reference).statistic)
            relative = np.abs(result.fitness - reference) / reference
            row["candidates"][candidate] = {
                "fitness": result.fitness.tolist(),
                "spearman": rho,
                "median_relative_difference": float(np.median(relative)),
                "diverged": int(result.diverged.sum()),
            }
        results["robots"][name] = row
        print(f"{name}: done", flush=True)
    results["seconds"] = seconds

    print(f"\nreference {args.reference}, {args.controllers} random CPGs per robot")
    for candidate in args.candidates:
        print(f"\n{candidate}: {seconds[args.reference] / seconds[candidate]:.1f}x faster")
        print(f"{'robot':<11}{'spearman':>9}{'median rel diff':>17}{'diverged':>10}{'pass':>6}")
        passes = 0
        for name, row in results["robots"].items():
            c = row["candidates"][candidate]
            ok = (
                c["spearman"] >= MIN_SPEARMAN
                and c["median_relative_difference"] <= MAX_MEDIAN_RELATIVE_DIFFERENCE
                and c["diverged"] == 0
            )
            passes += ok
            print(f"{name:<11}{c['spearman']:9.3f}{100 * c['median_relative_difference']:16.1f}%"
                  f"{c['diverged']:10d}{'yes' if ok else 'NO':>6}")  # fmt: skip
        print(f"{candidate} passes on {passes} of {len(results['robots'])} robots")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(results, indent=1))
    print(f"\nwrote {out}")
    return results


if __name__ == "__main__":
    main()
