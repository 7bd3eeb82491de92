"""Does a replay's speed depend on how far its start is perturbed? A study's stored runs.

    python -m benchmarks.replay_chaos --db docs/study/study.sqlite \
        --runs ann-revde/spider/0 ann-revde/ww/0 cpg-revde/spider/0 --scales 1e-12 1e-6 1e-3

``python -m baselines.study replay`` scores what a run learned by the mean speed of
replays from perturbed starts (:mod:`baselines.study.replay`; it first started draw k
k × 1e-6 rad off, now uniformly within ±0.01 rad, :mod:`baselines.scoring`). If the
gaits are chaotic, any perturbation, however small, ends on the same spread of speeds
after enough of 30 s, and that mean does not depend on the scale; if they are not, a
smaller scale leaves the replays at the learned speed. For every run named and every
scale this replays the run's controller ``--draws`` times (draw 0 unperturbed, the
others k × scale rad off, batched by :func:`baselines.scoring.rollout_model`) under its
own integration (its framework's, the study's unless the framework has one of its own),
and prints the mean ± SD of the perturbed draws' speeds beside
draw 0's. Reads the database only.
"""

from __future__ import annotations

import numpy as np

from baselines.scoring import rollout_model
from baselines.study.database import Database, DatabaseError
from baselines.study.episodes import integration_label
from baselines.study.replay import learned_model, own_integration, replay_env
from modbot_gym import speed_cm_s
from modbot_gym.cli import ArgumentError, Parser, command


def run_key(text: str) -> tuple[str, str, int]:
    """``framework/robot/repetition`` as a key."""
    parts = text.split("/")
    if len(parts) != 3 or not parts[2].isdigit():
        raise ArgumentError(f"--runs {text!r}: write framework/robot/repetition")
    return parts[0], parts[1], int(parts[2])


@command
def main(argv: list[str] | None = None) -> dict:
    parser = Parser(prog="python -m benchmarks.replay_chaos", description=__doc__.splitlines()[0])
    parser.add_argument("--db", required=True, help="a study database with stored controllers")
    parser.add_argument("--runs", nargs="+", required=True, metavar="FRAMEWORK/ROBOT/REP")
    parser.add_argument(
        "--scales", nargs="+", type=float, default=[1e-12, 1e-9, 1e-6, 1e-3], metavar="RAD"
    )
    parser.add_argument("--draws", type=int, default=9, help="draw 0 and draws - 1 perturbed")
    args = parser.parse_args(argv)
    if args.draws < 2:
        parser.error(f"--draws must be >= 2, got {args.draws}")
    if any(scale <= 0 for scale in args.scales):
        parser.error(f"--scales must be > 0, got {args.scales}")
    keys = [run_key(text) for text in args.runs]
    found: dict = {}
    try:
        db = Database(args.db, readonly=True)
    except DatabaseError as exc:
        raise ArgumentError(f"--db: {exc}") from None
    with db:
        settings = db.settings()
        under = {key[0]: own_integration(settings, key[0]) for key in keys}
        seconds = float(settings["episode_seconds"])
        print(
            f"{args.db}: replays under {integration_label(under, own_integration(settings))}, "
            f"cm/s; perturbed: mean ± SD of "
            f"{args.draws - 1} draws started k × scale rad off"
        )
        print(f"{'run':<24}{'draw 0':>8}" + "".join(f"{f'{s:g} rad':>16}" for s in args.scales))
        for key in keys:
            try:
                config, model = learned_model(db, key)
            except DatabaseError:
                raise ArgumentError(
                    f"--runs {'/'.join(map(str, key))}: no stored controller"
                ) from None
            cells, row = [], {}
            env = replay_env(config, under[key[0]])
            ladder = np.repeat(np.arange(args.draws, dtype=float)[:, None], env.num_hinges, 1)
            for scale in args.scales:
                fitness = rollout_model(
                    model, env, scale * ladder, episode_steps=config.max_episode_steps, nthread=1
                ).distance
                speeds = speed_cm_s(fitness, seconds)
                row[scale] = speeds.tolist()
                cells.append(f"{speeds[1:].mean():.1f} ± {speeds[1:].std(ddof=1):.1f}")
            env.close()
            name = "/".join(map(str, key))
            found[name] = row
            print(f"{name:<24}{speeds[0]:>8.1f}" + "".join(f"{c:>16}" for c in cells), flush=True)
    means = {s: np.mean([np.mean(r[s][1:]) for r in found.values()]) for s in args.scales}
    print(f"{'mean of the runs':<24}{'':>8}" + "".join(f"{means[s]:>16.1f}" for s in args.scales))
    return found


if __name__ == "__main__":
    main()
