"""The MCAP log read back with the mcap library: schemas, counts, times, JSON, truncation."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from mcap.exceptions import McapError
from mcap.reader import NonSeekingReader, make_reader
from mcap.writer import Writer

from scenarios.errors import InputError
from telemetry.mcap_log import read_log
from telemetry.review import review_log
from telemetry.schemas import CHANNELS
from tether.cli import main

from .jsonschema_lite import errors

FOXGLOVE = {
    "/uav/fix": "foxglove.LocationFix",
    "/uav/pose": "foxglove.PoseInFrame",
    "/scene": "foxglove.SceneUpdate",
}
PER_SAMPLE = ("/uav/pose", "/link/snr", "/link/state")


def _fix_indices(result) -> list[int]:
    step = round(result.scenario.flight.output_hz / result.scenario.gnss.rate_hz)
    assert step == 4
    n = result.track.n
    return sorted(set(range(0, n, step)) | {n - 1})


def _read_all(path: Path):
    with path.open("rb") as f:
        reader = make_reader(f, validate_crcs=True)
        summary = reader.get_summary()
        msgs = list(reader.iter_messages(log_time_order=False))
        attachments = list(reader.iter_attachments())
        metadata = list(reader.iter_metadata())
    return summary, msgs, attachments, metadata


def test_channels_schemas_and_counts(run_dir) -> None:
    result, out = run_dir
    summary, msgs, attachments, metadata = _read_all(out / "run.mcap")
    assert summary is not None and summary.statistics is not None
    topics = {ch.topic: ch for ch in summary.channels.values()}
    assert set(topics) == set(CHANNELS)
    for topic, ch in topics.items():
        schema = summary.schemas[ch.schema_id]
        assert ch.message_encoding == "json"
        assert schema.encoding == "jsonschema"
        assert schema.name == FOXGLOVE.get(topic, CHANNELS[topic]["title"])
        if topic in FOXGLOVE:
            assert schema.name.startswith("foxglove.")
    counts = summary.statistics.channel_message_counts
    n = result.track.n
    for topic in PER_SAMPLE:
        assert counts[topics[topic].id] == n
    # /uav/fix at the GNSS rate: every 4th sample at 20 Hz and 5 Hz, and the last one
    assert counts[topics["/uav/fix"].id] == len(_fix_indices(result))
    assert counts[topics["/plan"].id] == 1
    assert counts[topics["/summary"].id] == 1
    assert counts[topics["/link/outage"].id] == len(result.trace.outages)
    # the flown path grows once per simulated second (+ the static scene)
    assert counts[topics["/scene"].id] >= int(result.track.duration_s)
    assert summary.statistics.message_count == len(msgs)
    # attachment and metadata: a self-contained log
    assert [a.name for a in attachments] == ["scenario.toml"]
    assert attachments[0].data.decode() == result.scenario.text
    records = {m.name: m.metadata for m in metadata}
    assert records["tether.run"]["airframe"] == "ideal"
    assert records["tether.run"]["link_model"] == "free-space"
    # how the flight ended is known last, and written last
    assert records["tether.flight"] == {"flight_status": "completed", "flight_reason": ""}
    assert [m.name for m in metadata] == ["tether.run", "tether.flight"]


def test_times_are_sim_time_ns_and_monotonic(run_dir) -> None:
    result, out = run_dir
    _, msgs, _, _ = _read_all(out / "run.mcap")
    times = [m.log_time for _, _, m in msgs]
    assert times == sorted(times)
    assert times[0] == 0
    assert times[-1] == round(result.track.t_s[-1] * 1e9)
    for _, ch, m in msgs:
        data = json.loads(m.data)
        if "timestamp" in data and ch.topic != "/link/outage":
            assert data["timestamp"]["sec"] * 10**9 + data["timestamp"]["nsec"] == m.log_time
    fix_times = [m.log_time for _, ch, m in msgs if ch.topic == "/uav/fix"]
    assert fix_times == [round(result.track.t_s[i] * 1e9) for i in _fix_indices(result)]
    pose_times = [m.log_time for _, ch, m in msgs if ch.topic == "/uav/pose"]
    assert pose_times == [round(t * 1e9) for t in result.track.t_s]


def test_chunks_close_every_simulated_second(run_dir) -> None:
    result, out = run_dir
    with (out / "run.mcap").open("rb") as f:
        s = make_reader(f).get_summary()
    assert s is not None and s.statistics is not None
    assert s.statistics.chunk_count >= int(result.track.duration_s)
    for ci in s.chunk_indexes:
        assert ci.compression == "zstd"
        assert ci.message_end_time - ci.message_start_time < 1_000_000_000


def test_every_message_is_valid_against_its_schema(run_dir) -> None:
    _, out = run_dir
    summary, msgs, _, _ = _read_all(out / "run.mcap")
    schemas = {sid: json.loads(s.data) for sid, s in summary.schemas.items()}
    for _, ch, m in msgs:
        problems = errors(json.loads(m.data), schemas[ch.schema_id])
        assert not problems, (ch.topic, problems[:3])


def test_plan_and_summary_messages_match_the_files(run_dir) -> None:
    _, out = run_dir
    log = read_log(out / "run.mcap")
    assert log.messages["/plan"][0][1] == json.loads((out / "plan.json").read_text())
    assert log.messages["/summary"][0][1] == json.loads((out / "summary.json").read_text())


def test_stream_reader_of_mcap_library_reads_a_cut_log(run_dir, tmp_path: Path) -> None:
    _, out = run_dir
    data = (out / "run.mcap").read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) // 2])
    with cut.open("rb") as f, pytest.raises(McapError):  # the seeking reader cannot
        make_reader(f).get_summary()
    recovered = 0
    with cut.open("rb") as f:
        try:
            for _ in NonSeekingReader(f).iter_messages(log_time_order=False):
                recovered += 1
        except Exception:  # noqa: BLE001 - EndOfFile at the cut
            pass
    assert recovered > 0


def test_half_a_log_still_reviews(run_dir, tmp_path: Path) -> None:
    result, out = run_dir
    data = (out / "run.mcap").read_bytes()
    cut = tmp_path / "half.mcap"
    cut.write_bytes(data[: len(data) // 2])
    full = review_log(out / "run.mcap")
    half = review_log(cut)
    assert half.truncated and not full.truncated
    assert 0 < half.messages_recovered < full.messages_recovered
    assert half.logged_summary is None
    assert half.scenario is not None and half.plan is not None
    # what was recovered is a prefix of the flight, measured the same way
    t_end = half.trace.t_s[-1]
    assert 0 < t_end < result.track.t_s[-1]
    done = [o for o in full.trace.outages if o.end_s < t_end]
    assert [round(o.duration_s, 6) for o in half.trace.outages[: len(done)]] == [
        round(o.duration_s, 6) for o in done
    ]


def test_review_agrees_with_summary_json(run_dir) -> None:
    _, out = run_dir
    saved = json.loads((out / "summary.json").read_text())
    r = review_log(out / "run.mcap")
    assert r.logged_summary is not None and r.logged_summary.to_json() == saved
    assert not r.disagreements
    re = r.summary.to_json()
    assert re["verdict"] == saved["verdict"]
    assert len(re["outages"]) == len(saved["outages"])
    for a, b in zip(re["outages"], saved["outages"], strict=True):
        assert a["start_s"] == pytest.approx(b["start_s"], abs=1e-3)
        assert a["duration_s"] == pytest.approx(b["duration_s"], abs=1e-3)
        assert a["length_m"] == pytest.approx(b["length_m"], abs=0.05)
    assert re["flown_length_m"] == pytest.approx(saved["flown_length_m"], abs=1e-6)
    assert re["handovers"] == saved["handovers"]


@pytest.mark.parametrize(
    ("content", "expect"),
    [
        (None, "no such file"),
        (b"", "not an MCAP file"),
        (b"hello, not a log at all", "not an MCAP file"),
        (b"\x89MCAP0\r\n", "cut before its first record"),
        ("empty-mcap", "not a Tether run log"),
    ],
)
def test_bad_or_missing_log_is_one_line_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], content: bytes | str | None, expect: str
) -> None:
    path = tmp_path / "bad.mcap"
    if content == "empty-mcap":  # a valid MCAP file with no Tether channels
        with path.open("wb") as f:
            w = Writer(f)
            w.start()
            w.finish()
    elif isinstance(content, bytes):
        path.write_bytes(content)
    for cmd in ("review", "replay"):
        assert main([cmd, str(path)]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and str(path) in err and expect in err, err


def test_fast_and_dict_encodings_agree(run_dir) -> None:
    from telemetry.geo import quaternion_enu, with_geodetic
    from telemetry.messages import _dict_sample, _sample_texts

    result, _ = run_dir
    arrays = with_geodetic(result.scenario.area, result.track.block(0))
    quat = quaternion_enu(arrays.attitude_rad)
    n = result.track.n
    t_ns = [1234 + 50_000_000 * i for i in range(n)]
    rows = [0, n // 2, n - 1]
    trace = result.trace
    names, smin = trace.station_names, trace.min_snr_db
    texts = _sample_texts(arrays, trace, names, smin, quat, t_ns, fix_rows=rows[::2])
    assert all(texts.finite) and sorted(texts.fix) == [0, n - 1]
    for i in rows:
        fast = [texts.fix[i]] if i in texts.fix else []
        fast += [texts.pose[i], texts.snr[i], texts.state[i]]
        slow = list(_dict_sample(t_ns[i], i, arrays, trace, names, smin, quat, fix=i in texts.fix))
        assert [topic for _, topic, _ in slow][-3:] == ["/uav/pose", "/link/snr", "/link/state"]
        assert len(fast) == len(slow)
        for a, (_, _, b) in zip(fast, slow, strict=True):
            assert isinstance(a, bytes)
            assert json.loads(a) == b


def test_a_log_without_stations_is_valid(scenario, tmp_path: Path) -> None:
    import dataclasses

    from tether.run import RunOptions, run

    bare = dataclasses.replace(scenario, stations=())
    result = run(
        bare.with_mission(max_disconnect_s=1000.0),
        RunOptions(airframe="ideal", out_dir=tmp_path, write_rrd=False),
    )
    assert result.summary.outages and result.summary.verdict == "pass"
    summary, msgs, _, _ = _read_all(tmp_path / "run.mcap")
    schemas = {sid: json.loads(s.data) for sid, s in summary.schemas.items()}
    for _, ch, m in msgs:
        data = json.loads(m.data)
        assert not errors(data, schemas[ch.schema_id]), ch.topic
        if ch.topic == "/link/snr":
            assert data["snr_db"] == [] and data["best_snr_db"] is None


def test_a_log_cut_anywhere_still_reads(run_dir, tmp_path: Path) -> None:
    """Cuts inside the header, a record header, a chunk, the summary: never a crash."""
    _, out = run_dir
    data = (out / "run.mcap").read_bytes()
    cut = tmp_path / "cut.mcap"
    last = 0
    for frac in np.linspace(0.02, 0.999, 23):
        cut.write_bytes(data[: int(len(data) * frac)])
        log = read_log(cut)
        assert log.truncated
        assert log.message_count >= last  # a longer prefix never recovers fewer messages
        last = log.message_count
    for k in (9, 20):  # not even a header record: one clear error
        cut.write_bytes(data[:k])
        with pytest.raises(InputError, match="cut before its first record"):
            read_log(cut)
    # a whole header record (magic, opcode, u64 length, body), no messages yet
    header_end = 8 + 9 + int.from_bytes(data[9:17], "little")
    for k in (header_end, header_end + 40):
        cut.write_bytes(data[:k])
        assert read_log(cut).message_count == 0


def test_flown_scene_text_matches_its_dict_form() -> None:
    from telemetry.messages import GREEN, RED, _entity, _line, flown_scene

    rng = np.random.default_rng(3)
    pos = rng.uniform(-500.0, 500.0, (12, 3))
    conn = np.array([1, 1, 1, 0, 0, 1, 1, 1, 1, 0, 1, 1], dtype=bool)
    pos[6] = np.nan  # a sample without a position is left out
    got = json.loads(flown_scene(2_000_000_123, 7, pos, conn))
    keep = np.all(np.isfinite(pos), axis=1)
    p, c = pos[keep], conn[keep]
    runs = [(0, 3), (3, 5), (5, 8), (8, 9), (9, 11)]  # [a, b): equal link state
    assert all(len(set(c[a:b])) == 1 for a, b in runs)
    lines = [_line(p[a : min(b + 1, len(p))], GREEN if c[a] else RED) for a, b in runs]
    want = {"deletions": [], "entities": [_entity(2_000_000_123, "flown/00007", lines=lines)]}
    assert got["entities"][0]["timestamp"] == {"sec": 2, "nsec": 123}
    got_pts = [
        [[q["x"], q["y"], q["z"]] for q in ln.pop("points")] for ln in got["entities"][0]["lines"]
    ]
    want_pts = [
        [[q["x"], q["y"], q["z"]] for q in ln.pop("points")] for ln in want["entities"][0]["lines"]
    ]
    assert got == want
    assert [len(x) for x in got_pts] == [len(x) for x in want_pts] == [4, 3, 4, 2, 2]
    for a, b in zip(got_pts, want_pts, strict=True):
        assert np.allclose(a, b, atol=0.006)


@settings(max_examples=200, deadline=None)
@given(
    n=st.integers(1, 30),
    seed=st.integers(0, 2**32 - 1),
    nan_rate=st.sampled_from([0.0, 0.2, 1.0]),
    data=st.data(),
)
def test_flown_path_pieces_are_the_pieces_of_the_slices(
    n: int, seed: int, nan_rate: float, data: st.DataObject
) -> None:
    """A piece cut from the whole path's texts (what the log writes each second), the path
    fed in two blocks, is the piece made from that slice of samples alone."""
    from telemetry.messages import _FlownPath, flown_scene

    rng = np.random.default_rng(seed)
    pos = rng.uniform(-500.0, 500.0, (n, 3))
    pos[rng.random(n) < nan_rate] = np.nan
    conn = rng.random(n) < 0.5
    start = data.draw(st.integers(0, n - 1))
    stop = data.draw(st.integers(start + 1, n))
    cut = data.draw(st.integers(0, n))
    path = _FlownPath()
    path.extend(pos[:cut], conn[:cut])
    path.extend(pos[cut:], conn[cut:])
    got = path.piece(5_000_000_001, 3, start, stop)
    assert got == flown_scene(5_000_000_001, 3, pos[start:stop], conn[start:stop])
    json.loads(got)


def test_writing_logs_leaves_no_channels_behind(tmp_path: Path) -> None:
    """The SDK keeps every channel in a module-level dict; a sweep writes thousands of logs."""
    import foxglove.channel

    from telemetry.mcap_log import write_log

    registry = foxglove.channel._channels_by_id
    before = len(registry)
    for k in range(3):
        n = write_log(
            tmp_path / f"{k}.mcap",
            [(0, "/uav/pose", b"{}"), (5, "/link/state", {"connected": True})],
            scenario_text="",
            metadata={},
            station_names=("a",),
        )
        assert n == 2
    assert len(registry) == before
