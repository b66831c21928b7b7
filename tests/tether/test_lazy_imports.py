"""A command imports only what it uses: ``tether plan`` loads no flight, telemetry or log
libraries (JSBSim, filterpy and its scipy.stats, rerun, MCAP, the Foxglove SDK)."""

from __future__ import annotations

import json
import subprocess
import sys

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
