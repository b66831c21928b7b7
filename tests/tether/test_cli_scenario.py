"""``tether scenario check`` and ``tether scenario list``: what they print and their exit codes."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from tests.helpers import MINIMAL_TOML as GOOD
from tests.helpers import tether, write_scenario


@pytest.mark.parametrize(
    ("content", "fragment"),
    [
        (None, "no such file"),
        (GOOD.replace("width_m = 1000", "width_m = -1"), "area.width_m: must be > 0"),
        ("name = ", "malformed TOML"),
    ],
)
def test_cli_bad_scenario_is_one_line_and_exit_2(
    tmp_path: Path, content: str | None, fragment: str
) -> None:
    path = write_scenario(tmp_path, content) if content is not None else tmp_path / "s.toml"
    r = tether("scenario", "check", str(path))
    assert r.returncode == 2
    assert r.stdout == ""
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and fragment in lines[0] and str(path) in lines[0]
    assert "Traceback" not in r.stderr


def test_cli_scenario_check_reports_radius_and_coverage(tmp_path: Path) -> None:
    text = (
        GOOD.replace("width_m = 1000", "width_m = 2000")
        .replace("height_m = 800", "height_m = 2000")
        .replace("x_m = 500\ny_m = 400", "x_m = 1000\ny_m = 1000")
        + "\n[[stations]]\nx_m = -300\ny_m = 4000\nheight_m = 800\n"
    )
    path = write_scenario(tmp_path, text)
    r = tether("scenario", "check", str(path))
    assert r.returncode == 0, r.stderr
    assert "radius  494.0 m" in r.stdout
    assert "outside the area; no coverage at the flight altitude" in r.stdout
    # one disk of r = 494 m wholly inside a 2000 x 2000 m area
    expected = math.pi * 494.0**2 / (2000 * 2000)
    assert f"{100 * expected:.1f}%" in r.stdout


def test_cli_scenario_list() -> None:
    r = tether("scenario", "list")
    assert r.returncode == 0
    assert "paper/map1" in r.stdout and "paper/map2" in r.stdout
