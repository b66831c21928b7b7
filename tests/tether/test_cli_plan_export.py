"""``tether plan --format/--out``: the formats through the command line, and their errors."""

from __future__ import annotations

import json
from pathlib import Path
from xml.etree import ElementTree as ET

import pytest

from tether.cli import main


def test_json_format_is_the_json_flag(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["plan", "paper/map2", "--json"]) == 0
    flag = json.loads(capsys.readouterr().out)
    assert main(["plan", "paper/map2", "--format", "json"]) == 0
    fmt = json.loads(capsys.readouterr().out)
    flag.pop("plan_time_s"), fmt.pop("plan_time_s")
    assert flag == fmt


def test_out_writes_the_file_and_prints_the_table(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    for name, check in (
        ("m.plan", lambda text: json.loads(text)["fileType"] == "Plan"),
        ("m.geojson", lambda text: json.loads(text)["type"] == "FeatureCollection"),
        ("m.kml", lambda text: ET.fromstring(text).tag.endswith("kml")),
        ("m.json", lambda text: json.loads(text)["method"] == "exact"),
    ):
        out = tmp_path / name
        assert main(["plan", "paper/map2", "--out", str(out)]) == 0  # format from the suffix
        assert check(out.read_text()), name
        assert "feasible" in capsys.readouterr().out  # the table, not the file
    out = tmp_path / "mission.txt"
    assert main(["plan", "paper/map2", "--format", "qgc", "--out", str(out)]) == 0
    assert json.loads(out.read_text())["mission"]["items"][0]["command"] == 22


def test_stdout_carries_the_format(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["plan", "paper/map2", "--format", "qgc"]) == 0
    assert json.loads(capsys.readouterr().out)["groundStation"] == "QGroundControl"


@pytest.mark.parametrize(
    "args,message",
    [
        (["--json", "--format", "kml"], "--json and --format kml: choose one"),
        (["--format", "qgc", "--max-disconnect-s", "0", "--method", "paper-dp"], "no path"),
        (["--format", "kml", "--out", "/nonexistent/dir/x.kml"], "--out: cannot write"),
    ],
)
def test_bad_requests_are_one_line_and_exit_2(
    args: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["plan", "paper/map2", *args]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err and len(err.strip().splitlines()) == 1
