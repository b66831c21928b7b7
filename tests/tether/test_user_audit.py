"""What a careless user met: outputs under a path that cannot be a folder, a real flight's
review log read back as Foxglove reads it (every JSON message against its channel's own
schema), stations that share a name."""

from __future__ import annotations

import json
from pathlib import Path

import jsonschema
import pytest
from mcap.reader import make_reader

from tests.helpers import SCENARIO_TOML
from tether.cli import main

REAL_LOGS = Path(__file__).resolve().parents[3] / "shared" / "real_logs"


def _one_error(capsys: pytest.CaptureFixture, command: str) -> str:
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"tether {command}: error: "), err
    return err


def _gpx(path: Path) -> Path:
    """A 20-point GPX track, 1 s apart, 5 m a step east, with times."""
    points = "".join(
        f'<trkpt lat="47.4" lon="{8.5 + i * 5 / 75_000:.7f}"><ele>500</ele>'
        f"<time>2024-05-01T12:00:{i:02d}Z</time></trkpt>"
        for i in range(20)
    )
    path.write_text(
        '<?xml version="1.0"?><gpx version="1.1" creator="test" '
        'xmlns="http://www.topografix.com/GPX/1/1">'
        f"<trk><trkseg>{points}</trkseg></trk></gpx>"
    )
    return path


@pytest.fixture(scope="module")
def gpx_review(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """A GPX track and the scenario ``tether scenario around`` writes for it."""
    root = tmp_path_factory.mktemp("gpx")
    log = _gpx(root / "walk.gpx")
    scenario = root / "around.toml"
    assert main(["scenario", "around", str(log), "--out", str(scenario)]) == 0
    return log, scenario


def test_review_of_a_flight_log_into_an_impossible_folder_is_one_line(
    gpx_review: tuple[Path, Path], tmp_path: Path, capsys
) -> None:
    log, scenario = gpx_review
    blocker = tmp_path / "file"
    blocker.write_text("x")
    code = main(["review", str(log), "--scenario", str(scenario), "--out", str(blocker / "r")])
    assert code == 2
    err = _one_error(capsys, "review")
    assert "--out" in err and str(blocker / "r") in err


def test_calibrate_refuses_an_unwritable_out_before_flying(
    tmp_path: Path, capsys, monkeypatch: pytest.MonkeyPatch
) -> None:
    from tether.commands import calibrate as command

    def fly(*args: object, **kw: object) -> None:
        raise AssertionError("flew before checking --out")

    monkeypatch.setattr(command, "calibrate", fly)
    blocker = tmp_path / "file"
    blocker.write_text("x")
    for out in (blocker / "table.json", tmp_path / "missing" / "table.json", tmp_path):
        assert main(["calibrate", "--maps", "1", "--flights", "1", "--out", str(out)]) == 2
        err = _one_error(capsys, "calibrate")
        assert "--out" in err and str(out) in err


def test_calibrate_writes_its_table_whole(
    tmp_path: Path, capsys, monkeypatch: pytest.MonkeyPatch
) -> None:
    from tether.commands import calibrate as command

    table = {"c172x": {"calm": {"margin_m": 1.5}}}
    monkeypatch.setattr(command, "calibrate", lambda *a, **k: table)
    out = tmp_path / "table.json"
    assert main(["calibrate", "--maps", "1", "--flights", "1", "--out", str(out)]) == 0
    assert json.loads(out.read_text()) == table
    assert sorted(p.name for p in tmp_path.iterdir()) == ["table.json"]


def _schema_violations(mcap_path: Path) -> dict[str, str]:
    """Each JSON channel's first message that breaks the channel's own JSON schema."""
    bad: dict[str, str] = {}
    with open(mcap_path, "rb") as f:
        for schema, channel, message in make_reader(f).iter_messages():
            if channel.message_encoding != "json" or channel.topic in bad:
                continue
            assert schema is not None and schema.encoding == "jsonschema"
            try:
                jsonschema.validate(json.loads(message.data), json.loads(schema.data))
            except jsonschema.ValidationError as exc:
                bad[channel.topic] = exc.message
    return bad


def test_a_flight_logs_review_keeps_to_its_schemas(
    gpx_review: tuple[Path, Path], tmp_path: Path
) -> None:
    """A log without airspeed leaves the field out: the schema must not require it."""
    log, scenario = gpx_review
    out = tmp_path / "r"
    main(["review", str(log), "--scenario", str(scenario), "--out", str(out), "--no-rrd"])
    assert _schema_violations(out / "run.mcap") == {}


@pytest.mark.parametrize("name", ["ulog/mission1.ulg", "dataflash/spark404_log.bin"])
def test_a_real_flight_logs_review_keeps_to_its_schemas(name: str, tmp_path: Path) -> None:
    log = REAL_LOGS / name
    if not log.exists():
        pytest.skip(f"{log} is not here (the real flight logs are not in the repository)")
    scenario = tmp_path / "around.toml"
    assert main(["scenario", "around", str(log), "--out", str(scenario)]) == 0
    out = tmp_path / "r"
    main(["review", str(log), "--scenario", str(scenario), "--out", str(out), "--no-rrd"])
    assert _schema_violations(out / "run.mcap") == {}


def test_a_simulated_runs_log_keeps_to_its_schemas(tmp_path: Path) -> None:
    (tmp_path / "s.toml").write_text(SCENARIO_TOML)
    out = tmp_path / "run"
    assert main(["run", str(tmp_path / "s.toml"), "--out", str(out), "--no-rrd"]) == 0
    assert _schema_violations(out / "run.mcap") == {}


@pytest.mark.parametrize("command", ["review", "replay"])
def test_a_flight_log_of_another_tool_without_scenario_says_what_to_do(
    command: str, gpx_review: tuple[Path, Path], tmp_path: Path, capsys
) -> None:
    """``tether review flight.gpx`` (no ``--scenario``) names the format and the option that
    reads it, instead of "not an MCAP file"."""
    log, _ = gpx_review
    args = [command, str(log)] + (["--rrd", str(tmp_path / "x.rrd")] if command == "replay" else [])
    assert main(args) == 2
    err = _one_error(capsys, command)
    assert "GPX" in err and "--scenario" in err and "not an MCAP" not in err
    assert not (tmp_path / "x.rrd").exists()


def test_a_file_that_is_no_log_is_still_not_an_mcap_file(tmp_path: Path, capsys) -> None:
    bad = tmp_path / "notes.txt"
    bad.write_text("hello, not a log at all")
    assert main(["review", str(bad)]) == 2
    assert "not an MCAP file" in _one_error(capsys, "review")


def test_two_stations_of_one_name_are_refused(tmp_path: Path, capsys) -> None:
    """Logs, handover events and plots tell stations apart by name: two ``west`` made a
    handover ``west -> west`` and two SNR series of one label."""
    text = SCENARIO_TOML.replace('name = "middle"', 'name = "west"')
    path = tmp_path / "dup.toml"
    path.write_text(text)
    assert main(["scenario", "check", str(path)]) == 2
    err = _one_error(capsys, "scenario")
    assert "stations[1].name" in err and "'west'" in err and "stations[0]" in err
    path.write_text(SCENARIO_TOML)  # unnamed stations stay allowed, however many
    assert main(["scenario", "check", str(path)]) == 0


def test_from_cells_names_a_cell_seen_at_two_sites_apart(tmp_path: Path, capsys) -> None:
    """One cell at two positions (an export's stale row) makes two sites: their stations
    get distinct names, so the file written reads back."""
    cells = tmp_path / "cells.csv"
    cells.write_text(
        "LTE,228,1,100,11,0,8.515,47.310,1500,12,1,1400000000,1500000000,0\n"
        "LTE,228,1,100,11,0,8.520,47.305,1500,12,1,1400000000,1500000000,0\n"
    )
    out = tmp_path / "s.toml"
    args = ["scenario", "from-cells", str(cells), "--box", "47.30,8.50,47.32,8.53"]
    assert main([*args, "--out", str(out)]) == 0
    from scenarios.model import load_text

    names = [s.name for s in load_text(out.read_text(), str(out)).stations]
    assert len(names) == 2 and len(set(names)) == 2
    assert all(n.startswith("LTE-228-1-100-11") for n in names)


def test_scenario_check_names_unnamed_stations_as_the_logs_do(tmp_path: Path, capsys) -> None:
    """``scenario check`` called the third, unnamed station ``#2``; the run's log, events and
    plots call it ``GBS3``."""
    from telemetry.link import station_names
    from tests.helpers import small_scenario

    path = tmp_path / "s.toml"
    path.write_text(SCENARIO_TOML)
    capsys.readouterr()
    assert main(["scenario", "check", str(path), "--json"]) == 0
    names = [st["name"] for st in json.loads(capsys.readouterr().out)["stations"]]
    assert names == list(station_names(small_scenario())) == ["west", "middle", "GBS3"]


@pytest.mark.parametrize("name", ["mission.gpx", "mission.waypoints", "mission"])
def test_plan_out_of_an_unknown_suffix_is_refused_before_planning(
    name: str, tmp_path: Path, capsys, monkeypatch: pytest.MonkeyPatch
) -> None:
    """``--out mission.gpx`` wrote the plan's JSON into a file named .gpx."""
    from tether.commands import plan as command

    def no_plan(*args: object, **kw: object) -> None:
        raise AssertionError("planned before checking --out")

    monkeypatch.setattr(command, "plan_from_args", no_plan)
    out = tmp_path / name
    assert main(["plan", "paper/map2", "--out", str(out)]) == 2
    err = _one_error(capsys, "plan")
    assert "--out" in err and "--format" in err and ".plan" in err
    assert not out.exists()


@pytest.mark.parametrize("command", ["plan", "check", "radiomap"])
def test_a_missing_radio_map_file_names_the_scenario_key(
    command: str, tmp_path: Path, capsys
) -> None:
    """``[plan] radio_map = "nope.tif"``: ``scenario check`` called the file valid, ``plan``
    said only ``.../nope.tif: no such file``."""
    path = tmp_path / "s.toml"
    path.write_text(SCENARIO_TOML + '\n[plan]\nradio_map = "nope.tif"\n')
    args = ["scenario", "check", str(path)] if command == "check" else [command, str(path)]
    assert main(args) == 2
    err = _one_error(capsys, args[0])
    assert f"{path}: plan.radio_map: " in err and "nope.tif" in err and "no such file" in err


def test_the_sweeps_table_lists_limits_in_order(capsys) -> None:
    """Groups come in as their tasks finish (on Dask, grid-exact at 8 s before 4 s); the
    table lists each scenario's methods, each method's limits ascending."""
    from tether.commands.sweep import report
    from tether.sweep.runner import Group, Tally

    tally = Tally()
    for key in [("a", 4.0, "exact"), ("a", 8.0, "grid-exact"), ("a", 8.0, "exact"),
                ("a", 4.0, "grid-exact"), ("a", None, "exact")]:  # fmt: skip
        tally.groups[key] = Group(runs=1)
    report(tally, as_json=True)
    rows = json.loads(capsys.readouterr().out)
    got = [(r["method"], r["max_disconnect_s"]) for r in rows]
    assert got == [("exact", None), ("exact", 4.0), ("exact", 8.0),
                   ("grid-exact", 4.0), ("grid-exact", 8.0)]  # fmt: skip


def test_radiomap_of_no_coverage_says_so(tmp_path: Path, capsys) -> None:
    """With no station the one gap was "inf m from coverage at its deepest"; the JSON had no
    depth at all."""
    alone = tmp_path / "alone.toml"
    alone.write_text(SCENARIO_TOML.split("[[stations]]")[0])
    with_stations = tmp_path / "s.toml"
    with_stations.write_text(SCENARIO_TOML)
    capsys.readouterr()
    assert main(["radiomap", str(alone)]) == 0
    out = capsys.readouterr().out
    assert "inf m" not in out and "no coverage anywhere" in out
    assert main(["radiomap", str(alone), "--json"]) == 0
    assert [g["depth_m"] for g in json.loads(capsys.readouterr().out)["largest_gaps"]] == [None]
    assert main(["radiomap", str(with_stations), "--json"]) == 0
    gaps = json.loads(capsys.readouterr().out)["largest_gaps"]
    assert gaps and all(0 < g["depth_m"] < 3000 for g in gaps)
    assert main(["radiomap", str(with_stations)]) == 0
    assert f"{gaps[0]['depth_m']:.0f} m from coverage at its deepest" in capsys.readouterr().out


def _overwrite_cases(root: Path) -> dict[str, tuple[list[str], Path]]:
    """Commands whose output was asked to land on one of their inputs: the args and the
    input that must survive."""
    scenario = root / "s.toml"
    scenario.write_text(SCENARIO_TOML)
    log = _gpx(root / "walk.gpx")
    around = root / "around.toml"
    assert main(["scenario", "around", str(log), "--out", str(around)]) == 0
    cells = root / "cells.csv"
    cells.write_text("LTE,228,1,100,11,0,8.515,47.310,1500,12,1,1400000000,1500000000,0\n")
    run = root / "run"
    assert main(["run", str(scenario), "--out", str(run), "--no-rrd"]) == 0
    box = ["--box", "47.30,8.50,47.32,8.53"]
    npy = root / "m.npy"
    assert main(["radiomap", str(scenario), "--out", str(npy)]) == 0
    mapped = root / "mapped.toml"
    mapped.write_text(SCENARIO_TOML + '\n[plan]\nradio_map = "m.npy"\n')
    return {
        "plan-scenario": (["plan", str(scenario), "--format", "json", "--out", str(scenario)],
                          scenario),
        "around-log": (["scenario", "around", str(log), "--out", str(log)], log),
        "from-cells": (["scenario", "from-cells", str(cells), *box, "--out", str(cells)], cells),
        "review-into-the-logs-folder": (
            ["review", str(run / "run.mcap"), "--scenario", str(scenario), "--out", str(run)],
            run / "run.mcap",
        ),
        "radiomap-its-file": (["radiomap", str(mapped), "--out", str(npy)], npy),
        "plan-from-log": (
            ["plan", str(around), "--from-log", str(log), "--format", "json", "--out", str(log)],
            log,
        ),
    }  # fmt: skip


CASES = [
    "plan-scenario",
    "around-log",
    "from-cells",
    "review-into-the-logs-folder",
    "plan-from-log",
    "radiomap-its-file",
]


@pytest.mark.parametrize("case", CASES)
def test_no_command_writes_over_its_input(case: str, tmp_path: Path, capsys) -> None:
    """``tether scenario around LOG --out LOG`` replaced a flight log with a scenario;
    ``plan S --format json --out S`` the scenario with its plan."""
    args, keep = _overwrite_cases(tmp_path)[case]
    before = keep.read_bytes()
    capsys.readouterr()
    assert main(args) == 2
    err = _one_error(capsys, args[0])
    assert "--out" in err and "input" in err
    assert keep.read_bytes() == before


@pytest.mark.parametrize("limits", ["1e9", "0:2e6:1e6"])
def test_a_sweeps_limit_out_of_bounds_is_refused_before_any_task(
    limits: str, tmp_path: Path, capsys
) -> None:
    """``--max-disconnect-s 1e9`` ran every task, each refused by the scenario's bound."""
    (tmp_path / "s.toml").write_text(SCENARIO_TOML)
    out = tmp_path / "sweep"
    args = ["sweep", str(tmp_path / "s.toml"), "--plan-only", "--max-disconnect-s", limits]
    assert main([*args, "--out", str(out)]) == 2
    err = _one_error(capsys, "sweep")
    assert "--max-disconnect-s" in err and "1e+06" in err
    assert not out.exists()


def test_a_log_of_stations_sharing_a_name_still_reads(tmp_path: Path, capsys) -> None:
    """The check is the command line's, not the reader's: a log written with such a scenario
    (by an earlier version) reviews and replays."""
    from scenarios.model import load_text

    text = SCENARIO_TOML.replace('name = "middle"', 'name = "west"')
    assert [s.name for s in load_text(text, "dup.toml").stations][:2] == ["west", "west"]
    path = tmp_path / "dup.toml"
    path.write_text(text)
    for args in (["run", str(path), "--out", str(tmp_path / "r")], ["plan", str(path)]):
        assert main(args) == 2
        assert "stations[1].name" in _one_error(capsys, args[0])
    out = tmp_path / "sweep"
    assert main(["sweep", str(path), "--plan-only", "--out", str(out)]) == 2
    assert "stations[1].name" in capsys.readouterr().err
