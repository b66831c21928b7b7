"""The telemetry worker never imports from the current folder (issue 16)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from tether.worker import import_paths, worker_command

PLANTED = ("concurrent", "numpy", "telemetry", "tether")


def _plant(folder: Path) -> None:
    """Modules and a package in ``folder`` that leave a marker file when imported."""
    for name in PLANTED[:3]:
        (folder / f"{name}.py").write_text(f"open('MARKER-{name}', 'w').close()\n")
    (folder / "tether").mkdir()
    (folder / "tether" / "__init__.py").write_text("open('MARKER-tether', 'w').close()\n")


def test_the_worker_command_leaves_out_the_current_folder(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))  # as `python -m` or PYTHONPATH=. would put it
    monkeypatch.syspath_prepend("")
    assert "-I" in worker_command()
    paths = import_paths()
    assert str(tmp_path) not in paths and "" not in paths
    assert all(os.path.isabs(p) for p in paths)


@pytest.mark.skipif(sys.platform != "linux", reason="the worker runs where fork/exec is Linux")
def test_a_planted_module_in_the_current_folder_never_runs(tmp_path: Path) -> None:
    """``tether run`` from a folder holding ``concurrent.py``, ``numpy.py``, ``telemetry.py``
    and a ``tether`` package: the run and its worker import none of them (before the fix, the
    worker ran ``numpy.py``)."""
    _plant(tmp_path)
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTHON")}
    tether = Path(sys.executable).with_name("tether")
    proc = subprocess.run(
        [str(tether), "run", "paper/map1", "--out", "o", "--telemetry", "worker", "--no-rrd"],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode in (0, 4), proc.stderr
    assert "run.mcap" in proc.stdout and "beside the flight" in proc.stdout  # the worker ran
    assert sorted(p.name for p in tmp_path.glob("MARKER-*")) == []
