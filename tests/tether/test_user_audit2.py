"""What a careless user met, second round: a wind the airframe cannot fly into called valid,
a sweep that fails at its end what it could refuse at its start, a scheduler out of reach
leaving a manifest that blocks the retry, a plan from a log on a scenario without an origin,
mixed units in one file."""

from __future__ import annotations

from pathlib import Path

import pytest

import scenarios
from tether.cli import main


def _one_error(capsys: pytest.CaptureFixture, command: str) -> str:
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"tether {command}: error: "), err
    return err


def _map2(tmp_path: Path, extra: str, name: str = "s.toml") -> Path:
    """paper/map2 (a c172x at V = 50 m/s) with ``extra`` TOML appended."""
    path = tmp_path / name
    path.write_text((Path(scenarios.__file__).parent / "paper" / "map2.toml").read_text() + "\n" + extra)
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
