"""Which coverage the application plans on: the stations' disks or the scenario's radio map.

The rule (``docs/planning.md``, "Planning on a radio map"): a scenario plans on its radio map
when its link model is a 3GPP one (the disks are not its coverage) or ``[plan] radio_map``
names a file; a free-space scenario without one plans on the paper's disks, exactly (its map
would be the disks rasterised, only coarser).
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

from scenarios.errors import InputError
from scenarios.model import Scenario
from scenarios.radiomap import RadioMap
from scenarios.raster_files import RadioMapFileError


def plans_on_radio_map(scenario: Scenario) -> bool:
    """Whether ``scenario`` plans on a radio map rather than on the disks."""
    return scenario.link.model != "free-space" or bool(scenario.plan.radio_map)


def planning_map(scenario: Scenario, mode: str | None = None) -> RadioMap | None:
    """The radio map ``scenario`` plans on (:func:`telemetry.radiomap.radio_map_for`), or
    ``None`` when it plans on the disks. ``mode`` (``None``: the scenario's ``[plan]
    coverage``, which ``--coverage`` sets): ``"auto"`` the rule above, ``"disks"`` or
    ``"radio-map"`` that one whatever the scenario."""
    mode = scenario.plan.coverage if mode is None else mode
    if mode == "disks" or (mode == "auto" and not plans_on_radio_map(scenario)):
        return None
    from telemetry.radiomap import radio_map_for

    with map_file_errors(scenario):
        return radio_map_for(scenario)


@contextlib.contextmanager
def map_file_errors(scenario: Scenario) -> Iterator[None]:
    """A radio map file's problem (missing, unreadable, not a map) as one line that names
    the scenario and its ``[plan] radio_map`` key before the file."""
    try:
        yield
    except RadioMapFileError as exc:
        raise InputError(f"{scenario.source}: plan.radio_map: {exc}") from None
