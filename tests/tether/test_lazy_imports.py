"""A command imports only what it uses: ``tether plan`` loads no flight, telemetry or log
libraries (JSBSim, filterpy and its scipy.stats, rerun, MCAP, the Foxglove SDK)."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

HEAVY = ("jsbsim", "filterpy", "scipy.stats", "rerun", "mcap", "foxglove", "pyarrow", "telemetry")

PROBE = """
import contextlib, io, json, sys
from tether.cli import main
with contextlib.redirect_stdout(io.StringIO()):
    rc = main(sys.argv[1:])
print(json.dumps({"rc": rc, "modules": sorted(sys.modules)}))
"""


def test_tether_plan_imports_no_flight_or_log_library() -> None:
    r = subprocess.run(
        [sys.executable, "-c", PROBE, "plan", "paper/map1", "--json"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout.splitlines()[-1])
    assert out["rc"] == 0
    loaded = set(out["modules"])
    assert "planning.exact" in loaded  # the probe did plan
    assert not [m for m in HEAVY if m in loaded]


@pytest.mark.parametrize(
    "argv", [["scenario", "list"], ["scenario", "check", "paper/map2"], ["airframes"]]
)
def test_commands_that_plan_nothing_import_no_kernels(argv: list[str]) -> None:
    """Listing and checking scenarios or airframes loads no numba (so no kernel is loaded or
    compiled), no planner and none of the heavy libraries."""
    r = subprocess.run(
        [sys.executable, "-c", PROBE, *argv], capture_output=True, text=True, timeout=300
    )
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout.splitlines()[-1])
    assert out["rc"] == 0
    loaded = set(out["modules"])
    assert "scenarios.library" in loaded  # the probe did run the command
    assert not [m for m in (*HEAVY, "numba", "planning") if m in loaded]
