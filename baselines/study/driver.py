"""The driver's loop over a study's runs: claim each under a lease, hand it to a worker
pool, renew the leases while the runs go on, and store each result (or its failure).

A run is stored only while this driver still holds its lease (:meth:`~baselines.study.
database.Database.record_done`); a run another live driver holds is looked at again
every :data:`POLL_S` s; a run whose worker fails or dies is retried up to
``max_attempts`` times in all, and its traceback kept in the runs table.
"""

from __future__ import annotations

import sqlite3
import sys
import time
import traceback
from collections import deque
from typing import Any

from tqdm.auto import tqdm

from baselines.study.database import Database
from baselines.study.pools import LocalPool, RayPool
from baselines.study.worker import RunSpec

__all__ = ["LEASE_RENEW_S", "LEASE_S", "MAX_ATTEMPTS", "POLL_S", "drive"]

#: A driver's lease on a run, s: renewed every LEASE_RENEW_S while the run goes on, so it
#: only runs out when the driver is gone (or frozen) that long.
LEASE_S = 600.0
LEASE_RENEW_S = 20.0
#: How often a driver looks again at runs that another driver holds, s.
POLL_S = 2.0
#: Tries of one run within one ``run_study``: a worker's death or error is retried.
MAX_ATTEMPTS = 3


def drive(
    db: Database,
    pool: LocalPool | RayPool,
    owner: str,
    queue: deque[RunSpec],
    summary: dict[str, int],
    *,
    planned: int,
    progress: bool,
    max_attempts: int,
    lease_s: float,
) -> None:
    """Claim, run and record the runs of ``queue`` until none is left, counting them in
    ``summary`` (a tqdm bar of the ``planned`` runs on stderr with ``progress``); then
    close ``pool`` and hand back the runs still held (on an error too)."""
    try:
        bar = tqdm(
            total=planned,
            initial=summary["done_before"],
            unit="run",
            disable=not progress,
            file=sys.stderr,
        )
        try:
            _claim_and_record(db, pool, owner, queue, summary, bar, max_attempts, lease_s)
        finally:
            bar.close()
    finally:
        pool.close()
        db.release(owner)


def _claim_and_record(
    db: Database,
    pool: LocalPool | RayPool,
    owner: str,
    queue: deque[RunSpec],
    summary: dict[str, int],
    bar: tqdm,
    max_attempts: int,
    lease_s: float,
) -> None:
    """The loop of :func:`drive`: claim runs while there are slots, wait for one, renew
    the leases, store what returned."""
    in_flight: dict[Any, RunSpec] = {}
    held: list[RunSpec] = []  # runs another live driver holds: looked at again later
    tries: dict[tuple[str, str, int], int] = {}
    renewed = time.monotonic()
    while queue or in_flight or held:
        while queue and len(in_flight) < pool.slots:
            spec = queue.popleft()
            state = db.claim(spec.key, owner, lease_s)
            if state == "claimed":
                tries[spec.key] = tries.get(spec.key, 0) + 1
                in_flight[pool.submit(spec)] = spec
            elif state == "held":
                held.append(spec)
            else:  # another driver finished it meanwhile
                summary["done_elsewhere" if state == "done" else "failed"] += 1
                bar.update()
        if not in_flight:
            if held:
                time.sleep(POLL_S)
                queue.extend(held)
                held.clear()
            continue
        ready = pool.wait(in_flight, timeout=LEASE_RENEW_S)
        if time.monotonic() - renewed >= LEASE_RENEW_S / 2:
            db.renew(owner, lease_s)
            renewed = time.monotonic()
        for handle in ready:
            spec = in_flight.pop(handle)
            _finish(db, pool, owner, handle, spec, tries, queue, held, summary, bar, max_attempts)


def _finish(
    db: Database,
    pool: LocalPool | RayPool,
    owner: str,
    handle: Any,
    spec: RunSpec,
    tries: dict[tuple[str, str, int], int],
    queue: deque[RunSpec],
    held: list[RunSpec],
    summary: dict[str, int],
    bar: tqdm,
    max_attempts: int,
) -> None:
    """Store a returned run, or record its failure and queue it again while tries remain."""
    name = "/".join(map(str, spec.key))
    error = None
    try:
        result = pool.result(handle)
    except RuntimeError as exc:  # the run raised in its worker (its traceback), or it died
        result, error = None, str(exc.args[0]) if exc.args else type(exc).__name__
    except Exception:  # Ray's errors for a task that failed or whose worker died
        result, error = None, traceback.format_exc()
    if result is not None:
        try:
            if not db.record_done(spec.key, owner, **vars(result)):
                bar.write(
                    f"{name}: its lease ran out, another driver has it: not stored", sys.stderr
                )
                held.append(spec)
                return
            summary["done_now"] += 1
        except sqlite3.IntegrityError as exc:  # e.g. a NaN fitness
            error = f"{type(exc).__name__}: cannot store: {exc}"
    if error is not None:
        retry = tries[spec.key] < max_attempts
        db.record_failed(spec.key, owner, error, retry=retry)
        last = error.strip().splitlines()[-1] if error.strip() else "unknown error"
        note = "; retrying" if retry else ""
        bar.write(
            f"{name} failed (try {tries[spec.key]} of {max_attempts}): {last}{note}", sys.stderr
        )
        if retry:
            queue.append(spec)
            return
        summary["failed"] += 1
    bar.update()
    bar.set_postfix(failed=summary["failed"], refresh=False)
