"""Running sweep tasks: on local worker processes (default) or as Ray tasks. Both call `execute` on each task and
hand every outcome to `on_done` as it arrives; the caller stores it, so stopping at any point loses no finished run.

The local pool keeps its own processes rather than a concurrent.futures pool because a run past its timeout must be
stopped: its worker is killed and replaced, and the other runs go on.
"""

from __future__ import annotations

import multiprocessing as mp
import signal
import time
from dataclasses import dataclass
from multiprocessing.connection import wait
from typing import Callable, Optional, Sequence

from agritwin.errors import AgritwinError
from agritwin.sweep.execute import RunOutcome, RunTask, execute

OnDone = Callable[[RunOutcome], None]


@dataclass(frozen=True)
class PoolParams:
    jobs: int
    timeout_s: Optional[float] = None
    poll_s: float = 0.5  # how often a waiting parent checks deadlines


def _worker(conn) -> None:
    # Ctrl-C goes to the whole process group: the parent decides, the workers keep quiet.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    while True:
        try:
            task = conn.recv()
        except EOFError:
            return
        if task is None:
            return
        conn.send(execute(task))


class _Worker:
    def __init__(self, ctx) -> None:
        self.conn, child = ctx.Pipe()
        self.proc = ctx.Process(target=_worker, args=(child,), daemon=True)
        self.proc.start()
        child.close()
        self.task: Optional[RunTask] = None
        self.started = 0.0

    def give(self, task: RunTask) -> None:
        self.task, self.started = task, time.perf_counter()
        self.conn.send(task)

    def kill(self) -> None:
        if self.proc.is_alive():
            self.proc.kill()
        self.proc.join(timeout=5)
        self.conn.close()

    def stop(self) -> None:
        try:
            self.conn.send(None)
        except (OSError, BrokenPipeError):
            pass
        self.proc.join(timeout=5)
        self.kill()


def run_local(tasks: Sequence[RunTask], on_done: OnDone, *, params: PoolParams) -> None:
    """Run every task on `params.jobs` worker processes (spawned: each starts clean, with no PyBullet state)."""
    ctx = mp.get_context("spawn")
    pending = list(reversed(tasks))
    workers = [_Worker(ctx) for _ in range(max(1, min(params.jobs, len(tasks))))]
    try:
        for w in workers:
            if pending:
                w.give(pending.pop())
        while any(w.task is not None for w in workers):
            busy = {w.conn: w for w in workers if w.task is not None}
            ready = wait(list(busy), timeout=params.poll_s)
            now = time.perf_counter()
            for conn in ready:
                w = busy[conn]
                try:
                    outcome = conn.recv()
                except (EOFError, OSError):
                    code = w.proc.exitcode
                    outcome = RunOutcome(w.task.run_id, "error", None, f"worker process died (exit code {code})",
                                         now - w.started)
                    workers[workers.index(w)] = w = _replace(w, ctx)
                w.task = None
                on_done(outcome)
            for i, w in enumerate(workers):
                if w.task is not None and params.timeout_s is not None and now - w.started > params.timeout_s:
                    task, elapsed = w.task, now - w.started
                    workers[i] = _replace(w, ctx)
                    on_done(RunOutcome(task.run_id, "timeout", None,
                                       f"stopped after {params.timeout_s:g} s (the sweep's timeout_s)", elapsed))
            for w in workers:
                if w.task is None and pending:
                    w.give(pending.pop())
    finally:
        for w in workers:
            if w.task is None:
                w.stop()
            else:
                w.kill()


def _replace(w: _Worker, ctx) -> _Worker:
    w.kill()
    return _Worker(ctx)


class _RunTimeout(Exception):
    pass


def _alarm(signum, frame):
    raise _RunTimeout


def execute_with_alarm(task: RunTask, timeout_s: Optional[float]) -> RunOutcome:
    """`execute` stopped by SIGALRM after timeout_s (in a process of its own, e.g. a Ray worker)."""
    if timeout_s is None:
        return execute(task)
    wall0 = time.perf_counter()
    previous = signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, timeout_s)
    try:
        return execute(task)
    except _RunTimeout:
        return RunOutcome(task.run_id, "timeout", None, f"stopped after {timeout_s:g} s (the sweep's timeout_s)",
                          time.perf_counter() - wall0)
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def run_ray(tasks: Sequence[RunTask], on_done: OnDone, *, params: PoolParams, address: Optional[str]) -> None:
    """Each task a Ray task, on the cluster at `address` or on a local Ray started for the sweep."""
    try:
        import ray
    except ImportError:
        raise AgritwinError("--ray: Ray is not installed (pip install 'agritwin[cluster]')") from None
    started_here = not ray.is_initialized()
    if started_here:
        try:
            ray.init(address=address, num_cpus=None if address else params.jobs, include_dashboard=False,
                     log_to_driver=False, logging_level="error")
        except (ConnectionError, ValueError, RuntimeError) as exc:
            raise AgritwinError(f"--ray: cannot reach a Ray cluster at {address or 'local'} ({exc})") from None
    # Ray does not say when a queued task starts, so the task times itself (an alarm in the Ray worker).
    remote = ray.remote(num_cpus=1, max_retries=0)(execute_with_alarm)
    try:
        started, refs = {}, {}
        for task in tasks:
            ref = remote.remote(task, params.timeout_s)
            refs[ref] = task
            started[ref] = time.perf_counter()
        while refs:
            ready, _ = ray.wait(list(refs), num_returns=1, timeout=params.poll_s)
            now = time.perf_counter()
            for ref in ready:
                task = refs.pop(ref)
                try:
                    outcome = ray.get(ref)
                except ray.exceptions.RayError as exc:
                    text = " ".join(str(exc).split())[:300]
                    outcome = RunOutcome(task.run_id, "error", None, f"ray: {text}", now - started[ref])
                on_done(outcome)
    finally:
        for ref in refs:
            ray.cancel(ref, force=True)
        if started_here:
            ray.shutdown()
