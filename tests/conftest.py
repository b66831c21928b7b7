"""Fixtures every test package may use: the small test scenario, a file of it, and one logged
run of it."""

from __future__ import annotations

from pathlib import Path

import pytest

from scenarios.model import Scenario
from tests.helpers import small_scenario, write_scenario


@pytest.fixture(scope="session")
def scenario() -> Scenario:
    return small_scenario()


@pytest.fixture()
def scenario_file(tmp_path: Path) -> Path:
    """:data:`tests.helpers.SCENARIO_TOML` written to a file."""
    return write_scenario(tmp_path)


@pytest.fixture(scope="session")
def run_dir(tmp_path_factory: pytest.TempPathFactory, scenario: Scenario):
    """One ideal run of the test scenario, logged: ``(result, folder)``."""
    from tether.run import RunOptions, run

    out = tmp_path_factory.mktemp("run")
    result = run(scenario, RunOptions(airframe="ideal", out_dir=out))
    return result, out
