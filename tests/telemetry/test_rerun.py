"""The .rrd recordings read back with rerun's RrdReader: entity paths, rows, timelines."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from rerun.chunk import RrdReader

from tether.cli import main

TIMED = (
    "/world/uav",
    "/map/uav",
    "/snr/stations",
    "/snr/best",
    "/snr/min",
    "/outage/current_s",
    "/outage/limit_s",
)
STATIC = (
    "/world/area",
    "/world/stations",
    "/world/coverage",
    "/world/plan",
    "/world/track",
    "/map/stations",
    "/map/plan",
    "/map/track",
    "/map/coverage",
)


def _rows(path: Path) -> tuple[set[str], dict[str, int], set[str], RrdReader]:
    reader = RrdReader(path)
    store = reader.store()
    paths = set(store.schema().entity_paths())
    timed: dict[str, int] = {}
    timelines: set[str] = set()
    for chunk in store.stream():
        if not chunk.is_static:
            timed[chunk.entity_path] = timed.get(chunk.entity_path, 0) + chunk.num_rows
            timelines |= set(chunk.timeline_names)
    return paths, timed, timelines, reader


def _static_column(reader: RrdReader, entity: str, column: str) -> list[object]:
    return [
        v
        for chunk in reader.store().stream()
        if chunk.entity_path == entity and chunk.is_static
        for v in chunk.to_record_batch().column(column).to_pylist()
    ]


def test_recording_layout(run_dir) -> None:
    result, out = run_dir
    paths, timed, timelines, reader = _rows(out / "run.rrd")
    n = result.track.n
    for p in STATIC + TIMED:
        assert p in paths, p
    # every station's SNR in one entity: a series a station, named after it, n rows
    assert timed["/snr/stations"] == n
    names = _static_column(reader, "/snr/stations", "SeriesLines:names")
    assert names == [list(result.trace.station_names)] == [["west", "middle", "GBS3"]]
    widths = {
        len(row)
        for chunk in reader.store().stream()
        if chunk.entity_path == "/snr/stations" and not chunk.is_static
        for row in chunk.to_record_batch().column("Scalars:scalars").to_pylist()
    }
    assert widths == {3}
    for p in TIMED:
        assert timed[p] == n, p
    # only simulation time: no wall-clock log_time, no log_tick
    assert timelines == {"sim_time"}
    assert len(reader.blueprints()) == 1  # the default blueprint is stored with the recording
    (rec,) = reader.recordings()
    assert rec.application_id == "tether"
    assert (
        rec.recording_id
        == f"tether:{result.scenario.name}:{result.plan.method}:ideal:seed{result.scenario.seed}"
    )


def test_replay_rebuilds_the_recording_from_the_log(run_dir, tmp_path: Path) -> None:
    result, out = run_dir
    rrd = tmp_path / "replay.rrd"
    assert main(["replay", str(out / "run.mcap"), "--rrd", str(rrd)]) == 0
    a_paths, a_rows, a_tl, _ = _rows(out / "run.rrd")
    b_paths, b_rows, b_tl, _ = _rows(rrd)
    assert a_paths == b_paths
    assert b_tl == {"sim_time"}
    for p in TIMED:
        assert b_rows[p] == a_rows[p] == result.track.n


def test_replay_of_a_cut_log(run_dir, tmp_path: Path) -> None:
    result, out = run_dir
    data = (out / "run.mcap").read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) // 2])
    assert main(["replay", str(cut)]) == 0
    _, rows, _, _ = _rows(tmp_path / "cut.replay.rrd")
    assert 0 < rows["/world/uav"] < result.track.n


def _content(path: Path) -> dict[tuple[str, bool], list[object]]:
    """Every chunk's data without its row ids: what the recording says, not how it is keyed."""
    out: dict[tuple[str, bool], list[object]] = {}
    for chunk in RrdReader(path).store().stream():
        rb = chunk.to_record_batch()
        cols = {
            n: (rb.column(n).cast("int64") if n == "sim_time" else rb.column(n)).to_pylist()
            for n in rb.schema.names
            if "RowId" not in n
        }
        out.setdefault((chunk.entity_path, chunk.is_static), []).append(cols)
    return out


def test_recording_content_depends_on_the_run_alone(run_dir, tmp_path: Path) -> None:
    from tether.run import RunOptions, run

    result, out = run_dir
    run(result.scenario, RunOptions(airframe="ideal", out_dir=tmp_path, write_mcap=False))
    a, b = _content(out / "run.rrd"), _content(tmp_path / "run.rrd")
    assert a.keys() == b.keys()
    for key in a:
        assert sorted(map(repr, a[key])) == sorted(map(repr, b[key])), key


def test_replay_spawn_opens_the_viewer_on_the_file(run_dir, tmp_path: Path, monkeypatch) -> None:
    import subprocess

    calls: list[list[str]] = []
    monkeypatch.setattr(subprocess, "Popen", lambda args, **kw: calls.append(list(args)))
    _, out = run_dir
    rrd = tmp_path / "spawned.rrd"
    assert main(["replay", str(out / "run.mcap"), "--rrd", str(rrd), "--spawn"]) == 0
    assert len(calls) == 1 and calls[0][-1] == str(rrd) and calls[0][0].endswith("rerun")


def _chunks(path: Path, blueprint: bool = False) -> dict[tuple[str, bool], list[str]]:
    """Every chunk of the recording (or of its one blueprint, with view ids blanked), keyed
    by entity and static-ness: each column's name, Arrow type, metadata and values, without
    row and chunk ids (and the wall-clock ``log_time`` the blueprint API stamps)."""
    import re

    import pyarrow as pa

    reader = RrdReader(path)
    (store,) = reader.blueprints() if blueprint else reader.recordings()
    out: dict[tuple[str, bool], list[str]] = {}
    for chunk in reader.stream(store=store):
        rb = chunk.to_record_batch()

        def values(rb: pa.RecordBatch, name: str) -> list[object]:
            col = rb.column(name)
            if blueprint and "uint8 not null>[16]" in str(col.type):
                return ["<id>"]  # container and view ids: 16 random bytes each
            return (col.cast("int64") if pa.types.is_temporal(col.type) else col).to_pylist()

        cols = [
            (f.name, str(f.type), sorted((f.metadata or {}).items()), values(rb, f.name))
            for f in rb.schema
            if "RowId" not in f.name and f.name != "log_time"  # log_time: blueprints only
        ]
        text = repr(sorted(cols, key=lambda c: c[0]))
        path_ = chunk.entity_path
        if blueprint:
            uuid = r"[0-9a-f]{8}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{12}"
            text, path_ = re.sub(uuid, "<id>", text), re.sub(uuid, "<id>", path_)
        out.setdefault((path_, chunk.is_static), []).append(text)
    return {k: sorted(v) for k, v in out.items()}


def _map2_3gpp_run(tmp_path: Path):
    from scenarios import library
    from tether.run import RunOptions, run

    sc = library.load("paper/map2").with_changes("link", model="3gpp-uma-av")
    return run(sc, RunOptions(airframe="ideal", out_dir=tmp_path / "map2"))


def _no_coverage_run(tmp_path: Path, scenario):
    """The test scenario with every station too weak to cover anything at altitude: no
    coverage circles, one outage over the whole flight."""
    from scenarios.model import load_text
    from tether.run import RunOptions, run

    text = scenario.text.replace("ref_snr_db = 80.0", "ref_snr_db = 10.0")
    text = text.replace("max_disconnect_s = 12.0", "max_disconnect_s = 1000.0")
    assert text != scenario.text
    return run(load_text(text, "test:no-coverage"), RunOptions(airframe="ideal", out_dir=tmp_path))


def test_recording_matches_the_archetype_api(run_dir, scenario, tmp_path: Path) -> None:
    """The record batches write exactly the chunks rerun's archetype API writes: the same
    entities, component descriptors, Arrow types and values (static and timed, events, a
    3GPP run with handovers, a run without coverage and a recording without a plan)."""
    from telemetry.geo import with_geodetic
    from telemetry.rerun_log import write_recording
    from tests.telemetry.rerun_reference import write_reference

    runs = (run_dir[0], _map2_3gpp_run(tmp_path), _no_coverage_run(tmp_path / "nc", scenario))
    for result, keep_plan in [(r, True) for r in runs] + [(runs[0], False)]:
        waypoints = np.asarray(result.plan.waypoints_m, dtype=np.float64).reshape(-1, 2)
        args = (
            result.scenario,
            waypoints if keep_plan else waypoints[:0],
            with_geodetic(result.scenario.area, result.track.block(0)),
            result.trace,
        )
        kw = {"max_disconnect_s": result.plan.max_disconnect_s, "summary": result.summary}
        fast, ref = tmp_path / "fast.rrd", tmp_path / "ref.rrd"
        write_recording(fast, *args, recording_id="x", **kw)
        write_reference(ref, *args, **kw)
        a, b = _chunks(fast), _chunks(ref)
        assert a.keys() == b.keys()
        assert ("/events/link", False) in a
        assert (("/world/plan", True) in a) == keep_plan
        assert (("/world/coverage", True) in a) == (result is not runs[2])
        for key in b:
            assert a[key] == b[key], key


def test_stored_blueprint_is_the_one_rerun_saves(run_dir, tmp_path: Path) -> None:
    import rerun as rr

    from telemetry.rerun_log import APPLICATION_ID, blueprint

    _, out = run_dir
    ref = tmp_path / "ref.rrd"
    rec = rr.RecordingStream(APPLICATION_ID, recording_id="ref", send_properties=False)
    rec.save(ref, default_blueprint=blueprint())
    rec.disconnect()
    ours, theirs = _chunks(out / "run.rrd", blueprint=True), _chunks(ref, blueprint=True)
    assert sum(map(len, ours.values())) > 10  # views and containers
    assert ours == theirs
