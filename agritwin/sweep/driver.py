"""A whole sweep: plan, skip what is done, run the rest (local pool or Ray), write results and summaries.

Each finished run is stored the moment it arrives, so Ctrl-C (or a kill) loses only the runs in flight; results.csv
and the summaries are rewritten from the stored records at the end, also after Ctrl-C.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

from agritwin.sweep.execute import RunOutcome, RunTask
from agritwin.sweep.pool import PoolParams, run_local, run_ray
from agritwin.sweep.spec import SweepPlan
from agritwin.sweep.store import SweepStore, result_rows, write_results
from agritwin.sweep.summary import summary_rows, write_summary_csv, write_summary_png


@dataclass(frozen=True)
class SweepReport:
    planned: int
    skipped: int  # done by an earlier invocation
    ran: int
    failed: int  # error or timeout, this invocation
    interrupted: bool
    wall_time_s: float


class SweepProgress:
    """runs done / to do, failures and an ETA from this invocation's pace, on one line (a tty) or a line per run."""

    WIDTH = 30

    def __init__(self, total: int, *, stream=sys.stderr, quiet: bool = False) -> None:
        self.total, self.stream, self.quiet = total, stream, quiet
        self.tty = stream.isatty()
        self.done = self.failed = 0
        self.t0 = time.perf_counter()
        self._show()

    def update(self, outcome: RunOutcome) -> None:
        self.done += 1
        self.failed += outcome.status != "ok"
        self._show()

    def _show(self) -> None:
        if self.quiet or self.total == 0:
            return
        elapsed = time.perf_counter() - self.t0
        eta = elapsed / self.done * (self.total - self.done) if self.done else float("nan")
        bar = "#" * int(self.WIDTH * self.done / self.total)
        eta_text = _clock(eta) if eta == eta else "--:--"
        line = (f"[{bar:<{self.WIDTH}}] {self.done}/{self.total} runs, {self.failed} failed, "
                f"elapsed {_clock(elapsed)}, ETA {eta_text}")
        self.stream.write(("\r" + line) if self.tty else (line + "\n"))
        self.stream.flush()

    def close(self) -> None:
        if self.tty and not self.quiet and self.total:
            self.stream.write("\n")


def _clock(s: float) -> str:
    s = int(round(s))
    return f"{s // 3600}:{s % 3600 // 60:02d}:{s % 60:02d}" if s >= 3600 else f"{s // 60:02d}:{s % 60:02d}"


def run_sweep(plan: SweepPlan, out_dir: Path, *, jobs: int, ray_address: Optional[str] = None,
              use_ray: bool = False, quiet: bool = False) -> SweepReport:
    store = SweepStore(out_dir)
    todo = [r for r in plan.runs if not store.done(r)]
    by_id = {r.run_id: r for r in todo}
    progress = SweepProgress(len(todo), quiet=quiet)
    counts = {"ran": 0, "failed": 0}

    def on_done(outcome: RunOutcome) -> None:
        store.save(by_id[outcome.run_id], outcome, code_version=plan.code_version)
        counts["ran"] += 1
        counts["failed"] += outcome.status != "ok"
        progress.update(outcome)

    tasks = [RunTask(r.run_id, r.scenario_file, r.data, r.seed, r.duration_s) for r in todo]
    params = PoolParams(jobs=jobs, timeout_s=plan.timeout_s)
    wall0 = time.perf_counter()
    interrupted = False
    try:
        if not tasks:
            pass
        elif use_ray:
            run_ray(tasks, on_done, params=params, address=ray_address)
        else:
            run_local(tasks, on_done, params=params)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        progress.close()
        write_outputs(plan, store)
    return SweepReport(planned=len(plan.runs), skipped=len(plan.runs) - len(todo), ran=counts["ran"],
                       failed=counts["failed"], interrupted=interrupted, wall_time_s=time.perf_counter() - wall0)


def write_outputs(plan: SweepPlan, store: SweepStore) -> None:
    rows = result_rows(store.records(plan), plan.grid_keys)
    write_results(store.out_dir / "results.csv", rows, plan.grid_keys)
    summary = summary_rows(rows, plan.grid_keys)
    write_summary_csv(store.out_dir / "summary.csv", summary, plan.grid_keys)
    if summary:
        write_summary_png(store.out_dir / "summary.png", summary, plan.grid_keys)
