"""How much of the learning's best does the honest score keep? Studies side by side.

    python -m benchmarks.kept_share docs/study/study.sqlite docs/physics_check/honest_fast.sqlite \
        --robots babyb snake gecko spider

The paper's measure is a run's best episode in learning, which in chaotic dynamics is
partly luck; the honest score is the mean speed of its learned controller over perturbed
starts (``python -m baselines.study replay``). For each study database given (named by
its physics and integration) and each framework, over the done runs replayed (on
``--robots`` only, where given): the runs, the mean best in learning, the mean honest
score under each run's own integration (its framework's) and the share of the best it
keeps, the ratio of the two means, as the report's "How much of each framework's best is
luck" gives it. A task whose score is reproducible keeps more. Reads the databases only.
"""

from __future__ import annotations

from pathlib import Path

from baselines.frameworks import label
from baselines.study.data import load_replayed_runs
from baselines.study.database import Database, DatabaseError
from baselines.study.episodes import own_reading
from baselines.study.report.numbers import replay_summaries
from modbot_gym.cli import ArgumentError, Parser, command


def kept_shares(db_path: str | Path, robots: list[str] | None = None) -> dict:
    """A study's physics, its own reading's name, and per framework (the runs, the mean
    best in learning, the mean honest score, cm/s, and the share kept) over its done runs
    replayed under their own integrations (on ``robots`` only, where given).

    Raises:
        DatabaseError: no study database, or one whose settings name no integration.
    """
    with Database(db_path, readonly=True) as db:
        settings = db.settings()
        frameworks = list(dict.fromkeys(row[0] for row in db.run_table()))
    name, integration = own_reading(settings, frameworks)
    runs = load_replayed_runs(db_path, {name: integration}, settings["evaluations"])
    chosen = [r for r in runs if not robots or r.robot in robots]
    rows = {
        m.framework: (m.runs, m.best_cm_s, m.under[name].replayed_cm_s, m.under[name].kept)
        for m in replay_summaries(frameworks, chosen, [name])
    }  # the report's means (its "Learned controllers replayed")
    return {"physics": settings["physics"], "integration": name, "frameworks": rows}


@command
def main(argv: list[str] | None = None) -> list[dict]:
    parser = Parser(prog="python -m benchmarks.kept_share", description=__doc__.splitlines()[0])
    parser.add_argument("dbs", nargs="+", metavar="SQLITE", help="study databases, replayed")
    parser.add_argument("--robots", nargs="+", metavar="NAME", help="these robots only")
    args = parser.parse_args(argv)
    found = []
    for db in args.dbs:
        if not Path(db).is_file():
            raise ArgumentError(f"no database {db}")
        try:
            found.append(kept_shares(db, args.robots))
        except DatabaseError as exc:
            raise ArgumentError(str(exc)) from None
    on = f" on {', '.join(args.robots)}" if args.robots else ""
    print(f"mean best in learning / mean honest score, cm/s, and the share kept{on}:")
    for db, study in zip(args.dbs, found, strict=True):
        print(f"{db} ({study['physics']}, {study['integration']}):")
        if not study["frameworks"]:
            print("  no run replayed")
        for framework, (runs, best, honest, kept) in study["frameworks"].items():
            print(
                f"  {label(framework):<11} {runs:>4} runs  {best:6.2f} / {honest:6.2f}  "
                f"kept {kept:.0%}"
            )
    return found


if __name__ == "__main__":
    main()
