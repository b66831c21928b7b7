"""Telemetry as the flight streams it: in blocks, and in the worker process, the run's results
and logs are the ones made after the flight in one go."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
from rerun.chunk import RrdReader

from planning import plan
from scenarios.model import Scenario
from telemetry.mcap_log import read_log
from telemetry.stream import FlightEnd, RunTelemetry, TelemetrySetup
from tests.helpers import SCENARIO_TOML
from tether.cli import main
from tether.run import RunOptions, ideal_flight, rng_streams, run

from .test_link_blocks import _same


def _rows(path: Path) -> dict[tuple[str, bool], list[str]]:
    """Every row of the recording by entity and static-ness, whatever chunk holds it: each
    row's columns (no row ids), sorted."""
    out: dict[tuple[str, bool], list[str]] = {}
    for chunk in RrdReader(path).store().stream():
        rb = chunk.to_record_batch()
        names = [n for n in rb.schema.names if "RowId" not in n]
        cols = {
            n: (rb.column(n).cast("int64") if n == "sim_time" else rb.column(n)).to_pylist()
            for n in names
        }
        rows = out.setdefault((chunk.entity_path, chunk.is_static), [])
        rows += [repr({n: cols[n][i] for n in names}) for i in range(rb.num_rows)]
    return {k: sorted(v) for k, v in out.items()}


def _messages(path: Path) -> dict[str, list[tuple[int, object]]]:
    log = read_log(path)
    assert not log.truncated
    # protobuf messages as their bytes (each read builds its own message classes)
    msgs = {
        topic: [(t, m if isinstance(m, dict) else m.SerializeToString()) for t, m in rows]
        for topic, rows in log.messages.items()
    }
    msgs["/plan"] = [(t, {**m, "plan_time_s": 0.0}) for t, m in msgs["/plan"]]  # wall time
    return msgs


def _telemetry(sc: Scenario, out: Path, sizes: list[int]):  # type: ignore[no-untyped-def]
    p = plan(sc)
    track = ideal_flight(p, sc)
    setup = TelemetrySetup(
        sc, p, "ideal", rng_streams(sc.seed)[1], out / "run.mcap", out / "run.rrd"
    )
    tel = RunTelemetry(setup)
    a = 0
    while a < track.n:
        b = min(a + sizes[a % len(sizes)], track.n)
        tel.add(track.block(a, b))
        a = b
    return tel.finish(FlightEnd(track.status, track.reason))


@pytest.mark.parametrize("model", ["free-space", "3gpp-uma-av"])
def test_a_run_fed_in_blocks_gives_the_run_fed_whole(
    scenario: Scenario, tmp_path: Path, model: str
) -> None:
    # a weak 3GPP link: outages and flicker (planning keeps its free-space disks)
    sc = scenario.with_changes("link", model=model, tx_power_dbm=10.0)
    whole = _telemetry(sc, tmp_path / "whole", [10**9])
    cut = _telemetry(sc, tmp_path / "cut", [1, 7, 61, 2])
    assert whole.trace.outages and whole.trace.n > 500
    assert cut.summary == whole.summary
    _same(cut.trace, whole.trace)
    assert _messages(tmp_path / "cut" / "run.mcap") == _messages(tmp_path / "whole" / "run.mcap")
    assert _rows(tmp_path / "cut" / "run.rrd") == _rows(tmp_path / "whole" / "run.rrd")
    # the series went out as the blocks came: several timed chunks, not one
    chunks = [c for c in RrdReader(tmp_path / "cut" / "run.rrd").store().stream()]
    timed = [c for c in chunks if c.entity_path == "/world/uav" and not c.is_static]
    assert len(timed) > 3


def test_the_worker_gives_the_inline_run(scenario: Scenario, tmp_path: Path) -> None:
    """A JSBSim flight measured and logged in the worker while it flies: the same track,
    trace, summary, log messages and recording as measured after it."""
    sc = scenario.with_changes("uav", airframe="c172x")
    runs = {
        mode: run(sc, RunOptions(out_dir=tmp_path / mode, telemetry=mode))  # type: ignore[arg-type]
        for mode in ("inline", "worker")
    }
    inline, worker = runs["inline"], runs["worker"]
    assert worker.timings.streamed and not inline.timings.streamed
    assert inline.track is not None and worker.track is not None
    assert worker.track.n > 500
    for f in dataclasses.fields(inline.track):
        a, b = getattr(inline.track, f.name), getattr(worker.track, f.name)
        assert np.array_equal(a, b) if isinstance(a, np.ndarray) else a == b, f.name
    assert inline.trace is not None and worker.trace is not None
    _same(worker.trace, inline.trace)
    assert worker.summary == inline.summary
    assert (
        worker.files.keys() == inline.files.keys() == {"plan", "summary", "mcap", "layout", "rrd"}
    )
    assert _messages(worker.files["mcap"]) == _messages(inline.files["mcap"])
    assert read_log(worker.files["mcap"]).metadata == read_log(inline.files["mcap"]).metadata
    assert _rows(worker.files["rrd"]) == _rows(inline.files["rrd"])
    assert json.loads(worker.files["summary"].read_text()) == worker.summary.to_json()


def test_a_log_that_cannot_be_written_is_one_line_before_the_flight(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    scenario_file = tmp_path / "s.toml"
    scenario_file.write_text(SCENARIO_TOML)
    out = tmp_path / "out"
    (out / "run.rrd").mkdir(parents=True)
    for mode in ("worker", "inline"):
        code = main(["run", str(scenario_file), "--airframe", "c172x", "--out", str(out),
                     "--telemetry", mode])  # fmt: skip
        err = capsys.readouterr().err
        assert code == 2 and err.count("\n") == 1, err
        assert f"cannot write {out / 'run.rrd'}" in err
    assert not (out / "summary.json").exists()  # refused before anything was flown


def test_a_dead_worker_is_reported(scenario: Scenario) -> None:
    from tether.worker import TelemetryWorker, WorkerError

    w = TelemetryWorker()
    try:
        w._proc.kill()
        w._proc.wait()
        p = plan(scenario)
        with pytest.raises(WorkerError, match="died"):
            w.begin(TelemetrySetup(scenario, p, "ideal", rng_streams(0)[1]))
            w.finish(FlightEnd("completed"))
    finally:
        w.close()


def test_a_worker_lost_mid_flight_leaves_the_run_to_measure_after_it(
    scenario: Scenario, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from tether import worker as telemetry_worker

    sc = scenario.with_changes("uav", airframe="c172x")
    inline = run(sc, RunOptions(out_dir=tmp_path / "inline"))
    calls = []

    def dies(self, block) -> None:  # type: ignore[no-untyped-def]
        calls.append(block.start)
        self._proc.kill()
        self._proc.wait()
        raise telemetry_worker.WorkerError(self._death())

    monkeypatch.setattr(telemetry_worker.TelemetryWorker, "add", dies)
    with pytest.warns(UserWarning, match="died.*measuring after the flight instead"):
        lost = run(sc, RunOptions(out_dir=tmp_path / "lost", telemetry="worker"))
    assert calls == [0]  # the first block found it dead; the flight went on
    assert not lost.timings.streamed
    assert lost.summary == inline.summary
    assert _messages(tmp_path / "lost" / "run.mcap") == _messages(tmp_path / "inline" / "run.mcap")
    assert _rows(tmp_path / "lost" / "run.rrd") == _rows(tmp_path / "inline" / "run.rrd")


def test_the_logs_of_a_run_whose_process_dies_keep_what_was_flown(
    scenario: Scenario, tmp_path: Path
) -> None:
    """The run's process goes away mid-flight: the worker closes both logs with the samples it
    had; the log reads whole, with no /summary and no flight end."""
    from tether.worker import TelemetryWorker

    p = plan(scenario)
    track = ideal_flight(p, scenario)
    mcap, rrd = tmp_path / "run.mcap", tmp_path / "run.rrd"
    w = TelemetryWorker()
    w.begin(TelemetrySetup(scenario, p, "ideal", rng_streams(0)[1], mcap, rrd))
    w.add(track.block(0, 200))
    w.add(track.block(200, 400))
    w._conn.close()  # as if this process had died
    assert w._proc.wait(timeout=30) == 0
    log = read_log(mcap)
    assert not log.truncated and "tether.flight" not in log.metadata
    assert "/summary" not in log.messages
    poses = log.messages["/uav/pose"]
    assert 390 <= len(poses) <= 399  # all but the newest sample, whose link was not final
    epoch = int(log.metadata["tether.run"]["epoch_ns"])
    assert [t - epoch for t, _ in poses] == [round(t * 1e9) for t in track.t_s[: len(poses)]]
    assert _rows(rrd)[("/world/uav", False)]


def test_the_worker_stays_in_step_after_a_failed_run_and_a_run_given_up_on(
    scenario: Scenario, tmp_path: Path
) -> None:
    """Each run gets its own answer: not a failed run's, not one abandoned mid-wait."""
    from scenarios.errors import InputError
    from tether.worker import TelemetryWorker

    p = plan(scenario)
    track = ideal_flight(p, scenario)
    end = FlightEnd(track.status, track.reason)

    def setup(seed: int, rrd: Path | None = None) -> TelemetrySetup:
        sc = dataclasses.replace(scenario, seed=seed)
        return TelemetrySetup(sc, p, "ideal", rng_streams(seed)[1], None, rrd)

    w = TelemetryWorker()
    try:
        (tmp_path / "dir.rrd").mkdir()
        w.begin(setup(1, tmp_path / "dir.rrd"))  # its recording cannot be opened
        w.add(track.block(0))
        with pytest.raises(InputError, match="cannot write the rerun recording"):
            w.finish(end)
        w.begin(setup(2))
        w.add(track.block(0))
        w._send(("finish", w._run, end))  # its answer is never read: the wait was given up
        w._run = None
        w.begin(setup(3))
        w.add(track.block(0))
        assert w.finish(end).summary.seed == 3
        w.begin(setup(4))
        w.add(track.block(0))
        assert w.finish(end).summary.seed == 4
    finally:
        w.close()


@pytest.mark.parametrize("mode", ["inline", "worker"])
def test_a_flight_that_diverges_is_judged_on_its_finite_part(
    scenario: Scenario, tmp_path: Path, mode: str
) -> None:
    from flightsim.simulate import Fault, FlyOptions

    sc = scenario.with_changes("uav", airframe="c172x")
    options = RunOptions(
        out_dir=tmp_path, telemetry=mode, flight_options=FlyOptions(fault=Fault("nan", 20.0))
    )
    result = run(sc, options)  # type: ignore[arg-type]
    assert result.track is not None and result.trace is not None
    assert not np.all(np.isfinite(result.track.pos_enu_m))  # the track keeps what happened
    assert result.trace.n < result.track.n and result.trace.t_s[-1] < 20.5
    s = result.summary
    assert s.flight_status == "diverged" and s.verdict == "fail"
    assert "diverged" in s.reason
    log = read_log(tmp_path / "run.mcap")
    assert log.metadata["tether.flight"]["flight_status"] == "diverged"
    assert len(log.messages["/uav/pose"]) == result.trace.n


def test_a_run_that_fails_before_flying_leaves_no_logs_and_no_old_verdict(
    scenario: Scenario, tmp_path: Path
) -> None:
    from scenarios.errors import InputError

    sc = scenario.with_changes("uav", airframe="c172x")
    run(sc, RunOptions(out_dir=tmp_path, telemetry="worker"))
    assert (tmp_path / "summary.json").exists() and (tmp_path / "run.mcap").exists()
    too_fast = sc.with_changes("uav", airframe="quad", speed_mps=50.0)  # past its top speed
    with pytest.raises(InputError, match="speed"):
        run(too_fast, RunOptions(out_dir=tmp_path, telemetry="worker"))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plan.json"]


def test_an_unknown_telemetry_mode_is_refused() -> None:
    with pytest.raises(ValueError, match="RunOptions.telemetry: 'Worker'"):
        RunOptions(telemetry="Worker")  # type: ignore[arg-type]
