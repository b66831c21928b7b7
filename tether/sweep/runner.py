"""A whole sweep: its tasks, its folder, its executor, its tally and its exit code.

:func:`run_sweep` is what ``tether sweep`` and ``tether reproduce`` call: it opens the
folder (resuming a sweep with the same options, refusing one with other options), runs the
tasks not done yet on the chosen executor and appends each row as it comes; the
:class:`Tally` it returns sums up every row of the folder, the earlier ones too.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tether import exits
from tether.sweep.pool import OnAssign, Stats, run_dask, run_here, run_local
from tether.sweep.store import RowStore, iter_csv
from tether.sweep.tasks import Conditions, Method, Row, ScenarioInput, count_tasks, tasks

OnRow = Callable[[Row], None]


@dataclass(frozen=True)
class SweepSpec:
    """What a sweep runs: the axes and the shared conditions (``None``: the file's own)."""

    scenarios: tuple[ScenarioInput, ...]
    limits_s: tuple[float | None, ...] = (None,)
    methods: tuple[Method, ...] = (Method("exact"),)
    seeds: Sequence[int | None] = (None,)  # a range stays a range
    conditions: Conditions = Conditions()

    @property
    def size(self) -> int:
        return count_tasks(self.scenarios, self.limits_s, self.methods, self.seeds)

    def tasks(self) -> Any:
        return tasks(self.scenarios, self.limits_s, self.methods, self.seeds, self.conditions)

    def options(self) -> dict[str, Any]:
        """The option set a resumed sweep must match (JSON-ready)."""
        seeds = self.seeds
        seed_desc: Any = (
            {"range": [seeds.start, seeds.stop, seeds.step]}
            if isinstance(seeds, range)
            else list(seeds)
        )
        return {
            "scenarios": [[s.name, s.sha256] for s in self.scenarios],
            "max_disconnect_s": [None if t is None else repr(float(t)) for t in self.limits_s],
            "methods": [m.label for m in self.methods],
            "seeds": seed_desc,
            **self.conditions.to_json(),
        }


@dataclass
class Group:
    runs: int = 0
    errors: int = 0
    feasible: int = 0
    flown: int = 0
    passed: int = 0
    worst_flown_outage_s: float | None = None


@dataclass
class Tally:
    """Counts over every row of a sweep folder, per ``(scenario, limit, method)``."""

    groups: dict[tuple[str, float | None, str], Group] = field(default_factory=dict)
    total: int = 0
    skipped: int = 0  # done before this invocation
    ran: int = 0
    first_error: str = ""
    wall_s: float = 0.0
    task_s: float = 0.0  # the tasks' own wall time, summed (this invocation's)
    task_cpu_s: float = 0.0  # ... and their CPU time
    write_s: float = 0.0
    duplicates: int = 0
    stats: Stats = field(default_factory=Stats)

    def add(self, row: Row) -> None:
        g = self.groups.setdefault((row.scenario, row.max_disconnect_s, row.method), Group())
        g.runs += 1
        if row.error:
            g.errors += 1
            self.first_error = self.first_error or row.error
            return
        g.feasible += bool(row.feasible)
        if row.flown:
            g.flown += 1
            g.passed += row.verdict == "pass"
            out = row.flown_longest_outage_s
            if out is not None and (g.worst_flown_outage_s is None or out > g.worst_flown_outage_s):
                g.worst_flown_outage_s = out

    @property
    def rows(self) -> int:
        return sum(g.runs for g in self.groups.values())

    def exit_code(self) -> int:
        """As ``tether run`` would answer for its worst run: 2 if any task had bad input, 4
        if any flight broke the rules, 3 if any plan was infeasible (nothing flown; in a
        plan-only sweep, any infeasible plan), else 0."""
        gs = self.groups.values()
        if any(g.errors for g in gs):
            return exits.BAD_INPUT
        if any(g.flown > g.passed for g in gs):
            return exits.FAILED
        if any(g.feasible < g.runs - g.errors for g in gs):
            return exits.INFEASIBLE
        return exits.OK

    def line(self) -> str:
        """One summary line (what a non-terminal gets instead of a progress bar)."""
        errors = sum(g.errors for g in self.groups.values())
        flown = sum(g.flown for g in self.groups.values())
        passed = sum(g.passed for g in self.groups.values())
        feasible = sum(g.feasible for g in self.groups.values())
        rate = self.ran / self.wall_s if self.wall_s > 0 else math.inf
        parts = [
            f"sweep: {self.rows} of {self.total} tasks done",
            f"{self.ran} run now ({rate:.1f}/s over {self.wall_s:.1f} s)"
            + (f", {self.skipped} skipped (done before)" if self.skipped else ""),
            f"{feasible} feasible plans",
        ]
        if flown:
            parts.append(f"{passed} of {flown} flights passed")
        if errors:
            parts.append(f"{errors} errors")
        s = self.stats
        if s.retried or s.workers_lost:
            parts.append(f"{s.retried} retried, {s.workers_lost} workers lost")
        return "; ".join(parts)


def run_sweep(
    spec: SweepSpec,
    out: Path,
    *,
    workers: int = 1,
    scheduler: str | None = None,
    on_start: Callable[[int, int], None] | None = None,
    on_row: OnRow | None = None,
    on_assign: OnAssign | None = None,
    dask_hook: Callable[[Any], None] | None = None,
    connect_timeout_s: float = 10.0,
) -> Tally:
    """Run the tasks of ``spec`` not yet in ``out`` and return the tally of all of them.

    ``on_start(skipped, total)`` once the folder is open; ``on_row(row)`` after each row is
    written; ``on_assign(task, pid)`` when a local worker starts a task; ``dask_hook(client)``
    once a Dask client is connected (tests reach the cluster through it).

    With ``workers > 1`` the local pool starts its processes with ``forkserver``, which
    imports the calling script's ``__main__``: a script that calls this must do so under
    ``if __name__ == "__main__":``, or each worker would start the sweep again (and
    multiprocessing refuses that with a RuntimeError)."""
    from scenarios.errors import InputError

    if workers < 1:
        raise InputError(f"--workers: must be >= 1, got {workers}")
    tally = Tally(total=spec.size)
    store = RowStore.open(out, spec.options())
    t0 = time.perf_counter()
    finished = False
    try:
        if store.count:
            for row in iter_csv(out / "rows.csv"):
                tally.add(row)
        tally.skipped = store.count
        if on_start is not None:
            on_start(tally.skipped, tally.total)
        todo = (t for t in spec.tasks() if not store.done(t.task_id))
        if scheduler is not None:
            rows = run_dask(
                todo,
                scheduler,
                workers,
                tally.stats,
                connect_timeout_s=connect_timeout_s,
                client_hook=dask_hook,
            )
        elif workers == 1:
            rows = run_here(todo, tally.stats)
        else:
            rows = run_local(todo, workers, tally.stats, on_assign)
        for row in rows:
            if store.add(row):
                tally.ran += 1
                tally.task_s += row.wall_s
                tally.task_cpu_s += row.cpu_s
                tally.add(row)
                if on_row is not None:
                    on_row(row)
        finished = True
    finally:
        store.close(discard=not finished)  # stopped before any row: no trace of it left
        tally.wall_s = time.perf_counter() - t0
        tally.write_s = store.write_s
        tally.duplicates = store.duplicates
    return tally
