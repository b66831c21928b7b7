"""Sweeps: the job grid, the same rows serially, in a process pool and on Dask, bad jobs."""

from __future__ import annotations

import csv
import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import pytest

from scenarios import library
from tether.run import RunOptions, run
from tether.sweep import SweepJob, expand, run_job, run_sweep, summarise, write_rows


def test_expand_is_the_cross_product_in_order(tmp_path: Path) -> None:
    jobs = expand(["a", "b"], [1.0, 2.0], [0, 1, 2], method="exact", log_root=tmp_path)
    assert len(jobs) == 12
    assert [(j.scenario, j.max_disconnect_s, j.seed) for j in jobs[:4]] == [
        ("a", 1.0, 0),
        ("a", 1.0, 1),
        ("a", 1.0, 2),
        ("a", 2.0, 0),
    ]
    assert all(j.method == "exact" for j in jobs)
    assert len({j.log_dir for j in jobs}) == 12  # one log folder per run


def test_a_row_is_the_runners_summary() -> None:
    job = SweepJob("paper/map2", 12.0, 3, airframe="ideal")
    row = run_job(job)
    s = dataclasses.replace(library.load("paper/map2"), seed=3)
    ref = run(s, RunOptions(airframe="ideal"))
    assert row.error is None and row.seed == 3 and row.max_disconnect_s == 12.0
    assert row.planned_length_m == pytest.approx(ref.summary.planned_length_m)
    assert row.flown_longest_outage_s == pytest.approx(ref.summary.flown_longest_outage_s)
    assert row.verdict == ref.summary.verdict == "pass"


def test_pool_and_dask_give_the_serial_rows() -> None:
    jobs = expand(["paper/map1", "paper/map2"], [2.0, 12.0], [0], airframe="ideal")
    serial = run_sweep(jobs, workers=1)
    pool = run_sweep(jobs, workers=2)
    dask = run_sweep(jobs, workers=1, scheduler="local")
    strip = [dataclasses.replace(r, wall_s=0.0) for r in serial]
    assert [dataclasses.replace(r, wall_s=0.0) for r in pool] == strip
    assert [dataclasses.replace(r, wall_s=0.0) for r in dask] == strip
    groups = summarise(serial)
    assert [(g["scenario"], g["max_disconnect_s"], g["passed"]) for g in groups] == [
        ("paper/map1", 2.0, 1),
        ("paper/map1", 12.0, 1),
        ("paper/map2", 2.0, 1),
        ("paper/map2", 12.0, 1),
    ]


def test_pool_workers_write_logs_after_the_parent_has(tmp_path: Path) -> None:
    """The MCAP and rerun writers start native threads: forked workers must still write."""
    from telemetry.mcap_log import read_log

    jobs = expand(["paper/map2"], [12.0], [0, 1, 2], airframe="ideal", log_root=tmp_path)
    first = run_job(jobs[0])  # the SDKs are live in this process before the pool forks
    rows = run_sweep(jobs, workers=2)
    assert first.error is None and all(r.error is None for r in rows)
    for job in jobs:
        log = read_log(Path(job.log_dir or "") / "run.mcap")
        assert not log.truncated and log.messages["/summary"]
        assert (Path(job.log_dir or "") / "run.rrd").stat().st_size > 0


def test_bad_job_is_a_row_not_a_crash() -> None:
    rows = run_sweep(
        [
            SweepJob("paper/map2", -1.0, 0, airframe="ideal"),
            SweepJob("paper/map2", 12.0, 0, airframe="ideal"),
        ]
    )
    assert rows[0].error is not None and "max_disconnect_s" in rows[0].error
    assert rows[1].error is None and rows[1].verdict == "pass"


def test_unreachable_scheduler_is_a_clear_error() -> None:
    from scenarios.errors import InputError

    with pytest.raises(InputError, match="--scheduler"):
        run_sweep(
            [SweepJob("paper/map2", airframe="ideal")],
            scheduler="tcp://127.0.0.1:1",
            connect_timeout_s=1.0,
        )


def test_cli_writes_csv_and_json(tmp_path: Path) -> None:
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "tether.cli",
            "sweep",
            "paper/map2",
            "--max-disconnect-s",
            "1,12",
            "--seeds",
            "0-1",
            "--airframe",
            "ideal",
            "--workers",
            "1",
            "--out",
            str(tmp_path),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr
    with (tmp_path / "sweep.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 4
    assert [row["feasible"] for row in rows] == ["False", "False", "True", "True"]
    data = json.loads((tmp_path / "sweep.json").read_text())
    assert [d["seed"] for d in data] == [0, 1, 0, 1]
    write_rows([], tmp_path / "empty")  # an empty sweep still writes its files
    assert (tmp_path / "empty" / "sweep.csv").read_text().startswith("scenario,")
