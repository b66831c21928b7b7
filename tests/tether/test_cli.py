"""Bad input through the command line, in-process: one line naming the key or the option,
and the exit code. Each row is a careless input."""

from __future__ import annotations

import os
import warnings
from pathlib import Path

import pytest

from scenarios import library
from scenarios.errors import ScenarioError
from tether import exits
from tether.cli import main

MAP2 = library.load("paper/map2").text


def _edit(*pairs: tuple[str, str]) -> str:
    text = MAP2
    for old, new in pairs:
        assert old in text, old
        text = text.replace(old, new, 1)
    return text


def _add(table: str, line: str) -> str:
    return (
        MAP2 + f"\n[{table}]\n{line}\n"
        if f"[{table}]" not in MAP2
        else _edit((f"[{table}]\n", f"[{table}]\n{line}\n"))
    )


FIRST_X = "x_m = 2061.2"
BAD_FILES = [
    # id, scenario text, commands, the error's fragment
    ("station-1e155", _edit((FIRST_X, "x_m = 1e155"))),
    ("station-1e308", _edit((FIRST_X, "x_m = 1e308"))),
    ("height-1e308", _edit(("height_m = 12.5", "height_m = 1e308"))),
    ("altitude-1e308", _edit(("altitude_m = 90.0", "altitude_m = 1e308"))),
    ("ref-snr-1e308", _edit(("ref_snr_db = 80.0", "ref_snr_db = 1e308"))),
    ("min-snr--1e308", _edit(("min_snr_db = 26.02", "min_snr_db = -1e308"))),
    ("width-401-digits", _edit(("width_m = 4000.0", "width_m = " + "9" * 401))),
    ("area-1e308", _edit(("height_m = 3000.0", "height_m = 1e308"))),
    ("speed-1e308", _edit(("speed_mps = 50.0", "speed_mps = 1e308"))),
    (
        "tx-power-1e308",
        _edit(('model = "free-space"', 'model = "3gpp-uma-av"\ntx_power_dbm = 1e308')),
    ),
    (
        "tau-min-1e12",
        _edit(("max_disconnect_s = 12.0", "max_disconnect_s = 12.0\nmin_reconnect_s = 1e12")),
    ),
    ("gnss-rate-1e9", _add("gnss", "rate_hz = 1e9")),
    ("output-hz-1e6", _add("flight", "output_hz = 1e6")),
    ("name-nul", _edit(('name = "paper-map2"', 'name = "a\\u0000b"'))),
    ("start-is-finish", _edit(("finish_m = [3750.0, 2750.0]", "finish_m = [2300.0, 2300.0]"))),
]
FRAGMENTS = {
    "station-1e155": "stations[0].x_m: 1e+155 m lies more than 1000 km outside the area",
    "station-1e308": "stations[0].x_m: 1e+308 m lies more than 1000 km outside the area",
    "height-1e308": "stations[0].height_m: must be >= 0 and < 100000 m",
    "altitude-1e308": "uav.altitude_m: must be > 0 and < 100000 m",
    "ref-snr-1e308": "link.ref_snr_db: must be >= -400 and <= 400 dB",
    "min-snr--1e308": "link.min_snr_db: must be >= -400 and <= 400 dB",
    "width-401-digits": "area.width_m: must be a finite number, got an integer of 401 digits",
    "area-1e308": "area.height_m: must be > 0 and <= 1e+06 m",
    "speed-1e308": "uav.speed_mps: must be >= 0.1 and < 343 m/s (the speed of sound), got 1e+308",
    "tx-power-1e308": "link.tx_power_dbm: must be >= -100 and <= 100 dBm",
    "tau-min-1e12": "mission.min_reconnect_s: must be >= 0 and <= 86400 s",
    "gnss-rate-1e9": "gnss.rate_hz: must be > 0 and <= 100 Hz",
    "output-hz-1e6": "flight.output_hz: must be >= 1 and <= 200 Hz",
    "name-nul": "name: must not hold control characters, got '\\x00'",
    "start-is-finish": "mission.finish_m: (2300, 2300) is the start",
}
COMMANDS = [
    ["plan", "{f}"],
    ["run", "{f}", "--out", "{o}"],
    ["fly", "{f}"],
    ["scenario", "check", "{f}"],
]


def _one_error(capsys: pytest.CaptureFixture[str], command: str) -> str:
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"tether {command}: error: "), err
    return err


@pytest.mark.parametrize("cmd", COMMANDS, ids=lambda c: c[0])
@pytest.mark.parametrize(("case", "text"), BAD_FILES, ids=[c for c, _ in BAD_FILES])
def test_a_bad_scenario_is_one_line_for_every_command(
    case: str, text: str, cmd: list[str], tmp_path: Path, capsys
) -> None:
    f = tmp_path / "s.toml"
    f.write_text(text)
    argv = [a.format(f=f, o=tmp_path / "o") for a in cmd]
    assert main(argv) == exits.BAD_INPUT
    err = _one_error(capsys, cmd[0])
    assert f"{f}: {FRAGMENTS[case]}" in err, err
    assert "--" not in err.split(str(f))[0]  # a file's problem never blames an option
    assert not (tmp_path / "o").exists()  # refused before anything was written


BAD_OPTIONS = [
    (["plan", "paper/map2", "--min-reconnect-s", "1e6"], "--min-reconnect-s: must be >= 0"),
    (["plan", "paper/map2", "--max-disconnect-s", "-1"], "--max-disconnect-s: must be >= 0"),
    (["plan", "paper/map2", "--neighbor-range", "1000"], "--neighbor-range: must be >= 1 and"),
    (
        ["plan", "paper/map2", "--neighbor-range", "99999999999999999999"],
        "--neighbor-range: must be >= 1 and <= 100 cells, got 99999999999999999999",
    ),
    (
        ["plan", "paper/map2", "--method", "grid-exact", "--neighbor-range", "60"],
        "steps, over the limit of 1e+07",
    ),
    (
        ["plan", "paper/map2", "--method", "paper-dp", "--cell-m", "0.1"],
        "a grid of 40001 x 30001 nodes",
    ),
    (["plan", "paper/map2", "--samples-per-circle", "1000000"], "--samples-per-circle: must be"),
    (
        ["plan", "paper/map2", "--samples-per-circle", "4000", "--min-reconnect-s", "5"],
        "is 36000 graph nodes, over the limit of 10000 under tau_min",
    ),
    (["plan", "paper/map2", "--method", "flyable", "--turn-radius-m", "1e300"], "--turn-radius-m"),
    (["run", "paper/map2", "--wind-mps", "1e9,0", "--out", "{o}"], "--wind-mps: [0] must be"),
    (["run", "paper/map2", "--gnss-sigma-m", "1e300", "--out", "{o}"], "--gnss-sigma-m: must be"),
    (
        ["run", "paper/map2", "--min-reconnect-s", "86400", "--airframe", "ideal", "--out", "{o}"],
        "s at 20 Hz), over the limit of 1000000",
    ),
    (["replay", "{o}/run.mcap", "--rrd", "/nonexistent/dir/x.rrd"], "the folder /nonexistent/dir"),
]


@pytest.mark.parametrize(("argv", "fragment"), BAD_OPTIONS)
def test_a_bad_option_is_one_line_naming_it(argv, fragment, tmp_path: Path, capsys) -> None:
    argv = [a.format(o=tmp_path / "o") for a in argv]
    assert main(argv) == exits.BAD_INPUT
    err = _one_error(capsys, argv[0])
    assert fragment in err, err
    assert "bundled:paper/map2: mission." not in err  # the option is named, not the key
    assert not Path("/nonexistent").exists()


def test_an_unknown_airframe_names_the_scenario_key_not_an_option(tmp_path: Path, capsys) -> None:
    f = tmp_path / "s.toml"
    f.write_text(_edit(("speed_mps = 50.0", 'speed_mps = 50.0\nairframe = "zeppelin"')))
    for argv in (["plan", str(f)], ["fly", str(f)], ["run", str(f), "--method", "flyable"]):
        assert main([*argv, *(["--out", str(tmp_path / "o")] if argv[0] == "run" else [])]) == 2
        err = _one_error(capsys, argv[0])
        assert f"{f}: uav.airframe: unknown airframe 'zeppelin'" in err, err
        assert "--airframe" not in err
    assert main(["plan", "paper/map2", "--method", "flyable"]) == 0
    capsys.readouterr()
    assert main(["run", "paper/map2", "--method", "flyable", "--airframe", "zeppelin"]) == 2
    assert "--airframe: unknown airframe 'zeppelin'" in _one_error(capsys, "run")


def test_an_infeasible_plan_is_flown_by_neither_run_nor_fly(tmp_path: Path, capsys) -> None:
    """paper-dp at 3 s on Map 2 returns a path with a 162 m outage over its 150 m limit: run
    flew it (exit 4) and fly refused it (exit 3); both refuse it now."""
    out = tmp_path / "o"
    argv = ["paper/map2", "--method", "paper-dp", "--max-disconnect-s", "3"]
    assert main(["plan", *argv]) == exits.INFEASIBLE
    assert main(["fly", *argv]) == exits.INFEASIBLE
    assert main(["run", *argv, "--out", str(out)]) == exits.INFEASIBLE
    assert "nothing flown" in capsys.readouterr().out
    assert sorted(p.name for p in out.iterdir()) == ["plan.json", "summary.json"]


def test_a_plot_without_a_suffix_says_the_file_it_wrote(
    run_dir, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    _, folder = run_dir
    target = tmp_path / "plot"
    assert main(["review", str(folder / "run.mcap"), "--plot", str(target)]) == 0
    assert capsys.readouterr().out.splitlines()[-1] == f"wrote {target}.png"
    assert (tmp_path / "plot.png").is_file() and not target.exists()
    assert main(["review", str(folder / "run.mcap"), "--plot", str(tmp_path / "p.xyz")]) == 2
    assert "unknown image format '.xyz'" in _one_error(capsys, "review")


def test_a_failing_command_prints_its_error_line_alone(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """No RuntimeWarning prints before the one error line."""
    import tether.commands.plan as plan_cmd

    def noisy(args):
        warnings.warn("overflow encountered in square", RuntimeWarning, stacklevel=1)
        raise ScenarioError("s.toml", "uav.speed_mps", "must be finite")

    monkeypatch.setattr(plan_cmd, "plan_from_args", noisy)
    assert main(["plan", "paper/map2"]) == 2
    assert capsys.readouterr().err == "tether plan: error: s.toml: uav.speed_mps: must be finite\n"


def test_a_succeeding_command_prints_warnings_after_as_one_line_each(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import tether.commands.airframes as cmd

    real = cmd.run

    def noisy(args):
        warnings.warn("first\nsecond", UserWarning, stacklevel=1)
        return real(args)

    monkeypatch.setattr(cmd, "run", noisy)
    assert main(["airframes"]) == 0
    assert capsys.readouterr().err == "tether airframes: warning: first second\n"


def test_a_fifo_scenario_is_refused_at_once(tmp_path: Path, capsys) -> None:
    fifo = tmp_path / "s.toml"
    os.mkfifo(fifo)
    assert main(["plan", str(fifo)]) == 2  # reading it blocked forever
    assert f"{fifo}: is not a regular file (a FIFO)" in _one_error(capsys, "plan")


def test_a_bom_is_accepted(tmp_path: Path, capsys) -> None:
    f = tmp_path / "bom.toml"
    f.write_bytes(b"\xef\xbb\xbf" + MAP2.encode())
    assert main(["scenario", "check", str(f)]) == 0
    assert "valid scenario 'paper-map2'" in capsys.readouterr().out


def test_a_refused_run_names_the_scenarios_outage_definition(tmp_path: Path, capsys) -> None:
    """Nothing flown still says how the link would have been judged: the 3GPP example
    declares outages as a modem does, not by the threshold a missing flight defaults to."""
    argv = ["run", "examples/map2-uma-sectors", "--max-disconnect-s", "1"]
    assert main([*argv, "--out", str(tmp_path / "o")]) == exits.INFEASIBLE
    out = capsys.readouterr().out
    assert "nothing flown" in out
    row = next(line for line in out.splitlines() if "outages as" in line)
    assert row.split("outages as")[1].strip() == "modem (radio link failure)", row
