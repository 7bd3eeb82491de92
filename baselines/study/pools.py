"""Where a study's runs execute: worker processes of this machine, or Ray tasks.

A pool runs :func:`~baselines.study.worker.execute_run` for each run handed to it
(``submit``), says which have ended (``wait``), and gives each one's result or raises
its error (``result``). Workers never touch the database; every worker's BLAS libraries
and OpenMP run on one thread (:data:`SINGLE_THREAD_ENV`), so that one run takes one core.
"""

from __future__ import annotations

import multiprocessing
import multiprocessing.connection
import os
import signal
import threading
import time
import traceback
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

from baselines.study.worker import RunResult, RunSpec, execute_run

__all__ = [
    "LEARNERS",
    "SINGLE_THREAD_ENV",
    "LocalPool",
    "RayPool",
    "WorkerDied",
    "default_workers",
]

#: Environment of every worker: the BLAS libraries and OpenMP on one thread.
SINGLE_THREAD_ENV = {
    "OMP_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
}
#: The modules a run needs (torch and SB3 with them), imported once in the fork server.
LEARNERS = ("baselines.callbacks", "baselines.cmaes", "baselines.ppo", "baselines.revde")


def _end_with(driver: int) -> None:
    """Worker initializer: exit once the driver is gone (after a SIGKILL nobody says so)."""

    def watch() -> None:
        while True:
            time.sleep(2.0)
            try:
                os.kill(driver, 0)
            except ProcessLookupError:
                os._exit(1)

    threading.Thread(target=watch, daemon=True).start()


class WorkerDied(RuntimeError):
    """A run's worker process ended without a result (killed, out of memory)."""


def _work(spec: RunSpec, conn: multiprocessing.connection.Connection, driver: int) -> None:
    """A local worker process: one run, its result or its traceback sent to the driver."""
    _end_with(driver)
    try:
        conn.send((True, execute_run(spec)))
    except BaseException:
        conn.send((False, traceback.format_exc()))
    finally:
        conn.close()


@dataclass(eq=False)  # hashable by identity: a key of the driver's runs in flight
class _Worker:
    process: multiprocessing.process.BaseProcess
    conn: multiprocessing.connection.Connection


class LocalPool:
    """One worker process per run on this machine (forkserver, or spawn where there is none).

    A process per run, not a pool of reused ones: a pool's worker that dies breaks the
    whole pool and every run in it, a process of its own fails only its run.
    """

    def __init__(self, workers: int | None = None):
        os.environ.update(SINGLE_THREAD_ENV)  # inherited by the workers as they start
        methods = multiprocessing.get_all_start_methods()
        context = multiprocessing.get_context("forkserver" if "forkserver" in methods else "spawn")
        if context.get_start_method() == "forkserver":
            # Imported once in the fork server, so each worker starts without importing torch.
            context.set_forkserver_preload([__name__, *LEARNERS])
        self.context = context
        self.slots = workers or default_workers()
        self.workers: list[_Worker] = []

    def submit(self, spec: RunSpec) -> _Worker:
        receive, send = self.context.Pipe(duplex=False)
        process = self.context.Process(
            target=_work, args=(spec, send, os.getpid()), name="/".join(map(str, spec.key))
        )
        worker = _Worker(process, receive)
        # Listed before it starts: a Ctrl-C or SIGTERM within start() still has close()
        # kill it, where the driver would otherwise wait for it at exit.
        self.workers.append(worker)
        process.start()
        send.close()  # the worker's end: EOF here once the worker is gone
        return worker

    def wait(self, handles: Iterable[_Worker], timeout: float) -> list[_Worker]:
        # The pipe, not only the process: a large result must be read before it can exit.
        by_object: dict[Any, _Worker] = {}
        for worker in handles:
            by_object[worker.conn] = worker
            by_object[worker.process.sentinel] = worker
        ready = multiprocessing.connection.wait(list(by_object), timeout)
        return list(dict.fromkeys(by_object[obj] for obj in ready))

    def result(self, worker: _Worker) -> RunResult:
        try:
            ok, payload = worker.conn.recv()
        except (EOFError, OSError):
            ok, payload = None, None
        finally:
            worker.conn.close()
            worker.process.join()
            self.workers.remove(worker)
        if ok is None:
            code = worker.process.exitcode
            how = (
                f"killed by signal {signal.Signals(-code).name}"
                if code is not None and code < 0
                else f"exit status {code}"
            )
            raise WorkerDied(f"the worker process died without a result ({how})")
        if not ok:
            raise RuntimeError(payload)
        return payload

    def close(self) -> None:
        for worker in self.workers:
            if worker.process.pid is not None:  # started
                worker.process.kill()
                worker.process.join()
            worker.conn.close()
        self.workers.clear()


class RayPool:
    """Ray tasks of one CPU each, on the Ray this process runs or on one it starts.

    Where ``ray.is_initialized()`` (the caller runs Ray) the tasks go to that Ray, and
    ``address`` is not used; else Ray is started at ``address`` (None: a local Ray of
    ``workers`` CPUs). :meth:`close` shuts down only a Ray started here. The tasks run
    :func:`execute_run`, whose module imports :mod:`modbot_gym`, so a worker has the
    ModBot ids registered (a task of the caller's own that calls ``gym.make`` on a bare
    ModBot id needs ``import modbot_gym`` in it, or the ``modbot_gym:`` prefix).
    """

    def __init__(self, workers: int | None, address: str | None):
        import ray

        self.ray = ray
        #: Whether this pool started Ray, and so shuts it down.
        self.started = not ray.is_initialized()
        if self.started:
            ray.init(
                address=address,
                num_cpus=workers if address is None else None,
                include_dashboard=False,
                logging_level="WARNING",
            )
        self.slots = workers or int(ray.cluster_resources().get("CPU", 1))
        # No retries of Ray's own: the driver retries a failed run, and records it.
        self.task = ray.remote(
            num_cpus=1, max_retries=0, runtime_env={"env_vars": SINGLE_THREAD_ENV}
        )(execute_run)

    def submit(self, spec: RunSpec) -> Any:
        return self.task.remote(spec)

    def wait(self, handles: Iterable[Any], timeout: float) -> list[Any]:
        ready, _ = self.ray.wait(list(handles), num_returns=1, timeout=timeout)
        return ready

    def result(self, handle: Any) -> RunResult:
        return self.ray.get(handle)

    def close(self) -> None:
        if self.started:
            self.ray.shutdown()


def default_workers() -> int:
    """The cores this process may use."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1
