"""The fork servers' warm-ups (the sweeps' and the seeded flights') leave their objects frozen
out of the garbage collector, so a forked worker's collections never walk (and copy) the
pages it shares with its server."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest


@pytest.mark.parametrize("module", ["tether.sweep.warm", "tether.sweep.warm_flight"])
def test_a_warmed_server_is_frozen(module: str) -> None:
    code = f"import gc, {module} as m; print(m.WARM_S > 0, gc.get_freeze_count())"
    out = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        check=True,
        cwd=Path(__file__).resolve().parents[3],
    ).stdout.split()
    assert out[0] == "True"  # it warmed
    assert int(out[1]) > 10_000  # and froze what it made (Python's own start-up: ~0)
