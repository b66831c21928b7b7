"""What a careless user met, second round: a wind the airframe cannot fly into called valid,
a sweep that fails at its end what it could refuse at its start, a scheduler out of reach
leaving a manifest that blocks the retry, a plan from a log on a scenario without an origin,
mixed units in one file."""

from __future__ import annotations

from pathlib import Path

import pytest

import scenarios
from tests.tether.test_user_audit import _gpx
from tether.cli import main


def _one_error(capsys: pytest.CaptureFixture, command: str) -> str:
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"tether {command}: error: "), err
    return err


def _map2(tmp_path: Path, extra: str, name: str = "s.toml") -> Path:
    """paper/map2 (a c172x at V = 50 m/s) with ``extra`` TOML appended."""
    path = tmp_path / name
    path.write_text(
        (Path(scenarios.__file__).parent / "paper" / "map2.toml").read_text() + "\n" + extra
    )
    return path


@pytest.mark.parametrize(
    ("flight", "refused"),
    [
        ("wind_mps = [0.0, 60.0]", True),
        ("wind_mps = [30.0, 40.0]", True),  # 50 m/s: at V
        ("wind_mps = [30.0, 30.0]\nwind_error_mps = 8.0", True),  # 42.4 + 8 > 50
        ("wind_mps = [0.0, 49.0]", False),
        ("wind_mps = [30.0, 30.0]\nwind_error_mps = 7.0", False),
    ],
)
def test_scenario_check_refuses_a_wind_plan_refuses(
    flight: str, refused: bool, tmp_path: Path, capsys
) -> None:
    """``[flight] wind_mps`` at or above a fixed-wing's ``V``: ``check`` said valid, ``plan``
    refused it. Both hold the one rule (``scenarios.wind``) and say it in the same words."""
    path = _map2(tmp_path, f"[flight]\n{flight}\n")
    if not refused:
        assert main(["scenario", "check", str(path)]) == 0
        return
    assert main(["scenario", "check", str(path)]) == 2
    err = _one_error(capsys, "scenario")
    assert f"{path}: flight.wind_mps" in err and "at or above the airspeed V = 50 m/s" in err
    assert ("flight.wind_error_mps" in err) == ("wind_error_mps" in flight)
    assert main(["plan", str(path)]) == 2
    planned = _one_error(capsys, "plan")
    assert planned.split(": a wind of ")[1] == err.split(": a wind of ")[1]


def test_the_ideal_flyer_holds_its_speed_in_any_wind(tmp_path: Path) -> None:
    path = _map2(tmp_path, "[flight]\nwind_mps = [0.0, 60.0]\n")
    text = path.read_text().replace("[uav]\n", '[uav]\nairframe = "ideal"\n', 1)
    path.write_text(text)
    assert main(["scenario", "check", str(path)]) == 0


@pytest.fixture()
def quick_scheduler(monkeypatch: pytest.MonkeyPatch) -> None:
    """``tether sweep`` giving up on a scheduler after 1 s (not 10)."""
    import functools

    from tether.commands import sweep as command

    monkeypatch.setattr(
        command, "run_sweep", functools.partial(command.run_sweep, connect_timeout_s=1.0)
    )


def test_a_sweep_that_ran_nothing_leaves_nothing_in_the_way(
    quick_scheduler: None, tmp_path: Path, capsys
) -> None:
    """An unreachable scheduler left ``sweep.json`` behind: the retry with other options
    was refused as "a sweep with other options"."""
    from tests.helpers import SCENARIO_TOML

    scenario = tmp_path / "s.toml"
    scenario.write_text(SCENARIO_TOML)
    base = ["sweep", str(scenario), "--plan-only", "--no-figures"]
    out = tmp_path / "new"
    assert main([*base, "--scheduler", "tcp://127.0.0.1:1", "--out", str(out)]) == 2
    assert "--scheduler" in _one_error(capsys, "sweep")
    assert not out.exists()  # it made the folder: it removes it
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("mine")
    assert main([*base, "--scheduler", "tcp://127.0.0.1:1", "--out", str(mine)]) == 2
    assert [p.name for p in mine.iterdir()] == ["notes.txt"]  # what was there stays
    for folder in (out, mine):
        assert main([*base, "--max-disconnect-s", "4", "--out", str(folder)]) == 0
    capsys.readouterr()
    # a sweep that has rows keeps them, and its manifest, when its resume cannot start
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    assert "sweep.json" in before and "rows.csv" in before
    resume = [*base, "--max-disconnect-s", "4,8", "--scheduler", "tcp://127.0.0.1:1"]
    assert main([*resume, "--out", str(out)]) == 2
    assert "holds a sweep with other options" in _one_error(capsys, "sweep")
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert main([*base, "--max-disconnect-s", "4", "--scheduler", "tcp://127.0.0.1:1",
                 "--out", str(out)]) == 2  # fmt: skip
    assert "--scheduler: cannot reach" in capsys.readouterr().err
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


def _c172x(tmp_path: Path) -> Path:
    """The small test scenario flown by a c172x (V = 50 m/s, its airspeed)."""
    from tests.helpers import SCENARIO_TOML

    path = tmp_path / "c172x.toml"
    path.write_text(SCENARIO_TOML.replace('airframe = "ideal"', 'airframe = "c172x"'))
    return path


@pytest.mark.parametrize(
    ("options", "named"),
    [
        (["--wind-mps", "-60,0", "--airframe", "c172x"], "--wind-mps with --airframe c172x"),
        (["--wind-mps", "-60,0"], "--wind-mps ("),
        (["--wind-mps", "-40,0", "--wind-error-mps", "10"], "with --wind-error-mps"),
        (["--wind-error-mps", "50"], "c172x.toml: flight.wind_mps ("),
    ],
)
def test_a_sweeps_wind_no_airframe_flies_into_is_refused_before_any_task(
    options: list[str], named: str, tmp_path: Path, capsys, monkeypatch: pytest.MonkeyPatch
) -> None:
    """``--wind-mps -60,0 --airframe c172x`` ran every task, each a row with the error, and
    failed at the end; ``--wind-error-mps`` was not used at all."""
    from tether.sweep import tasks

    def no_task(*args: object, **kw: object) -> None:
        raise AssertionError("a task ran")

    monkeypatch.setattr(tasks, "run_task", no_task)
    path = _c172x(tmp_path)
    out = tmp_path / "sweep"
    args = ["sweep", str(path), "--plan-only", "--no-figures", "--workers", "1", *options]
    assert main([*args, "--out", str(out)]) == 2
    err = _one_error(capsys, "sweep")
    assert named in err and "at or above the airspeed V = 50 m/s" in err
    assert "c172x.toml)" in err  # the scenario it is too strong for
    assert not out.exists()


def test_a_sweeps_wind_error_reaches_its_tasks(tmp_path: Path) -> None:
    """The error is one of the sweep's options (a resume with another is another sweep) and
    the scenario each task plans holds it; without it, the options are as before it."""
    import json

    from scenarios.model import load_text
    from tether.sweep.tasks import Conditions

    path = _c172x(tmp_path)
    out = tmp_path / "sweep"
    args = ["sweep", str(path), "--plan-only", "--no-figures", "--workers", "1"]
    assert main([*args, "--wind-error-mps", "2", "--out", str(out)]) == 0
    options = json.loads((out / "sweep.json").read_text())["options"]
    assert options["wind_error_mps"] == 2.0
    s = load_text(path.read_text(), str(path))
    assert Conditions(wind_error_mps=2.0).apply(s).flight.wind_error_mps == 2.0
    assert "wind_error_mps" not in Conditions().to_json()


@pytest.mark.parametrize("command", ["plan", "review"])
def test_a_log_against_a_scenario_without_an_origin_is_one_line(
    command: str, tmp_path: Path, capsys
) -> None:
    """``plan S --from-log LOG`` said the start lay at (4.5e6, 3.8e6) m, outside the area;
    ``review LOG --scenario S`` judged a track thousands of km away. Both need the origin."""
    from tests.helpers import SCENARIO_TOML

    log = _gpx(tmp_path / "walk.gpx")
    bare = tmp_path / "bare.toml"
    bare.write_text(SCENARIO_TOML)
    out = tmp_path / "out"
    args = {
        "plan": ["plan", str(bare), "--from-log", str(log)],
        "review": ["review", str(log), "--scenario", str(bare), "--out", str(out), "--no-rrd"],
    }[command]
    assert main(args) == 2
    err = _one_error(capsys, command)
    assert f"{bare}: area: no geographic origin" in err and "box_deg" in err and str(log) in err
    assert "mission.start_m" not in err and not out.exists()
    # with the origin given, the same area holds the log's fixes
    placed = tmp_path / "placed.toml"
    placed.write_text(
        SCENARIO_TOML.replace("height_m = 1500.0", "height_m = 1500.0\norigin_lat_deg = 47.395\n"
                              "origin_lon_deg = 8.49\norigin_alt_m = 500.0", 1)
    )  # fmt: skip
    args = [str(placed) if a == str(bare) else a for a in args]
    assert main(args) != 2, capsys.readouterr().err


def _geo_text(**over: str) -> str:
    """``tests.scenarios.test_geodetic``'s scenario in degrees, flown by the ideal flyer."""
    from tests.scenarios.test_geodetic import geo_text

    return geo_text(**over).replace("speed_mps = 10.0", 'speed_mps = 10.0\nairframe = "ideal"')


@pytest.mark.parametrize(
    ("table", "key"),
    [
        ("[[stations]]\nx_m = 500.0\ny_m = 500.0\nheight_m = 25.0\n", "stations[1].x_m"),
        ("[[stations]]\ny_m = 500.0\nheight_m = 25.0\n", "stations[1].y_m"),
    ],
)
def test_metres_beside_a_box_in_degrees_are_refused(
    table: str, key: str, tmp_path: Path, capsys
) -> None:
    """``box_deg`` with a station at ``x_m``: the metres were silently taken from the box's
    south-west corner."""
    path = tmp_path / "mixed.toml"
    path.write_text(_geo_text() + table)
    assert main(["scenario", "check", str(path)]) == 2
    err = _one_error(capsys, "scenario")
    assert f"{path}: {key}: metres beside area.box_deg" in err and "lat_deg/lon_deg" in err
    path.write_text(_geo_text())
    assert main(["scenario", "check", str(path)]) == 0


def test_a_start_in_metres_beside_a_box_is_refused(tmp_path: Path, capsys) -> None:
    path = tmp_path / "mixed.toml"
    mission = "start_m = [10.0, 10.0]\nfinish_deg = [47.319, 8.529]\nmax_disconnect_s = 5.0"
    path.write_text(_geo_text(mission=mission))
    assert main(["scenario", "check", str(path)]) == 2
    err = _one_error(capsys, "scenario")
    assert "mission.start_m: metres beside area.box_deg" in err and "start_deg" in err
    # metres beside an origin given in degrees stay allowed (the metric form)
    metric = _geo_text(area="width_m = 2500.0\nheight_m = 2500.0\norigin_lat_deg = 47.30\n"
                      "origin_lon_deg = 8.50", mission=mission)  # fmt: skip
    path.write_text(metric)
    assert main(["scenario", "check", str(path)]) == 0


CELL = "LTE,228,1,100,11,0,8.515,47.310,1500,12,1,1400000000,1500000000,0\n"


@pytest.mark.parametrize(
    ("cells", "extra", "words"),
    [
        ("", [], "no cell rows"),
        ("radio,mcc,net,area,cell,unit,lon,lat,range\n", [], "no cell rows"),
        (CELL, ["--box", "8.50,47.30,8.53,47.32"], "none of the 1 cells"),  # lon,lat swapped
        (CELL, ["--radio", "NR"], "with --radio NR"),
    ],
)
def test_from_cells_that_finds_no_cell_writes_nothing(
    cells: str, extra: list[str], words: str, tmp_path: Path, capsys
) -> None:
    """An empty export, a box given lon-first or a filter that matches nothing wrote a
    scenario of no station, exit 0."""
    path = tmp_path / "cells.csv"
    path.write_text(cells)
    out = tmp_path / "s.toml"
    box = ["--box", "47.30,8.50,47.32,8.53"]
    args = ["scenario", "from-cells", str(path), *box, *extra, "--out", str(out)]
    assert main(args) == 2
    assert words in _one_error(capsys, "scenario")
    assert not out.exists()


def test_a_sweep_of_a_folder_says_it_is_one(tmp_path: Path, capsys) -> None:
    assert main(["sweep", str(tmp_path), "--plan-only", "--out", str(tmp_path / "o")]) == 2
    assert "is a directory, not a scenario file" in _one_error(capsys, "sweep")


@pytest.mark.parametrize("under", [False, True])
def test_run_out_at_a_file_says_it_is_a_file(under: bool, tmp_path: Path, capsys) -> None:
    """``run S --out S`` said "cannot create S: File exists"."""
    from tests.helpers import SCENARIO_TOML

    scenario = tmp_path / "s.toml"
    scenario.write_text(SCENARIO_TOML)
    out = scenario / "run" if under else scenario
    assert main(["run", str(scenario), "--out", str(out)]) == 2
    err = _one_error(capsys, "run")
    assert f"--out: {out}" in err or f"--out: cannot create {out}" in err
    assert ("a part of its path is a file" if under else "is a file, not a folder") in err
    assert scenario.read_text() == SCENARIO_TOML


@pytest.mark.parametrize("command", ["review", "replay"])
def test_a_runs_folder_given_for_its_log_names_the_log(
    command: str, run_dir, tmp_path: Path, capsys
) -> None:
    """``tether review out/demo`` (the folder, not ``out/demo/run.mcap``)."""
    _, out = run_dir
    args = [command, str(out)] + (["--rrd", str(tmp_path / "x.rrd")] if command == "replay" else [])
    assert main(args) == 2
    err = _one_error(capsys, command)
    assert "is a directory, not an MCAP log" in err and f"(it holds {out / 'run.mcap'})" in err
    assert main([command, str(tmp_path)] + args[2:]) == 2  # an empty folder: no hint
    assert "(it holds" not in _one_error(capsys, command)
