"""The comparison study: every framework on every robot, repeated, into one database.

    python -m baselines.study run                       # the paper's study: 3 x 20 x 20 runs
    python -m baselines.study run --workers 8 --db study.sqlite
    python -m baselines.study run --backend ray --address auto   # on a Ray cluster
    python -m baselines.study status --db study.sqlite     # how far, and how long the rest
    python -m baselines.study replay --db study.sqlite     # learned controllers, under RK4 too
    python -m baselines.study gaits --db study.sqlite --robot spider   # one robot's gaits
    python -m baselines.study report --db study.sqlite --out report/
    python -m baselines.study compare --db a.sqlite --db b.sqlite --out compared/

``run`` makes one learning run per (framework, robot, repetition), each one ``learn()``
of ``baselines.train``'s model of the framework, seeded by
:func:`~baselines.study.runner.run_seed`, and writes the evaluations of each run, as it
finishes, into the SQLite database (:mod:`baselines.study.database`). Running the same
command again skips the done runs and redoes the others; a database made with other
settings (evaluations, physics, episode length, hyperparameters) is refused. The settings
are a :class:`~baselines.study.settings.StudySettings`, checked when made (a ``ValueError``
naming the field), and :func:`~baselines.study.runner.run_study` checks its other
arguments the same way before it opens the database. ``status`` prints one line: the
runs by status and framework, the repetitions complete, the worker hours spent and the
rest's time projected from the done runs' own times. ``replay`` scores what every done
run learned, under the study's integration and others, and what it had learned at its
checkpoints (evaluations 100, 200, 600, 1000), by their mean speed from 20 starts
perturbed ±0.01 rad (:mod:`baselines.study.replay`, :func:`baselines.evaluate`),
resumably, into the same database; ``gaits`` draws the paths one robot's learned
controllers take from such starts (:mod:`baselines.study.gaits`).
``report`` writes
the paper's figures and tables, the KPIs and a verdict on each of the paper's claims
(:mod:`baselines.study.report`, :mod:`baselines.study.verdicts`), reading the database
without writing to it, so it can run while the study does. ``compare`` sets the verdicts
of two or more studies side by side, each on the paper's measure and on its honest
score, each verdict with the figure that decided it
(:func:`baselines.study.report.compare_studies`).

====================  =====================================================================
option of ``run``     meaning
====================  =====================================================================
``--frameworks``      ``a,b`` or ``a b``: ``cpg-revde,ann-revde,drl-ppo`` (default), also
                      ``cpg-cmaes``, ``ann-cmaes``, ``mlp-revde``, ``mlp-cmaes``
                      (:mod:`baselines.frameworks`)
``--robots``          ``a,b`` or ``a b``, robots of the suite, or ``all`` (the default: all
                      20 of ``modbot_gym.SUITE``, or every body of ``--suite``)
``--suite``           a folder of body specs (``zoo.generate``'s output)
``--repetitions``     runs per framework and robot (default 20)
``--evaluations``     30 s episodes per run (default 1000)
``--physics``         a preset of ``modbot_gym.PHYSICS_PRESETS`` (default ``paper``)
``--timestep``        overrides the preset's time step, s (recorded in the settings)
``--integrator``      overrides the preset's integrator (recorded in the settings)
``--max-episode-steps``  control steps per evaluation (default 150; fewer for smoke tests)
``--env-kwargs``      ``key:value`` arguments of every run's environment
``--db``              the database (default ``study.sqlite``)
``--workers``         runs at a time, one core each (default every core; Ray: every CPU)
``--backend``         ``local`` worker processes (default) or ``ray`` tasks
``--address``         the Ray cluster to join; without it a local Ray is started
====================  =====================================================================

Cost: an evaluation costs the same for each framework, the MuJoCo steps of one 30 s
episode (``benchmarks/cost_table.py`` times them per robot and preset; ``docs/environments.md``
and ``benchmarks/results/`` hold the figures). At the paper's physics the paper's 1200 runs of
1000 evaluations are a cluster's work (``--backend ray``).

A reduced study that fits a laptop: 3 robots, 2 repetitions, 20 evaluations (RevDE
completes its second generation, so 40; PPO 2 updates of 10 episodes), the ``revolve2``
physics, 18 runs; its report is in ``docs/reduced_study/`` (its ``report.md`` says how
long it took)::

    python -m baselines.study run --robots spider,gecko,snake --repetitions 2 \
        --evaluations 20 --physics revolve2 --db reduced.sqlite
    python -m baselines.study report --db reduced.sqlite --out docs/reduced_study/

A budget that is not 10 + 30 k makes RevDE finish its last generation (the database keeps
every evaluation; the report reads only the first ``--evaluations`` of each run).

Exit status of ``run``: 0 when every run is done, 1 when some failed (run it again), 2 for
a bad command line, a database with other settings, or a file that is not a study
database of this version (damaged, of something else, or older), which is left untouched.
Several drivers may run on one database at once (each run is leased to one of them), and
a worker that dies fails only its own run, which is retried (3 tries in all).
"""

from typing import Any

from baselines.frameworks import DEFAULT_FRAMEWORKS, FRAMEWORKS
from baselines.study.database import Database, SettingsMismatch
from baselines.study.runner import run_seed, run_study
from baselines.study.settings import StudySettings
from baselines.study.worker import execute_run

__all__ = [
    "DEFAULT_FRAMEWORKS",
    "FRAMEWORKS",
    "Database",
    "SettingsMismatch",
    "StudySettings",
    "execute_run",
    "run_seed",
    "run_study",
    "write_report",
]


def __getattr__(name: str) -> Any:
    # write_report, imported when first used: matplotlib and scipy come with it
    if name == "write_report":
        from baselines.study.report import write_report

        globals()[name] = write_report
        return write_report
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
