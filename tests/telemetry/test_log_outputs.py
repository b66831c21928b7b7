"""The log's companions and failures: the layout beside it, the mission clock, a full disk."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from scenarios.errors import ScenarioError
from scenarios.model import load_text
from telemetry.mcap_log import read_log
from tether.cli import main

GOLDEN = Path(__file__).parent.parent / "fixtures" / "golden" / "scenario.toml"


def _panels(node: dict) -> list[dict]:
    if node.get("type") == "panel":
        return [node]
    return [p for item in node.get("items", []) for p in _panels(item["content"])]


def test_the_layout_names_channels_the_log_has(run_dir) -> None:
    result, out = run_dir
    layout = json.loads((out / "run.layout.json").read_text())
    assert layout["version"] == 1
    panels = {p["panelType"]: p for p in _panels(layout["content"])}
    assert set(panels) == {"Map", "ThreeDee", "Plot", "StateTransitions", "Log"}
    assert panels["ThreeDee"]["config"]["followTf"] == "uav"
    log = read_log(out / "run.mcap")
    text = json.dumps(layout)
    plotted = {
        s["value"].split(".")[0]
        for p in _panels(layout["content"])
        if p["panelType"] in ("Plot", "StateTransitions")
        for s in p["config"]["paths"]
    }
    assert plotted <= set(log.messages)
    for i, _ in enumerate(result.trace.station_names):
        assert f"/link/snr.snr_db[{i}]" in text
    assert "/link/snr.min_snr_db" in text and "/link/state.max_disconnect_s" in text
    assert "/events" in text and "/uav/fix" in text


@pytest.mark.parametrize(
    ("value", "ok"),
    [
        ('"2030-02-03T04:05:06Z"', True),
        ('"2030-02-03T04:05:06.25+00:00"', True),
        ('"2030-02-03T04:05:06+02:00"', False),  # not UTC
        ('"2030-02-30T04:05:06Z"', False),
        ('"yesterday"', False),
        ("2030-02-03T04:05:06Z", False),  # a TOML datetime, not the string the field is
        ("5", False),
    ],
)
def test_the_mission_start_time_is_checked(value: str, ok: bool) -> None:
    text = GOLDEN.read_text().replace(
        "max_disconnect_s = 12.0", f"max_disconnect_s = 12.0\nstart_time = {value}"
    )
    if ok:
        assert load_text(text, "t.toml").mission.start_time == value.strip('"')
    else:
        with pytest.raises(ScenarioError) as err:
            load_text(text, "t.toml")
        msg = str(err.value)
        assert "\n" not in msg and "start_time" in msg and msg.startswith("t.toml")


def test_log_times_follow_the_mission_start_time(tmp_path: Path) -> None:
    text = GOLDEN.read_text().replace(
        "max_disconnect_s = 12.0", 'max_disconnect_s = 12.0\nstart_time = "2030-02-03T04:05:06Z"'
    )
    sc = tmp_path / "s.toml"
    sc.write_text(text)
    assert main(["run", str(sc), "--out", str(tmp_path / "o"), "--telemetry", "inline"]) == 0
    log = read_log(tmp_path / "o" / "run.mcap")
    first = min(t for rows in log.messages.values() for t, _ in rows)
    assert first == 1_896_321_906 * 10**9  # 2030-02-03T04:05:06Z (date -u -d @1896321906)
    assert log.metadata["tether.run"]["scenario_file"] == "s.toml"
    assert str(tmp_path) not in json.dumps(log.metadata)


@pytest.mark.parametrize("telemetry", ["inline", "worker"])
def test_a_full_disk_under_the_log_is_one_line_and_the_rest_is_kept(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], telemetry: str
) -> None:
    out = tmp_path / "out"
    out.mkdir()
    os.symlink("/dev/full", out / "run.mcap")
    args = ["run", str(GOLDEN), "--out", str(out), "--telemetry", telemetry]
    if telemetry == "worker":
        args += ["--airframe", "c172x"]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "run.mcap" in err and "full disk" in err, err
    for name in ("plan.json", "summary.json", "run.rrd"):
        assert (out / name).stat().st_size > 0, name
    assert json.loads((out / "summary.json").read_text())["verdict"] in ("pass", "fail")
