"""Sweeps: tasks and rows, the folder (journal, Parquet, resume), executors, the command."""

from __future__ import annotations

import argparse
import csv
import dataclasses
import itertools
import math
import os
import re
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pyarrow.parquet as pq
import pytest
from hypothesis import given
from hypothesis import strategies as st

from planning import plan
from scenarios import library
from scenarios.errors import InputError
from telemetry.mcap_log import read_log
from telemetry.summary import Summary
from tests.helpers import tether
from tether import exits
from tether.commands.sweep import parse_limits, parse_methods, parse_seeds
from tether.figures import write_all
from tether.sweep import (
    MAX_TASKS,
    SUMMARY_FIELDS,
    Conditions,
    Method,
    ScenarioInput,
    Task,
    run_task,
    tasks,
)
from tether.sweep_pool import Stats, run_here, run_local
from tether.sweep_runner import SweepSpec, run_sweep
from tether.sweep_store import CSV_FILE, PARQUET_FILE, iter_csv, read_rows
from tether.verify import wilson_interval

MAP1 = ScenarioInput.read("paper/map1")
MAP2 = ScenarioInput.read("paper/map2")
IDEAL = Conditions(airframe="ideal")
#: eight c172x flights of about a second each (long enough to be killed mid-flight)
FLIGHTS = SweepSpec(
    (MAP2,),
    (2.0, 3.0),
    (Method("exact"), Method("grid-exact")),
    range(2),
    Conditions(airframe="c172x"),
)


def ids(folder: Path) -> list[str]:
    return [r.task_id for r in iter_csv(folder / CSV_FILE)]


# ------------------------------------------------------------------- parsing the options


def test_tasks_are_the_cross_product_in_order_and_lazy() -> None:
    methods = (Method("exact"), Method("paper-dp", 6))
    got = list(tasks([MAP1, MAP2], [1.0, 2.0], methods, [0, 1, 2]))
    assert len(got) == 24
    assert [(t.scenario.name, t.max_disconnect_s, t.method.label, t.seed) for t in got[:4]] == [
        ("paper/map1", 1.0, "exact", 0),
        ("paper/map1", 1.0, "exact", 1),
        ("paper/map1", 1.0, "exact", 2),
        ("paper/map1", 1.0, "paper-dp:6", 0),
    ]
    assert len({t.task_id for t in got}) == 24
    # a million seeds are a range, never a list: the first task takes the first seed only
    drawn: list[int] = []

    class Seeds:
        def __len__(self) -> int:
            return MAX_TASKS

        def __iter__(self) -> Iterator[int]:
            for s in range(MAX_TASKS):
                drawn.append(s)
                yield s

    first = next(tasks([MAP1], [None], methods, Seeds()))  # type: ignore[arg-type]
    assert first.seed == 0 and drawn == [0]


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("0-3", [0, 1, 2, 3]),
        ("7", [7]),
        ("1,5,7", [1, 5, 7]),
        ("0-2,10-11", [0, 1, 2, 10, 11]),
        ("3,3,1-3", [3, 1, 2]),
    ],
)
def test_seeds(text: str, expected: list[int]) -> None:
    assert list(parse_seeds(text)) == expected


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("5-1", "'5-1' is a reversed range (the first seed must not exceed the last: 1-5)"),
        ("0-300000000", "makes 300,000,001 seeds; the limit is 1,000,000 tasks"),
        ("-3", "seeds are N, N-M"),
        ("a-b", "seeds are N, N-M"),
        ("", "no seeds"),
    ],
)
def test_bad_seeds_are_one_line(text: str, message: str) -> None:
    with pytest.raises(argparse.ArgumentTypeError) as exc:
        parse_seeds(text)
    assert message in str(exc.value) and "\n" not in str(exc.value)


def test_limits_and_methods() -> None:
    assert parse_limits("0:12:1") == [float(k) for k in range(13)]
    assert parse_limits("2,4,8") == [2.0, 4.0, 8.0]
    assert parse_limits("0:1:0.25,4") == [0.0, 0.25, 0.5, 0.75, 1.0, 4.0]
    for bad, msg in [
        ("12:0:1", "reversed range"),
        ("0:1e12:1e-6", "the limit is 1,000,000"),
        ("-1", ">= 0"),
        ("nan", ">= 0"),
        ("0:4", "start:stop:step"),
    ]:
        with pytest.raises(argparse.ArgumentTypeError, match=msg):
            parse_limits(bad)
    assert [m.label for m in parse_methods("exact,paper-dp,paper-dp:6,grid-exact:2")] == [
        "exact",
        "paper-dp",
        "paper-dp:6",
        "grid-exact:2",
    ]
    assert parse_methods("paper-dp:6")[0] == Method("paper-dp", 6)
    for bad, msg in [("exact:6", "only paper-dp and grid-exact"), ("nope", "unknown method")]:
        with pytest.raises(argparse.ArgumentTypeError, match=msg):
            parse_methods(bad)


def test_too_many_tasks_is_one_line_naming_the_size() -> None:
    spec = SweepSpec((MAP1, MAP2), (1.0, 2.0, 3.0), (Method("exact"),), range(400_000))
    with pytest.raises(InputError, match=r"2,400,000 tasks \(2 scenarios x 3 limits x "):
        _ = spec.size


def test_log_folders_are_distinct_and_safe() -> None:
    """Limits 4 and 4.0000001 once shared a folder (one corrupt log)."""
    odd = ScenarioInput("../../x/..", "odd", MAP1.text)
    names = {
        Task(sc, tau, m, seed, IDEAL).folder_name
        for sc, tau, m, seed in itertools.product(
            [MAP1, odd], [4.0, 4.0000001, None], [Method("paper-dp"), Method("paper-dp", 6)], [0]
        )
    }
    assert len(names) == 12
    for n in names:
        assert "/" not in n and not n.startswith(".") and n == os.path.basename(n)


# ------------------------------------------------------------------------- rows, one task


def test_a_row_is_the_runners_summary(tmp_path: Path) -> None:
    """The row read back from rows.parquet against the summary.json the same run wrote, and
    against an independent plan: the ideal flyer flies the plan's outages exactly."""
    spec = SweepSpec(
        (MAP2,),
        (12.0, 7.0),
        (Method("exact"), Method("paper-dp")),
        (3,),
        Conditions(airframe="ideal", log_root=str(tmp_path / "runs")),
    )
    run_sweep(spec, tmp_path / "s")
    rows = read_rows(tmp_path / "s")
    assert len(rows) == 4
    for row, task in zip(rows, spec.tasks(), strict=True):
        assert row.task_id == task.task_id and row.error == "" and row.seed == 3
        log = tmp_path / "runs" / task.folder_name
        summary = Summary.from_json(__import__("json").loads((log / "summary.json").read_text()))
        d = summary.to_json()
        for key in SUMMARY_FIELDS:
            expected = len(d[key]) if isinstance(d[key], list) else d[key]
            assert getattr(row, key) == expected, key
        assert row.max_disconnect_s == summary.max_disconnect_s == task.max_disconnect_s
        ref = plan(
            library.load("paper/map2").with_mission(max_disconnect_s=row.max_disconnect_s),
            row.method,
        )
        assert row.planned_length_m == pytest.approx(ref.length_m, rel=1e-12)
        assert row.feasible == ref.feasible
        assert ref.longest_outage_m is not None
        assert row.planned_longest_outage_s == pytest.approx(ref.longest_outage_m / 50.0)
        assert row.flown_longest_outage_s == pytest.approx(row.planned_longest_outage_s, abs=2e-4)
        assert row.verdict == (
            "pass" if row.flown_longest_outage_s <= row.max_disconnect_s else "fail"
        )
        assert (row.dp_sweeps is not None) == (row.method == "paper-dp")
        assert not read_log(log / "run.mcap").truncated


def test_plan_only_rows_have_no_flight() -> None:
    row = run_task(Task(MAP2, 1.0, Method("paper-dp", 6), None, Conditions(plan_only=True)))
    assert row.error == "" and row.feasible is False and not row.flown
    assert row.flight_status == "" and row.verdict == "" and row.flown_length_m is None
    assert row.seed == library.load("paper/map2").seed  # the scenario's own
    assert row.dp_iteration_bound_x is not None and row.dp_sweeps is not None
    assert row.dp_iteration_bound_x < row.dp_sweeps  # eq. (6) does not bound the sweeps


def test_plan_only_rows_are_the_plans_run_would_fly() -> None:
    """A c172x into an 8 m/s headwind on Map 1 at 6 s: the plan-only row is ``tether
    plan``'s (and ``run``'s) plan, timed with the airspeed and the wind, not length / V."""
    from planning import PlanOptions
    from tether.options import with_flight

    wind = Conditions(wind_mps=(-8.0, 0.0), plan_only=True)
    s = wind.apply(library.load("paper/map1").with_mission(max_disconnect_s=6.0))
    for method in ("exact", "flyable"):
        row = run_task(Task(MAP1, 6.0, Method(method), None, wind))
        p = plan(s, method, with_flight(PlanOptions(), s))
        assert p.airspeed_hold and row.error == ""
        assert row.feasible == p.feasible and row.planned_length_m == p.length_m
        assert row.planned_longest_outage_s == pytest.approx(p.longest_outage_s)
        assert p.longest_outage_m is not None
        assert abs(p.longest_outage_m / 50.0 - p.longest_outage_s) > 0.05  # the wind's seconds


def test_a_bad_scenario_is_a_row_with_its_error(tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text(MAP1.text.replace("speed_mps = 50.0", "speed_mps = -5.0"))
    assert "speed_mps = -5.0" in bad.read_text()
    worse = tmp_path / "worse.toml"
    worse.write_text("name = [unclosed")
    spec = SweepSpec(
        (ScenarioInput.read(str(bad)), ScenarioInput.read(str(worse)), MAP1),
        (12.0, -1.0),
        (Method("exact"),),
        (0,),
        IDEAL,
    )
    tally = run_sweep(spec, tmp_path / "s")
    rows = read_rows(tmp_path / "s")
    assert len(rows) == 6
    by = {(r.scenario, r.max_disconnect_s): r for r in rows}
    assert "speed_mps" in by[(str(bad), 12.0)].error
    assert "malformed TOML" in by[(str(worse), 12.0)].error
    assert "--max-disconnect-s: must be >= 0" in by[("paper/map1", -1.0)].error
    assert by[("paper/map1", 12.0)].error == "" and by[("paper/map1", 12.0)].verdict == "pass"
    for r in rows:  # bad input is its row at once, not a bug retried
        assert r.attempts == 1 and not r.error.startswith("failed"), r
    assert tally.exit_code() == exits.BAD_INPUT


def test_a_task_that_fails_twice_is_a_row_with_its_error(monkeypatch: pytest.MonkeyPatch) -> None:
    import tether.sweep as sweep

    calls: list[str] = []

    def buggy(task: Task) -> sweep.Row:
        calls.append(task.task_id)
        if task.max_disconnect_s == 2.0:
            raise ZeroDivisionError("a bug")
        if task.max_disconnect_s == 7.0 and calls.count(task.task_id) == 1:
            raise RuntimeError("once")
        return sweep.error_row(task, "fine")  # stands for a row

    monkeypatch.setattr(sweep, "run_task", buggy)
    stats = Stats()
    rows = list(run_here(tasks([MAP1], [2.0, 7.0, 12.0], [Method("exact")], [0], IDEAL), stats))
    assert [r.attempts for r in rows] == [2, 2, 1]
    assert rows[0].error == "failed 2 times; last: ZeroDivisionError: a bug"
    assert rows[1].error == "fine" and rows[2].error == "fine"
    assert (stats.retried, stats.failed) == (2, 1)


# ------------------------------------------------------------------------------ the folder


def test_resume_skips_done_tasks_and_refuses_other_options(tmp_path: Path) -> None:
    spec = SweepSpec((MAP1,), (4.0, 12.0), (Method("exact"),), range(3), IDEAL)
    first = run_sweep(spec, tmp_path)
    assert (first.ran, first.skipped) == (6, 0)
    again = run_sweep(spec, tmp_path)
    assert (again.ran, again.skipped, again.rows) == (0, 6, 6)
    other = dataclasses.replace(spec, seeds=range(4))
    with pytest.raises(InputError, match=r"holds a sweep with other options \(seeds: was"):
        run_sweep(other, tmp_path)
    assert len(ids(tmp_path)) == 6


def test_a_folder_another_sweep_is_writing_is_refused(tmp_path: Path) -> None:
    """Two sweeps started with the same --out once both ran every task and appended every
    row (325 lines for 180 tasks): the second is refused with one line, and the lock goes
    with the store, also when opening it was refused."""
    from tether.outputs import output_lock

    spec = SweepSpec((MAP1,), (12.0,), (Method("exact"),), range(2), IDEAL)
    with output_lock(tmp_path), pytest.raises(InputError, match=r"is in use by another"):
        run_sweep(spec, tmp_path)
    assert not (tmp_path / CSV_FILE).exists()  # nothing written by the refused one
    run_sweep(spec, tmp_path)
    with pytest.raises(InputError, match="other options"):
        run_sweep(dataclasses.replace(spec, seeds=range(3)), tmp_path)
    assert (run_sweep(spec, tmp_path).skipped, len(ids(tmp_path))) == (2, 2)  # not left locked


def test_a_torn_journal_line_is_cut_and_its_task_redone(tmp_path: Path) -> None:
    spec = SweepSpec((MAP1,), (4.0, 12.0), (Method("exact"),), range(2), IDEAL)
    run_sweep(spec, tmp_path)
    path = tmp_path / CSV_FILE
    lines = path.read_text().splitlines(keepends=True)
    path.write_text("".join(lines[:-1]) + lines[-1][:25])  # killed mid-write
    (tmp_path / PARQUET_FILE).unlink()  # and before the Parquet caught up
    tally = run_sweep(spec, tmp_path)
    assert (tally.ran, tally.skipped) == (1, 3)
    got = ids(tmp_path)
    assert sorted(got) == sorted(t.task_id for t in spec.tasks()) and len(set(got)) == 4
    table = pq.read_table(tmp_path / PARQUET_FILE)
    assert sorted(table.column("task_id").to_pylist()) == sorted(got)
    assert [r.result() for r in read_rows(tmp_path)] == [
        r.result() for r in iter_csv(path)
    ]  # the Parquet holds what the journal holds, value for value


def started(args: list[str], out: Path, rows: int) -> subprocess.Popen[str]:
    """``tether ARGS`` in its own process group (SIGINT as a terminal leaves it), once it
    has written ``rows`` rows to ``out``; its stderr is piped."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "tether.cli", *args],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        if (out / CSV_FILE).exists() and len(ids(out)) >= rows:
            break
        time.sleep(0.02)
    assert proc.poll() is None, "the sweep ended before it could be stopped"
    return proc


def test_a_sweep_killed_midway_and_resumed_has_every_row_once(tmp_path: Path) -> None:
    args = [
        "sweep",
        "paper/map1",
        "--max-disconnect-s",
        "4,7,12",
        "--methods",
        "exact,paper-dp",
        "--seeds",
        "0-2",
        "--airframe",
        "c172x",
        "--workers",
        "2",
        "--out",
        str(tmp_path),
        "--no-figures",
    ]
    proc = started(args, tmp_path, rows=4)
    os.killpg(proc.pid, signal.SIGKILL)  # the sweep and its workers, mid-task
    proc.communicate()
    done = len(ids(tmp_path))
    assert 4 <= done < 18
    r = tether(*args)
    assert r.returncode in (exits.OK, exits.FAILED), r.stderr
    assert f"{done} of 18 tasks done before, skipped" in r.stderr
    got = ids(tmp_path)
    assert len(got) == len(set(got)) == 18
    assert sorted(got) == sorted(pq.read_table(tmp_path / PARQUET_FILE).column(0).to_pylist())
    assert all(r.error == "" for r in read_rows(tmp_path))


def test_ctrl_c_stops_the_sweep_its_workers_and_keeps_its_rows(tmp_path: Path) -> None:
    """Ctrl-C (SIGINT to the process group, as a terminal sends it): one line, exit 130, no
    worker left behind, the Parquet file holding what the journal holds; resumed, every row
    once."""
    args = ["sweep", "paper/map2", "--max-disconnect-s", "2,3,4", "--methods", "exact,paper-dp"]
    args += ["--seeds", "0-2", "--airframe", "c172x", "--workers", "2", "--out", str(tmp_path)]
    args += ["--no-figures"]
    proc = started(args, tmp_path, rows=2)
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == exits.INTERRUPTED, err
    assert err == "tether sweep: interrupted\n", err
    gone = time.monotonic() + 20  # the workers and the fork server end (and are reaped)
    with pytest.raises(ProcessLookupError):
        while time.monotonic() < gone:
            os.killpg(proc.pid, 0)
            time.sleep(0.1)
    done = ids(tmp_path)
    assert 2 <= len(done) < 18
    assert sorted(done) == sorted(pq.read_table(tmp_path / PARQUET_FILE).column(0).to_pylist())
    r = tether(*args)
    assert f"{len(done)} of 18 tasks done before, skipped" in r.stderr, r.stderr
    got = ids(tmp_path)
    assert len(got) == len(set(got)) == 18


# ------------------------------------------------------------------------------ executors


def test_local_pool_and_dask_give_identical_rows(tmp_path: Path) -> None:
    spec = SweepSpec(
        (MAP1, MAP2), (2.0, 12.0), (Method("exact"), Method("paper-dp", 6)), range(2), IDEAL
    )
    run_sweep(spec, tmp_path / "here", workers=1)
    run_sweep(spec, tmp_path / "pool", workers=2)
    run_sweep(spec, tmp_path / "dask", workers=2, scheduler="local")

    def results(name: str) -> list[object]:
        return sorted((r.result() for r in read_rows(tmp_path / name)), key=lambda r: r.task_id)

    here = results("here")
    assert len(here) == 16 and all(r.error == "" for r in here)
    assert results("pool") == here
    assert results("dask") == here


def test_a_worker_killed_mid_task_costs_no_row(tmp_path: Path) -> None:
    """SIGKILL a local worker by pid while it flies: its task is retried, every row once."""
    spec = FLIGHTS
    running: dict[int, tuple[str, float]] = {}
    killed: list[str] = []

    def assigned(task: Task, pid: int) -> None:
        running[pid] = (task.task_id, time.monotonic())

    def row_done(_row: object) -> None:
        if killed:
            return
        pid, (task_id, since) = max(running.items(), key=lambda kv: kv[1][1])
        time.sleep(max(0.0, 0.2 - (time.monotonic() - since)))  # well into its flight
        os.kill(pid, signal.SIGKILL)
        killed.append(task_id)

    tally = run_sweep(spec, tmp_path, workers=2, on_assign=assigned, on_row=row_done)
    rows = read_rows(tmp_path)
    assert len(rows) == len({r.task_id for r in rows}) == 8
    assert all(r.error == "" for r in rows)
    assert tally.stats.workers_lost == 1 and tally.stats.retried == 1
    assert {r.task_id: r.attempts for r in rows}[killed[0]] == 2


def test_a_task_whose_worker_dies_twice_is_a_row_with_its_error(tmp_path: Path) -> None:
    """The local pool's side of 'a task that fails twice is a row with its error': each
    worker that takes the task is SIGKILLed; the sweep goes on and every other row is there."""
    spec = FLIGHTS
    target = next(iter(spec.tasks())).task_id
    kills: list[int] = []

    def assigned(task: Task, pid: int) -> None:
        if task.task_id == target and len(kills) < 5:
            os.kill(pid, signal.SIGKILL)
            kills.append(pid)

    tally = run_sweep(spec, tmp_path, workers=2, on_assign=assigned)
    rows = {r.task_id: r for r in read_rows(tmp_path)}
    assert len(rows) == 8 and len(ids(tmp_path)) == 8
    assert len(kills) == 2 and len(set(kills)) == 2  # two workers, one attempt each
    bad = rows.pop(target)
    assert bad.attempts == 2
    assert bad.error == "failed 2 times; last: its worker process died (signal 9)"
    assert all(r.error == "" for r in rows.values())
    assert (tally.stats.workers_lost, tally.stats.failed) == (2, 1)


def test_a_dask_worker_killed_mid_task_costs_no_row(tmp_path: Path) -> None:
    spec = FLIGHTS
    clients: list[object] = []
    killed: list[int] = []

    def row_done(_row: object) -> None:
        if killed:
            return
        client = clients[0]
        busy = [w for w, keys in client.processing().items() if keys]  # type: ignore[attr-defined]
        pids = client.run(os.getpid, workers=busy[:1])  # type: ignore[attr-defined]
        pid = next(iter(pids.values()))
        os.kill(pid, signal.SIGKILL)
        killed.append(pid)

    run_sweep(
        spec, tmp_path, workers=2, scheduler="local", dask_hook=clients.append, on_row=row_done
    )
    rows = read_rows(tmp_path)
    assert killed and len(rows) == len({r.task_id for r in rows}) == 8
    assert all(r.error == "" for r in rows)


def test_executors_hold_a_bounded_window(tmp_path: Path) -> None:
    """The client pulls tasks as rows come: never the whole sweep at once."""
    from tether.sweep_pool import MAX_BATCH, run_dask

    for name, make, bound in [
        ("local", lambda src, st: run_local(src, 2, st), 2 * 2),  # two a worker
        ("dask", lambda src, st: run_dask(src, "local", 1, st, window=3), 3 * MAX_BATCH),
    ]:
        pulled = 0

        def source() -> object:
            nonlocal pulled
            for t in tasks([MAP1], [12.0], [Method("exact")], range(10_000), IDEAL):
                pulled += 1
                yield t

        rows = make(source(), Stats())
        first = [next(rows) for _ in range(3)]
        rows.close()
        assert len(first) == 3
        assert pulled <= 3 + bound, (name, pulled)  # what came back + the window


def test_unreachable_scheduler_is_a_clear_error(tmp_path: Path) -> None:
    spec = SweepSpec((MAP1,), conditions=IDEAL)
    with pytest.raises(InputError, match="--scheduler: cannot reach"):
        run_sweep(spec, tmp_path, scheduler="tcp://127.0.0.1:1", connect_timeout_s=1.0)


# --------------------------------------------------------------------------- the command


def test_cli_exit_codes_follow_the_runs(tmp_path: Path) -> None:
    """Every flight failing is exit 4 (it was 0); an infeasible plan 3; all good 0."""
    r = tether(
        "sweep",
        "paper/map2",
        "--max-disconnect-s",
        "12,12.0",
        "--airframe",
        "c172x",
        "--workers",
        "1",
        "--out",
        str(tmp_path / "fail"),
        "--no-figures",
    )
    assert r.returncode == exits.FAILED, r.stderr
    rows = read_rows(tmp_path / "fail")
    assert [r.verdict for r in rows] == ["fail"]  # make demo's: the optimum's corner is cut
    r = tether(
        "sweep",
        "paper/map2",
        "--max-disconnect-s",
        "1,12",
        "--plan-only",
        "--workers",
        "1",
        "--out",
        str(tmp_path / "infeasible"),
        "--no-figures",
    )
    assert r.returncode == exits.INFEASIBLE, r.stderr
    r = tether(
        "sweep",
        "paper/map2",
        "--methods",
        "flyable",
        "--airframe",
        "c172x",
        "--workers",
        "1",
        "--out",
        str(tmp_path / "ok"),
        "--no-figures",
    )
    assert r.returncode == exits.OK, r.stderr
    assert "sweep: 1 of 1 tasks done" in r.stderr and "1 of 1 flights passed" in r.stderr
    r = tether("sweep", "paper/map2", "--seeds", "5-1")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "reversed range" in r.stderr


CARELESS = [
    (["nosuch/map"], "nosuch/map: no such file or bundled scenario"),
    (["nosuch.toml"], "nosuch.toml: no such file"),
    (["paper/map1", "--seeds", "3-1"], "'3-1' is a reversed range"),
    (["paper/map1", "--max-disconnect-s", "0:12:0"], "start:stop:step with step > 0"),
    (["paper/map1", "--methods", "bogus"], "unknown method 'bogus'"),
    (["paper/map1", "--workers", "0"], "--workers: must be >= 1, got 0"),
    (["paper/map1", "--airframe", "nope"], "--airframe: unknown airframe 'nope'"),
    (["paper/map1", "--scheduler", "nowhere"], "--scheduler: 'nowhere' is not a scheduler"),
    (["paper/map1", "--scheduler", "tcp://:x"], "is not a scheduler address"),
    (["paper/map1", "--out", "{file}"], "--out: cannot create"),
]


@pytest.mark.parametrize(("argv", "fragment"), CARELESS, ids=[" ".join(a) for a, _ in CARELESS])
def test_careless_input_is_one_line(
    argv: list[str], fragment: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Each once a silent wrong answer (an unknown airframe recorded in every row of a
    plan-only sweep) or a traceback (a scheduler address without a port), or checked here."""
    from tether.cli import main

    (tmp_path / "file").write_text("not a folder")
    out = ["--out", str(tmp_path / "s")] if "--out" not in argv else []
    argv = ["sweep", *(a.format(file=tmp_path / "file") for a in argv), *out, "--plan-only"]
    assert main(argv) == exits.BAD_INPUT
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("tether sweep: error: "), err
    assert fragment in err, err
    if "--scheduler" not in argv:  # an address is only found bad by connecting
        assert not (tmp_path / "s").exists()  # refused before anything was written


def test_cli_logs_and_figures(tmp_path: Path) -> None:
    out = tmp_path / "s"
    r = tether(
        "sweep",
        "paper/map1",
        "paper/map2",
        "--max-disconnect-s",
        "4,4.0000001,12",
        "--methods",
        "exact,paper-dp",
        "--seeds",
        "0-1",
        "--airframe",
        "ideal",
        "--turbulence",
        "light",
        "--wind-mps",
        "1,0",
        "--gnss-sigma-m",
        "0.5",
        "--workers",
        "1",
        "--out",
        str(out),
        "--logs",
    )
    assert r.returncode == exits.OK, r.stderr
    rows = read_rows(out)
    assert len(rows) == 24
    folders = sorted((out / "runs").iterdir())
    assert len(folders) == 24  # 4 and 4.0000001 apart
    for f in folders:
        assert not read_log(f / "run.mcap").truncated
    with (out / CSV_FILE).open() as fh:
        assert len(list(csv.DictReader(fh))) == 24
    import matplotlib.image

    for name in ("length_vs_limit", "gap_to_optimum", "flown_vs_planned", "pass_rate"):
        png = out / f"{name}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        img = matplotlib.image.imread(png)
        assert img.shape[0] > 100 and img.shape[1] > 100 and img.std() > 0.01


def test_figures_need_what_they_draw(tmp_path: Path) -> None:
    spec = SweepSpec((MAP2,), (12.0,), (Method("paper-dp"),), conditions=Conditions(plan_only=True))
    run_sweep(spec, tmp_path)
    names = [p.name for p in write_all(read_rows(tmp_path), tmp_path)]
    assert names == ["length_vs_limit.png"]  # no exact rows, no flights


# ------------------------------------------------------------------------------- Wilson


def test_wilson_against_published_values() -> None:
    # Newcombe (1998), Table I: 0/10 -> 0 to 0.2775; 15/148 -> 0.0624 to 0.1605
    lo, hi = wilson_interval(0, 10)
    assert lo == 0.0 and hi == pytest.approx(0.2775, abs=1e-4)
    lo, hi = wilson_interval(15, 148)
    assert (lo, hi) == (pytest.approx(0.0624, abs=1e-4), pytest.approx(0.1605, abs=1e-4))
    lo, hi = wilson_interval(81, 263)
    assert (lo, hi) == (pytest.approx(0.2553, abs=1e-4), pytest.approx(0.3662, abs=1e-4))


@given(st.integers(1, 10_000), st.data())
def test_wilson_holds_the_estimate(n: int, data: st.DataObject) -> None:
    k = data.draw(st.integers(0, n))
    lo, hi = wilson_interval(k, n)
    assert 0.0 <= lo <= k / n <= hi <= 1.0
    assert (lo == 0.0) == (k == 0) and (hi == 1.0) == (k == n)  # exact ends, only there
    # symmetric under swapping successes and failures
    lo2, hi2 = wilson_interval(n - k, n)
    assert math.isclose(lo, 1 - hi2, abs_tol=1e-12) and math.isclose(hi, 1 - lo2, abs_tol=1e-12)


@pytest.mark.parametrize("columns", [100, 0])
def test_a_terminal_gets_a_progress_bar(tmp_path: Path, columns: int) -> None:
    """On a terminal: done/total, rate and ETA (tqdm's bar); elsewhere one summary line.
    A terminal that reports no size (``script``, some CI ptys) once got an empty bar."""
    import fcntl
    import pty
    import struct
    import termios

    leader, follower = pty.openpty()
    fcntl.ioctl(
        follower, termios.TIOCSWINSZ, struct.pack("HHHH", 24 if columns else 0, columns, 0, 0)
    )
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "tether.cli",
            "sweep",
            "paper/map1",
            "--seeds",
            "0-2",
            "--airframe",
            "ideal",
            "--workers",
            "1",
            "--out",
            str(tmp_path),
            "--no-figures",
        ],
        stdout=subprocess.DEVNULL,
        stderr=follower,
    )
    os.close(follower)
    chunks = []
    while True:
        try:
            data = os.read(leader, 4096)
        except OSError:  # the other end closed
            break
        if not data:
            break
        chunks.append(data)
    assert proc.wait(timeout=300) == exits.OK
    os.close(leader)
    text = b"".join(chunks).decode(errors="replace")
    assert re.search(r"sweep: 100%.*\| 3/3 \[\d\d:\d\d<00:00, +[\d.]+task/s\]", text), text
