"""Logs written by earlier versions stay reviewable: the committed golden logs reviewed again
give the verdict and figures recorded when they were written."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from telemetry.review import review_log
from tether.cli import main

GOLDEN = Path(__file__).parent.parent / "fixtures" / "golden"
#: Summary keys added after the golden logs were written, with the value each must have on
#: them (the outage definitions: an older log was measured under the paper's threshold; the
#: merged reading of tau_min: its run had tau_min 0, so nothing to merge).
ADDED_SINCE = {"outage_definition": "threshold", "degraded_s": 0.0, "merged_reconnects": []}


def _close(got: object, want: object, where: str) -> None:
    if isinstance(want, dict):
        assert isinstance(got, dict) and set(got) == set(want), where
        for k in want:
            _close(got[k], want[k], f"{where}.{k}")
    elif isinstance(want, list):
        assert isinstance(got, list) and len(got) == len(want), where
        for i, (a, b) in enumerate(zip(got, want, strict=True)):
            _close(a, b, f"{where}[{i}]")
    elif isinstance(want, float):
        assert got == pytest.approx(want, rel=1e-9, abs=1e-9), where
    else:
        assert got == want, where


@pytest.mark.parametrize("name", ["run-v0.1"])
def test_golden_log_reviews_as_it_did(name: str) -> None:
    want = json.loads((GOLDEN / f"{name}.review.json").read_text())
    r = review_log(GOLDEN / f"{name}.mcap")
    assert r.complete and r.messages_recovered == want["messages_recovered"]
    got = r.summary.to_json()
    for key, value in ADDED_SINCE.items():  # what a log from before them means
        assert got.pop(key) == value, key
    _close(got, want["recomputed"], "recomputed")
    assert r.logged_summary is not None and not r.disagreements
    assert r.summary.verdict == "pass"


def test_golden_log_through_the_command(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["review", str(GOLDEN / "run-v0.1.mcap")]) == 0
    out = capsys.readouterr().out
    assert "verdict: PASS" in out and "4.26 s" in out
