"""A flight log cut short (copied while written, a download stopped) reads up to its last
whole message and says where it ends: in the log's ``problem``, the review's warning line and
table, ``review.json`` and the review log's ``tether.flight_log`` metadata. The cut is found by
the file's own structure: ULog message sizes, DataFlash ``FMT`` lengths, a text log's last
line; pyulog and pymavlink stop at a cut without saying so."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader

from telemetry.flightlogs import read_flight_log
from tests.flightlogs.test_readers import REAL, rows
from tests.flightlogs.writers import write_dataflash, write_dataflash_text, write_ulog
from tether.cli import main

WRITERS = {"f.ulg": write_ulog, "f.bin": write_dataflash, "f.log": write_dataflash_text}


@pytest.mark.parametrize("name", list(WRITERS))
@pytest.mark.parametrize("cut", [1, 5, 11])
def test_a_log_cut_inside_a_message_says_so(name: str, cut: int, tmp_path: Path) -> None:
    whole = tmp_path / name
    WRITERS[name](whole, rows(40, garbage_every=1000))
    full = read_flight_log(whole)
    assert full.problem == ""
    data = whole.read_bytes()
    short = tmp_path / f"cut-{name}"
    short.write_bytes(data[: len(data) - cut])  # inside the last message (a fix)
    log = read_flight_log(short)
    assert log.problem.startswith("the file ends early"), log.problem
    assert log.n == full.n - 1  # what could be read is kept
    np.testing.assert_array_equal(log.lat_deg, full.lat_deg[: log.n])


@pytest.mark.parametrize("name", ["f.ulg", "f.bin"])
def test_a_log_cut_between_messages_reads_as_whole(name: str, tmp_path: Path) -> None:
    """Nothing in either format marks its end: a cut on a message boundary is not seen."""
    whole = tmp_path / name
    WRITERS[name](whole, rows(40, garbage_every=1000))
    data = whole.read_bytes()
    size = {"f.ulg": 3 + 2 + 8 + 12 + 1, "f.bin": 3 + 8 + 1 + 12}[name]  # one fix message
    short = tmp_path / f"cut-{name}"
    short.write_bytes(data[: len(data) - size])
    log = read_flight_log(short)
    assert log.problem == "" and log.n == read_flight_log(whole).n - 1


@pytest.mark.parametrize(("name", "keep"), [("ulog/mission1.ulg", 0.5),
                                            ("dataflash/spark404_log.bin", 0.5),
                                            ("dataflash/mechanical_fail.log", 0.5)])  # fmt: skip
def test_a_cut_real_log_is_reviewed_with_a_warning(
    name: str, keep: float, tmp_path: Path, capsys
) -> None:
    real = REAL / name
    if not real.exists():
        pytest.skip(f"{real} is not here (the real flight logs are not in the repository)")
    log = tmp_path / real.name
    shutil.copyfile(real, log)
    assert read_flight_log(log).problem == ""
    data = log.read_bytes()
    log.write_bytes(data[: int(len(data) * keep) + 1])
    scenario = tmp_path / "around.toml"
    assert main(["scenario", "around", str(log), "--out", str(scenario)]) == 0
    assert "warning: " in capsys.readouterr().err
    out = tmp_path / "r"
    main(["review", str(log), "--scenario", str(scenario), "--out", str(out), "--no-rrd"])
    captured = capsys.readouterr()
    warning = [ln for ln in captured.err.splitlines() if ln.startswith("tether review: warning:")]
    assert len(warning) == 1 and "the file ends early" in warning[0] and str(log) in warning[0]
    assert "the file ends early" in captured.out  # the table's "file" row
    problem = json.loads((out / "review.json").read_text())["log"]["problem"]
    assert problem.startswith("the file ends early")
    with open(out / "run.mcap", "rb") as f:
        meta = {m.name: m.metadata for m in make_reader(f).iter_metadata()}
    assert meta["tether.flight_log"]["problem"] == problem
    assert meta["tether.flight_log"]["file"] == log.name  # the name, never the path


def test_a_whole_log_is_reviewed_without_a_warning(tmp_path: Path, capsys) -> None:
    log = tmp_path / "f.ulg"
    write_ulog(log, rows(40, garbage_every=1000))
    scenario = tmp_path / "around.toml"
    assert main(["scenario", "around", str(log), "--out", str(scenario)]) == 0
    out = tmp_path / "r"
    main(["review", str(log), "--scenario", str(scenario), "--out", str(out), "--no-rrd"])
    assert "warning" not in capsys.readouterr().err
    with open(out / "run.mcap", "rb") as f:
        meta = {m.name: m.metadata for m in make_reader(f).iter_metadata()}
    assert meta["tether.flight_log"] == {
        "file": "f.ulg", "format": "ulog", "source": "vehicle_gps_position", "problem": ""
    }  # fmt: skip
