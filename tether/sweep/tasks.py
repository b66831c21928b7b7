"""Sweeps: many plan (-> fly -> measure) runs, each one pure task, one row each.

A sweep is the cross product ``scenarios x limits x methods x seeds`` under one set of
:class:`Conditions` (airframe, wind, turbulence, GNSS noise, plan only or flown). Each
element is a :class:`Task`: it carries the scenario's *text*, not its path, so it is a pure
function of its inputs and runs the same in this process, in a local worker process or on a
Dask worker on another machine. :func:`run_task` turns it into a :class:`Row`; bad input
becomes a row with its ``error``. ``task_id`` hashes every input, so a resumed sweep knows
which rows it already has (:mod:`tether.sweep.store`), and executors
(:mod:`tether.sweep.pool`) retry a task whose worker died.

Rows are flat records (scalars only: they go to Parquet and CSV): the plan's figures and,
for a flown task, the scalar fields of the run's :class:`telemetry.summary.Summary` under
the same names (its tuples as counts: ``outages``, ``handovers``, ``short_reconnects``,
``merged_reconnects``).
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import math
import re
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from planning import PLANNERS, PlanOptions
from scenarios import library
from scenarios.errors import InputError, TetherError
from scenarios.model import Scenario, check_station_names, load_text
from telemetry.summary import Summary
from tether.atomic import replacing

#: Methods whose grid takes a neighbour range (``paper-dp:6``).
GRID_METHODS = ("paper-dp", "grid-exact")
#: The most tasks one sweep may hold (``--seeds 0-300000000`` is refused, not expanded).
MAX_TASKS = 1_000_000
#: A task fails at most this many times (a bug or a dead worker) before it is a row with
#: its error.
MAX_ATTEMPTS = 2


# ------------------------------------------------------------------------------- inputs


@dataclass(frozen=True)
class Method:
    """A planner and, for the grid methods, its neighbour range (``paper-dp:6``)."""

    name: str
    neighbor_range: int | None = None

    @property
    def label(self) -> str:
        return self.name if self.neighbor_range is None else f"{self.name}:{self.neighbor_range}"

    @classmethod
    def parse(cls, text: str) -> Method:
        """``exact``, ``paper-dp``, ``paper-dp:6`` ...; one :class:`InputError` otherwise."""
        name, sep, n = text.strip().partition(":")
        if name not in PLANNERS:
            raise InputError(
                f"--methods: unknown method {name!r} (choose from {', '.join(PLANNERS)})"
            )
        if not sep:
            return cls(name)
        if name not in GRID_METHODS:
            raise InputError(
                f"--methods: {text!r}: only {' and '.join(GRID_METHODS)} take a neighbour range"
            )
        if not n.isdigit() or not 1 <= int(n) <= 20:
            raise InputError(
                f"--methods: {text!r}: the neighbour range is a whole number of cells, 1-20"
            )
        return cls(name, int(n))


@dataclass(frozen=True)
class Conditions:
    """What every task of a sweep shares. ``None`` keeps the scenario's own value."""

    airframe: str | None = None
    wind_mps: tuple[float, float] | None = None
    wind_error_mps: float | None = None
    turbulence: str | None = None
    gnss_sigma_m: float | None = None
    plan_only: bool = False
    #: a folder for each task's logs (plan, summary, MCAP, rrd) under this root, if set
    log_root: str | None = None

    def to_json(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["wind_mps"] = list(self.wind_mps) if self.wind_mps is not None else None
        if self.wind_error_mps is None:  # unset: the options (and task ids) of before it
            del d["wind_error_mps"]
        return d

    def apply(self, s: Scenario) -> Scenario:
        """``s`` under these conditions (each value validated by the scenario's own checks)."""
        if self.wind_mps is not None:
            s = s.with_changes("flight", wind_mps=tuple(self.wind_mps))
        if self.wind_error_mps is not None:
            s = s.with_changes("flight", wind_error_mps=float(self.wind_error_mps))
        if self.turbulence is not None:
            s = s.with_changes("flight", turbulence=self.turbulence)
        if self.gnss_sigma_m is not None:
            if not (math.isfinite(self.gnss_sigma_m) and self.gnss_sigma_m >= 0):
                raise InputError(f"--gnss-sigma-m: must be >= 0, got {self.gnss_sigma_m:g}")
            s = s.with_changes("gnss", sigma_h_m=self.gnss_sigma_m)
        return s


@dataclass(frozen=True)
class ScenarioInput:
    """A scenario as the user named it and the text it had when the sweep started."""

    name: str
    source: str
    text: str

    @functools.cached_property
    def sha256(self) -> str:
        return hashlib.sha256(self.text.encode("utf-8")).hexdigest()

    @classmethod
    def read(cls, name: str) -> ScenarioInput:
        """The text of a file or bundled scenario. An unreadable file is one line here; a
        file that reads but does not parse is left to its tasks (rows with the error)."""
        path = Path(name)
        if path.exists() or name.endswith(".toml") or path.is_absolute():
            if not path.is_file():
                what = (
                    "no such file"
                    if not path.exists()
                    else "is a directory, not a scenario file"
                    if path.is_dir()
                    else "not a regular file"
                )
                raise InputError(f"{name}: {what}")
            try:
                return cls(name, str(path), path.read_text(encoding="utf-8"))
            except (OSError, UnicodeDecodeError) as exc:
                raise InputError(f"{name}: cannot read: {exc}") from None
        s = library.load(name)  # a bundled name, or one line saying there is none
        return cls(name, s.source, s.text)


@dataclass(frozen=True)
class Task:
    """One ``(scenario, limit, method, seed)`` of a sweep. ``None``: the scenario's own."""

    scenario: ScenarioInput
    max_disconnect_s: float | None
    method: Method
    seed: int | None
    conditions: Conditions

    @functools.cached_property
    def task_id(self) -> str:
        """A hash of every input: equal ids, equal rows."""
        key = json.dumps(
            [
                self.scenario.sha256,
                self.scenario.name,
                None if self.max_disconnect_s is None else repr(float(self.max_disconnect_s)),
                self.method.label,
                self.seed,
                self.conditions.to_json(),
            ]
        )
        return hashlib.sha256(key.encode("utf-8")).hexdigest()[:20]

    @property
    def folder_name(self) -> str:
        """The task's log folder: readable, safe as a path segment, and distinct for distinct
        tasks (limits 4 and 4.0000001 differ: the limit is written in full, and a hash of the
        inputs ends the name)."""
        tau = "file" if self.max_disconnect_s is None else repr(float(self.max_disconnect_s))
        seed = "file" if self.seed is None else str(self.seed)
        text = f"{self.scenario.name}-tau{tau}-{self.method.label}-seed{seed}"
        slug = re.sub(r"[^A-Za-z0-9.+-]+", "_", text).strip("._")[:120]
        return f"{slug}-{self.task_id[:10]}"


def tasks(
    scenarios: Sequence[ScenarioInput],
    limits_s: Sequence[float | None],
    methods: Sequence[Method],
    seeds: Sequence[int | None],
    conditions: Conditions = Conditions(),
) -> Iterator[Task]:
    """The cross product, scenarios outermost and seeds innermost, lazily (a range of seeds
    is never listed out)."""
    for sc in scenarios:  # not itertools.product, which would list every axis first
        for tau in limits_s:
            for m in methods:
                for seed in seeds:
                    yield Task(sc, tau, m, seed, conditions)


def count_tasks(
    scenarios: Sequence[Any], limits: Sequence[Any], methods: Sequence[Any], seeds: Sequence[Any]
) -> int:
    """How many tasks the axes make; one line if over :data:`MAX_TASKS`."""
    axes = {"scenarios": scenarios, "limits": limits, "methods": methods, "seeds": seeds}
    n = math.prod(len(a) for a in axes.values())
    if n > MAX_TASKS:
        sizes = " x ".join(f"{len(a):,} {name}" for name, a in axes.items())
        raise InputError(f"the sweep has {n:,} tasks ({sizes}); the limit is {MAX_TASKS:,}")
    return n


# ---------------------------------------------------------------------------------- rows


@dataclass(frozen=True)
class Row:
    """One task's outcome. Strings are never ``None`` (``""``: none); numbers and flags are
    ``None`` where they do not apply (a plan-only task has no flight; an error no plan).

    The first block names the task as asked (``max_disconnect_s``/``seed`` filled from the
    scenario when the sweep kept its own); the plan block comes from the
    :class:`~planning.records.Plan`; the flight block is the run's
    :class:`~telemetry.summary.Summary` (same names; counts for its lists).
    """

    task_id: str
    scenario: str
    max_disconnect_s: float | None
    method: str
    seed: int | None
    error: str
    attempts: int
    wall_s: float
    #: the task's CPU time (its process's): what it costs whatever else shares the machine
    cpu_s: float
    # the plan
    scenario_name: str
    feasible: bool | None
    planned_length_m: float | None
    planned_longest_outage_s: float | None
    min_feasible_disconnect_s: float | None
    plan_time_s: float | None
    plan_reason: str
    dp_sweeps: int | None
    dp_iteration_bound_x: float | None
    # the flight: telemetry.summary.Summary
    airframe: str
    link_model: str
    flown_length_m: float | None
    flight_status: str
    flight_reason: str
    duration_s: float | None
    flown_longest_outage_s: float | None
    flown_longest_outage_m: float | None
    time_over_limit_s: float | None
    outages: int | None
    handovers: int | None
    short_reconnects: int | None
    merged_reconnects: int | None
    verdict: str
    reason: str

    @property
    def ok(self) -> bool:
        return not self.error

    @property
    def flown(self) -> bool:
        return self.flight_status not in ("", "not-flown")

    def result(self) -> Row:
        """The row without what depends on where and when it ran (``wall_s``, ``cpu_s``,
        ``attempts``, ``plan_time_s``): equal inputs give equal results."""
        return dataclasses.replace(self, wall_s=0.0, cpu_s=0.0, attempts=0, plan_time_s=None)


ROW_FIELDS: tuple[dataclasses.Field[Any], ...] = dataclasses.fields(Row)
#: Row fields copied from the run's Summary under the same name (tuples become counts).
SUMMARY_FIELDS = (
    "airframe",
    "link_model",
    "flown_length_m",
    "flight_status",
    "flight_reason",
    "duration_s",
    "flown_longest_outage_s",
    "flown_longest_outage_m",
    "time_over_limit_s",
    "outages",
    "handovers",
    "short_reconnects",
    "merged_reconnects",
    "verdict",
    "reason",
)
_EMPTY: dict[str, Any] = {
    f.name: ("" if f.type == "str" else None)
    for f in ROW_FIELDS
    if f.name not in ("task_id", "scenario", "max_disconnect_s", "method", "seed")
}


def _from_summary(summary: Summary) -> dict[str, Any]:
    d = summary.to_json()
    out = {k: d[k] for k in SUMMARY_FIELDS}
    for k in ("outages", "short_reconnects", "merged_reconnects"):
        out[k] = len(d[k])
    return out


def _clean(text: str) -> str:
    """One line (rows are CSV lines too)."""
    return " | ".join(line.strip() for line in str(text).splitlines() if line.strip())


def error_row(
    task: Task, error: str, attempts: int = 1, wall_s: float = 0.0, cpu_s: float = 0.0
) -> Row:
    fields: dict[str, Any] = _EMPTY | {
        "task_id": task.task_id,
        "scenario": task.scenario.name,
        "max_disconnect_s": task.max_disconnect_s,
        "method": task.method.label,
        "seed": task.seed,
        "error": _clean(error) or "error",
        "attempts": attempts,
        "wall_s": wall_s,
        "cpu_s": cpu_s,
    }
    return Row(**fields)


def run_task(task: Task) -> Row:
    """Run one task here. Bad input (any :class:`TetherError`) is a row with its error;
    anything else is a bug and propagates (executors retry it once, then record it)."""
    from tether.run import RunOptions, run  # heavy imports stay in the worker

    t0, c0 = time.perf_counter(), time.process_time()
    try:
        s = load_text(task.scenario.text, task.scenario.source)
        check_station_names(s)
        if task.max_disconnect_s is not None:
            if not task.max_disconnect_s >= 0:
                raise InputError(f"--max-disconnect-s: must be >= 0, got {task.max_disconnect_s}")
            s = s.with_mission(max_disconnect_s=task.max_disconnect_s)
        if task.seed is not None:
            if task.seed < 0:
                raise InputError(f"--seeds: must be >= 0, got {task.seed}")
            s = dataclasses.replace(s, seed=task.seed)
        c = task.conditions
        s = c.apply(s)
        m = task.method
        plan_options = PlanOptions(
            neighbor_range=m.neighbor_range if m.neighbor_range is not None else 3
        )
        log_dir = Path(c.log_root) / task.folder_name if c.log_root else None
        options = RunOptions(
            method=m.name, plan_options=plan_options, airframe=c.airframe, out_dir=log_dir
        )
        if c.plan_only:
            plan_, summary = _plan_only(s, options), None
        else:
            result = run(s, options)
            plan_, summary = result.plan, result.summary
    except TetherError as exc:
        return error_row(
            task, str(exc), wall_s=time.perf_counter() - t0, cpu_s=time.process_time() - c0
        )
    stats = plan_.stats
    planned_out = plan_.longest_outage_s  # the plan's time rule: in the wind, for a fixed-wing
    fields: dict[str, Any] = _EMPTY | {
        "task_id": task.task_id,
        "scenario": task.scenario.name,
        "max_disconnect_s": s.mission.max_disconnect_s,
        "method": m.label,
        "seed": s.seed,
        "attempts": 1,
        "scenario_name": s.name,
        "feasible": plan_.feasible,
        "planned_length_m": plan_.length_m,
        "planned_longest_outage_s": planned_out
        if planned_out is None or math.isfinite(planned_out)
        else None,
        "min_feasible_disconnect_s": plan_.min_feasible_disconnect_s,
        "plan_time_s": plan_.plan_time_s,
        "plan_reason": _clean(plan_.reason),
        "dp_sweeps": int(stats["sweeps"]) if "sweeps" in stats else None,
        "dp_iteration_bound_x": float(stats["iteration_bound_X"])
        if "iteration_bound_X" in stats
        else None,
        "airframe": c.airframe or s.uav.airframe,
    }
    if summary is not None:
        fields |= _from_summary(summary)
        fields["flight_reason"] = _clean(fields["flight_reason"])
        fields["reason"] = _clean(fields["reason"])
    fields["wall_s"] = time.perf_counter() - t0
    fields["cpu_s"] = time.process_time() - c0
    return Row(**fields)


def _plan_only(s: Scenario, options: Any) -> Any:
    """The plan ``run`` would fly: what ``V`` means, the flyable turn radius and margins
    from the airframe (``tether.options.with_flight``, as ``run`` has them)."""
    from planning import plan
    from tether.options import with_flight

    airframe = options.airframe or s.uav.airframe
    where = "--airframe" if options.airframe is not None else f"{s.source}: uav.airframe"
    from tether.coverage import planning_map

    p = plan(
        s,
        options.method,
        with_flight(options.plan_options, s, airframe, where),
        radio_map=planning_map(s),
    )
    if options.out_dir is not None:
        from tether.run import PLAN_FILE

        folder = Path(options.out_dir)
        try:
            folder.mkdir(parents=True, exist_ok=True)
            with replacing(folder / PLAN_FILE) as tmp:
                tmp.write_text(json.dumps(p.to_json(), indent=2, allow_nan=False) + "\n")
        except OSError as exc:
            raise InputError(f"--logs: cannot write {folder}: {exc.strerror or exc}") from None
    return p


@dataclass(frozen=True)
class Failure:
    """A task that raised something other than bad input (a bug), or whose worker died."""

    error: str


def attempt(task: Task) -> Row | Failure:
    """:func:`run_task`, with a bug caught as a :class:`Failure` for the executor to retry."""
    try:
        return run_task(task)
    except Exception as exc:  # a bug: retried once, then recorded
        return Failure(f"{type(exc).__name__}: {exc}")
