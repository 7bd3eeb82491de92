"""An SB3 callback that records every evaluation, for black-box algorithms and PPO alike.

One *evaluation* is one candidate's episode for RevDE and CMA-ES, and one finished
episode of the rollout for PPO (10 per update in the paper's setting). Every evaluation
becomes a row of ``evaluations.csv`` (written as it happens, so a run that dies keeps
what it finished) and a point of the TensorBoard scalars ``fitness_by_evaluation/*``,
whose step is the evaluation count; the SB3 logger's ``fitness/*`` (against timesteps)
get the same names for all three frameworks.

The best so far is derived from the evaluations recorded: :attr:`FitnessLogger.best_so_far`
is their maximum. Its parameters are the policy's when that evaluation was recorded:
for PPO the policy that sampled the episode, and for RevDE and CMA-ES the candidate
itself, which the algorithm, where the best candidate so far is kept, has just loaded
into its policy.

Checkpoints: at the evaluation counts of :func:`checkpoint_evaluations` the logger keeps
the controller learned so far (:attr:`FitnessLogger.checkpoints`), so that the learning
curve can be scored again later without learning again (:func:`baselines.evaluate`). For
RevDE and CMA-ES that is the best candidate of the evaluations so far; for PPO the policy
after the update that the rollout completing the count ends in (where learning stops
before that update, as at the end of the budget, the policy as it stopped: the final
one).
"""

from __future__ import annotations

import csv
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.logger import TensorBoardOutputFormat

from modbot_gym.files import append_file
from modbot_gym.task import speed_cm_s

__all__ = ["CHECKPOINTS", "FitnessLogger", "ProgressLines", "checkpoint_evaluations"]

CSV_COLUMNS = ("evaluation", "timestep", "fitness_m", "speed_cm_s")
#: The evaluation counts at which a run keeps its controller: the paper's 1000 and the
#: report's boxplots' 200 and 600, and 100, early in learning.
CHECKPOINTS = (100, 200, 600, 1000)


def checkpoint_evaluations(budget: int) -> tuple[int, ...]:
    """The checkpoints of a run of ``budget`` evaluations: those of :data:`CHECKPOINTS`
    below it, and the budget itself (the final controller)."""
    return (*(n for n in CHECKPOINTS if n < budget), budget)


class FitnessLogger(BaseCallback):
    """Writes ``evaluations.csv`` and the per-evaluation TensorBoard scalars.

    Every evaluation is also kept in :attr:`fitness` and :attr:`timesteps`, and the
    policy's parameters at the best of them in :attr:`best_parameters`. An algorithm
    that says which step ends an evaluation (``candidate_fitness`` in the callback's
    locals, as RevDE and CMA-ES do) has one evaluation there; for any other (PPO) every
    finished episode is one.

    Args:
        csv_path: the CSV file to append to (evaluation index, timestep at the end of the
            evaluation, fitness in m, speed in cm/s), or None for none.
        episode_seconds: simulated seconds of one evaluation (30 s), for the speed.
        max_evaluations: stop training once this many evaluations are recorded, or None.
            A budget in timesteps runs away when episodes diverge early (PPO resets a
            diverged environment and goes on within its rollout): this keeps a budget
            of evaluations exact. Without divergence PPO's budget ends at the last step
            of its last rollout, and that rollout's update, whose policy no evaluation
            would see, is skipped.
        checkpoints: the evaluation counts at which to keep the controller (module
            docstring), e.g. :func:`checkpoint_evaluations` of the budget.
        on_checkpoint: called as ``on_checkpoint(evaluation, vector)`` with each
            checkpoint as it is taken (``train`` writes it to the run folder).

    Attributes:
        checkpoints: evaluation count -> the controller's parameters then (float64, the
            policy's ``parameters_to_vector()``), for the counts reached so far.
    """

    def __init__(
        self,
        csv_path: str | Path | None,
        episode_seconds: float,
        verbose: int = 0,
        max_evaluations: int | None = None,
        checkpoints: Sequence[int] = (),
        on_checkpoint: Callable[[int, np.ndarray], None] | None = None,
    ):
        super().__init__(verbose)
        self.max_evaluations = max_evaluations
        self.checkpoints: dict[int, np.ndarray] = {}
        self._checkpoint_at = frozenset(int(n) for n in checkpoints)
        self._on_checkpoint = on_checkpoint
        self._due: list[int] = []  # PPO's counts reached, taken after the update
        self.csv_path = None if csv_path is None else Path(csv_path)
        self.fitness: list[float] = []
        self.timesteps: list[int] = []
        self.episode_seconds = episode_seconds
        self.count = 0
        self.best_parameters: np.ndarray | None = None
        self._file = None
        self._writer = None
        self._tb = None
        self._pending: list[float] = []

    @property
    def best_so_far(self) -> float:
        """The best fitness recorded, m; -inf before the first."""
        return max(self.fitness, default=-np.inf)

    def speed(self, fitness: float) -> float:
        return speed_cm_s(fitness, self.episode_seconds)

    def _on_training_start(self) -> None:
        if self.csv_path is not None:
            new = not self.csv_path.exists()
            self._file = append_file(self.csv_path)  # never through a link; closed at the end
            self._writer = csv.writer(self._file)
            if new:
                self._writer.writerow(CSV_COLUMNS)
        self._tb = next(
            (
                f.writer
                for f in self.logger.output_formats
                if isinstance(f, TensorBoardOutputFormat)
            ),
            None,
        )

    def _write(self, fitness: float, timestep: int) -> None:
        if fitness > self.best_so_far:
            self.best_parameters = self.model.policy.parameters_to_vector()
        self.count += 1
        self.fitness.append(fitness)
        self.timesteps.append(timestep)
        if self._writer is not None:
            row = (self.count, timestep, f"{fitness:.9g}", f"{self.speed(fitness):.9g}")
            self._writer.writerow(row)
            self._file.flush()  # on disk as it happens: a killed run keeps every row
        if self._tb is not None:
            for key, value in (("fitness", fitness), ("best_so_far", self.best_so_far)):
                self._tb.add_scalar(f"fitness_by_evaluation/{key}", value, self.count)
                self._tb.add_scalar(
                    f"fitness_by_evaluation/{key}_cm_s", self.speed(value), self.count
                )

    def _checkpoint(self, vector: np.ndarray) -> None:
        self.checkpoints[self.count] = vector = np.array(vector, dtype=np.float64)
        if self._on_checkpoint is not None:
            self._on_checkpoint(self.count, vector)

    def _take_due(self) -> None:
        """PPO's checkpoints reached before this update: the policy as it is now."""
        vector = self.model.policy.parameters_to_vector()
        for count in self._due:
            self.checkpoints[count] = vector = np.array(vector, dtype=np.float64)
            if self._on_checkpoint is not None:
                self._on_checkpoint(count, vector)
        self._due = []

    def _on_step(self) -> bool:
        if "candidate_fitness" in self.locals:
            # RevDE, CMA-ES: the step that ends a candidate's evaluation carries its fitness
            fitness = self.locals["candidate_fitness"]
            if fitness is None:
                return True
            self._write(float(fitness), self.num_timesteps)
            if self.count in self._checkpoint_at:
                self._checkpoint(self.best_parameters)
            return not self.budget_spent
        for done, info in zip(self.locals["dones"], self.locals["infos"]):
            if done and not self.budget_spent:  # PPO: every finished episode is one
                fitness = float(
                    info.get("distance_from_origin", info.get("episode", {}).get("r", 0.0))
                )
                self._write(fitness, self.num_timesteps)
                self._pending.append(fitness)
                if self.count in self._checkpoint_at:
                    self._due.append(self.count)
        return not self.budget_spent

    @property
    def budget_spent(self) -> bool:
        """Whether ``max_evaluations`` evaluations have been recorded."""
        return self.max_evaluations is not None and self.count >= self.max_evaluations

    def _on_rollout_start(self) -> None:
        if self._due:  # PPO: the update after the rollout that reached them is done
            self._take_due()

    def _on_rollout_end(self) -> None:
        # PPO: the same fitness/* names as the black-box algorithms, per update
        if self._pending:
            values = {
                "fitness/best": max(self._pending),
                "fitness/mean": float(np.mean(self._pending)),
                "fitness/best_so_far": self.best_so_far,
            }
            for key, value in values.items():
                self.logger.record(key, value)
                self.logger.record(f"{key}_cm_s", self.speed(value))
            self.logger.record("time/evaluations", self.count)
            self._pending = []

    def _on_training_end(self) -> None:
        if self._due:  # the last update ran, or learning stopped before it
            self._take_due()
        if self._pending:  # PPO stopped inside a rollout: log its episodes too
            self._on_rollout_end()
            self.logger.dump(step=self.num_timesteps)
        if self._file is not None:
            self._file.close()
            self._file = None


def clock(seconds: float) -> str:
    """``seconds`` as ``m:ss`` (``h:mm:ss`` from an hour on)."""
    minutes, secs = divmod(round(seconds), 60)
    hours, minutes = divmod(minutes, 60)
    return f"{hours}:{minutes:02d}:{secs:02d}" if hours else f"{minutes}:{secs:02d}"


class ProgressLines(BaseCallback):
    """A plain progress line every ``interval`` seconds, for output that is not a terminal.

    A progress bar redraws one line of a terminal; written to a log file it shows
    nothing until the run ends. ``train`` uses this callback instead when its output is
    not a terminal: every ``interval`` seconds (and once at the end) one line such as
    ``progress: 230/1000 evaluations (23%), best so far 9.87 cm/s, 0:51 elapsed, about
    2:51 left``, flushed at once.

    Args:
        fitness_log: the run's :class:`FitnessLogger`, whose count and best so far are
            reported.
        interval: seconds between lines.
        file: where the lines go (default ``sys.stdout`` as it is at each line).
    """

    def __init__(self, fitness_log: FitnessLogger, interval: float = 10.0, file=None):
        super().__init__(0)
        self.fitness_log = fitness_log
        self.interval = float(interval)
        self.file = file
        self._start = self._last = 0.0
        self._printed = -1

    def _on_training_start(self) -> None:
        self._start = self._last = time.monotonic()

    def _line(self, now: float) -> None:
        log = self.fitness_log
        elapsed = now - self._start
        if log.max_evaluations:
            share = log.count / log.max_evaluations
            parts = [f"{log.count}/{log.max_evaluations} evaluations ({100 * share:.0f}%)"]
        else:
            parts = [f"{log.count} evaluations"]
        if log.count:
            parts.append(f"best so far {log.speed(log.best_so_far):.2f} cm/s")
        parts.append(f"{clock(elapsed)} elapsed")
        if log.max_evaluations and 0 < log.count < log.max_evaluations:
            left = elapsed * (log.max_evaluations - log.count) / log.count
            parts.append(f"about {clock(left)} left")
        print("progress: " + ", ".join(parts), file=self.file or sys.stdout, flush=True)
        self._printed = log.count

    def _on_step(self) -> bool:
        now = time.monotonic()
        if now - self._last >= self.interval:
            self._last = now
            self._line(now)
        return True

    def _on_training_end(self) -> None:
        if self._printed != self.fitness_log.count:
            self._line(time.monotonic())
