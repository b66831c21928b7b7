"""Flight simulation: a JSBSim airframe flies a :class:`planning.Plan` at V and H.

Only ``flightsim.jsbsim_backend`` imports ``jsbsim``; feet and knots never leave it.

Public API: :func:`fly` with :class:`FlyOptions` (and :class:`Fault` to plant failures),
the airframe registry :data:`AIRFRAMES` / :func:`get_airframe`, the :class:`FlownTrack`
record and :func:`save_track` / :func:`load_track` for ``.npz`` files.

Modules, one concern each: ``airframes`` (the registry), ``jsbsim_backend`` (the JSBSim
seam), ``guidance`` (path geometry, L1, fillets, corner speeds: pure functions),
``control`` (autopilot loops), ``pilots`` (guidance + control per airframe kind),
``navigation`` (GNSS receiver, accelerometer, Kalman filter), ``simulate`` (the flight
loop and failure checks), ``track`` / ``trackio`` / ``stats`` (the record, its file, its
summary), ``geodesy`` (ENU <-> WGS84 via pymap3d), ``models/`` (project-owned JSBSim models).

The names are loaded on first use, so ``import flightsim.track`` stays light (it does not
load JSBSim).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from flightsim.airframes import AIRFRAMES, Airframe, get_airframe
    from flightsim.simulate import Fault, FlyOptions, fly
    from flightsim.track import FlightStatus, FlownTrack, ideal_track
    from flightsim.trackio import load_track, save_track

_EXPORTS = {
    "AIRFRAMES": "flightsim.airframes",
    "Airframe": "flightsim.airframes",
    "get_airframe": "flightsim.airframes",
    "Fault": "flightsim.simulate",
    "FlyOptions": "flightsim.simulate",
    "fly": "flightsim.simulate",
    "FlightStatus": "flightsim.track",
    "FlownTrack": "flightsim.track",
    "ideal_track": "flightsim.track",
    "load_track": "flightsim.trackio",
    "save_track": "flightsim.trackio",
}

__all__ = [
    "AIRFRAMES",
    "Airframe",
    "Fault",
    "FlightStatus",
    "FlownTrack",
    "FlyOptions",
    "fly",
    "get_airframe",
    "ideal_track",
    "load_track",
    "save_track",
]


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'flightsim' has no attribute {name!r}")
    return getattr(importlib.import_module(module), name)
