"""The rule every command holds a forecast wind to: an aircraft must make way against it.

With ``V`` the airspeed (a fixed-wing airframe holds its airspeed), a wind at or above ``V``
(the forecast's error added) leaves a leg into it unflyable. With ``V`` the ground speed (a
multirotor, under a top airspeed), holding ``V`` into the wind takes ``V`` plus the wind: at or
above the top airspeed no leg into it is flown at ``V``. The ideal flyer holds ``V`` over the
ground in any wind (no top airspeed). ``tether plan`` (``planning.api.check_wind``) and
``tether scenario check`` apply this same rule.
"""

from __future__ import annotations

import math

from scenarios.errors import InputError


def check_wind(
    speed_mps: float,
    wind_mps: tuple[float, float],
    wind_error_mps: float,
    airspeed_hold: bool,
    max_airspeed_mps: float | None,
    where_wind: str,
    where_error: str,
) -> None:
    """Raise :class:`~scenarios.errors.InputError` (one line, naming ``where_wind`` and, with
    a forecast error, ``where_error``) when the wind ``wind_mps`` (east, north; m/s), give or
    take ``wind_error_mps``, is at or above the airspeed the aircraft has to make way with:
    ``speed_mps`` when ``airspeed_hold``, else ``max_airspeed_mps`` (``None``: no limit)."""
    w = math.hypot(*wind_mps)
    e = float(wind_error_mps)
    v = float(speed_mps)
    if airspeed_hold:
        air, what = v, f"the airspeed V = {v:g} m/s"
    elif max_airspeed_mps is not None:
        cap = float(max_airspeed_mps)
        ceiling_binds = v <= cap and v + w > cap  # holding V over the ground needs more
        if not (ceiling_binds or e > 0.0) or v + w + e <= cap:
            return
        air, what = cap, f"the aircraft's top airspeed {cap:g} m/s"
    else:
        return
    if w + e < air:
        return
    where = where_wind
    if e > 0.0:
        where += f" with {where_error}"
        wind = f"a wind of {w:g} m/s give or take {e:g} m/s"
    else:
        wind = f"a wind of {w:g} m/s"
    raise InputError(f"{where}: {wind} is at or above {what}: no path can be flown into it")
