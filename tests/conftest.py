"""Fixtures every test package may use: the small test scenario and one logged run of it."""

from __future__ import annotations

import pytest

from scenarios.model import Scenario, load_text
from tests.helpers import SCENARIO_TOML


@pytest.fixture(scope="session")
def scenario() -> Scenario:
    return load_text(SCENARIO_TOML, "test:telemetry")


@pytest.fixture(scope="session")
def run_dir(tmp_path_factory: pytest.TempPathFactory, scenario: Scenario):
    """One ideal run of the test scenario, logged: ``(result, folder)``."""
    from tether.run import RunOptions, run

    out = tmp_path_factory.mktemp("run")
    result = run(scenario, RunOptions(airframe="ideal", out_dir=out))
    return result, out
