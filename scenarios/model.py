"""Scenario records and their TOML reader.

A scenario file is a contract other tools read, so the reader is strict: every table maps to
a frozen dataclass below, each field's type and range are checked, unknown keys are refused,
and every problem is one line ``FILE: KEY: problem`` (a :class:`ScenarioError`).

Fields are declared once, here; the reader derives its checks from the dataclass fields
(type annotation + ``check`` metadata), so adding a field with a default is all it takes to
extend the format. Units are SI and in the field names. Positions are local east/north metres
from the area's south-west corner.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
import types
import typing
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, get_args, get_origin

from scenarios.errors import ScenarioError

Check = Callable[[Any], str | None]

# ---------------------------------------------------------------------------------------------
# value checks (return a problem string, or None when fine)


def positive(v: Any) -> str | None:
    return None if v > 0 else f"must be > 0, got {v!r}"


def non_negative(v: Any) -> str | None:
    return None if v >= 0 else f"must be >= 0, got {v!r}"


def in_range(lo: float, hi: float) -> Check:
    def check(v: Any) -> str | None:
        return None if lo <= v <= hi else f"must be in [{lo}, {hi}], got {v!r}"

    return check


def non_empty(v: Any) -> str | None:
    return None if str(v).strip() else "must not be empty"


def _field(default: Any = dataclasses.MISSING, check: Check | None = None, doc: str = "") -> Any:
    meta = {"check": check, "doc": doc}
    if default is dataclasses.MISSING:
        return field(metadata=meta)
    return field(default=default, metadata=meta)


# ---------------------------------------------------------------------------------------------
# records

LinkModel = Literal["free-space", "3gpp-rma-av", "3gpp-uma-av"]
Turbulence = Literal["none", "light", "moderate", "severe"]
Antenna = Literal["omni", "sector"]

#: Default geodetic origin of the area's south-west corner (a rural spot in North Carolina).
DEFAULT_ORIGIN_LAT_DEG = 35.7796
DEFAULT_ORIGIN_LON_DEG = -78.6382


@dataclass(frozen=True)
class Area:
    """The rectangle ``[0, width_m] x [0, height_m]`` the path must stay in."""

    width_m: float = _field(check=positive)
    height_m: float = _field(check=positive)
    origin_lat_deg: float = _field(DEFAULT_ORIGIN_LAT_DEG, in_range(-90.0, 90.0))
    origin_lon_deg: float = _field(DEFAULT_ORIGIN_LON_DEG, in_range(-180.0, 180.0))
    origin_alt_m: float = _field(0.0, doc="ground height above the WGS84 ellipsoid at origin")


#: Handover defaults: an A3 offset of 3 dB held for 320 ms, mid-range of the usual 1-6 dB and
#: 40-640 ms (TS 36.331 time-to-trigger values); 0 and 0 hand over to the strongest station.
HANDOVER_HYSTERESIS_DB = 3.0
HANDOVER_TTT_S = 0.32


@dataclass(frozen=True)
class Link:
    """Radio link. Planning always uses the free-space disks from ``ref_snr_db``/``min_snr_db``;
    the 3GPP models (and their parameters) are used when measuring along the flown track."""

    ref_snr_db: float = _field(doc="SNR at 1 m (the paper's gamma_0)")
    min_snr_db: float = _field(doc="SNR needed to be connected (the paper's S_min)")
    model: LinkModel = _field("free-space")
    carrier_ghz: float = _field(2.0, positive)
    tx_power_dbm: float = _field(46.0)
    bandwidth_mhz: float = _field(10.0, positive)
    noise_figure_db: float = _field(7.0, non_negative)
    shadowing: bool = _field(True)
    shadow_decorrelation_m: float = _field(50.0, positive)
    antenna: Antenna = _field("omni")
    downtilt_deg: float = _field(10.0, in_range(-90.0, 90.0))
    handover_hysteresis_db: float = _field(
        HANDOVER_HYSTERESIS_DB,
        non_negative,
        doc="a neighbour must beat the serving station by this much (3GPP event A3)",
    )
    handover_ttt_s: float = _field(
        HANDOVER_TTT_S, non_negative, doc="... for this long before it takes over"
    )


@dataclass(frozen=True)
class Uav:
    altitude_m: float = _field(check=positive)
    speed_mps: float = _field(check=positive)
    airframe: str = _field("c172x", non_empty)


#: The mission epoch when a scenario gives none: fixed, so that runs stay reproducible.
DEFAULT_START_TIME = "2025-06-01T09:00:00Z"


def rfc3339_utc(v: Any) -> str | None:
    """A UTC time in RFC 3339 (``2025-06-01T09:00:00Z``, or ``+00:00``), between 1970 and
    9999."""
    import datetime as dt
    import re

    problem = f"must be an RFC 3339 UTC time such as {DEFAULT_START_TIME!r}, got {v!r:.60}"
    pattern = r"\d{4}-\d{2}-\d{2}[Tt ]\d{2}:\d{2}:\d{2}(\.\d{1,9})?([Zz]|[+-]00:00)"
    if not re.fullmatch(pattern, v):
        return problem
    try:
        t = dt.datetime.fromisoformat(re.sub(r"(\.\d{6})\d+", r"\1", v.replace("z", "Z")))
    except ValueError:
        return problem
    return None if t.year >= 1970 else problem


@dataclass(frozen=True)
class Mission:
    start_m: tuple[float, float] = _field()
    finish_m: tuple[float, float] = _field()
    max_disconnect_s: float = _field(check=non_negative, doc="tau_max")
    min_reconnect_s: float = _field(0.0, non_negative, doc="tau_min (paper eq. 7)")
    start_time: str = _field(
        DEFAULT_START_TIME, rfc3339_utc, doc="mission epoch, RFC 3339 UTC: the logs' clock"
    )


@dataclass(frozen=True)
class Flight:
    """Disturbances and output of the flight simulation."""

    wind_mps: tuple[float, float] = _field((0.0, 0.0), doc="steady wind, [east, north]")
    turbulence: Turbulence = _field("none")
    gust_mps: float = _field(0.0, non_negative, doc="1-cosine gust magnitude, 0 = no gusts")
    gust_interval_s: float = _field(30.0, positive, doc="mean time between gusts (Poisson)")
    output_hz: float = _field(20.0, positive)
    time_limit_s: float = _field(0.0, non_negative, doc="0 = derived from the plan")


@dataclass(frozen=True)
class Gnss:
    """GNSS receiver model; a Kalman filter fuses its fixes."""

    rate_hz: float = _field(5.0, positive)
    sigma_h_m: float = _field(1.5, non_negative)
    sigma_v_m: float = _field(3.0, non_negative)
    bias_m: tuple[float, float, float] = _field((0.0, 0.0, 0.0))
    dropout_rate_per_min: float = _field(0.0, non_negative)
    dropout_duration_s: float = _field(0.0, non_negative)


@dataclass(frozen=True)
class Station:
    """A ground base station. May lie outside the area; may have no coverage at altitude."""

    x_m: float = _field()
    y_m: float = _field()
    height_m: float = _field(check=non_negative)
    name: str = _field("")
    azimuth_deg: float = _field(0.0, doc="boresight of a sector antenna, clockwise from north")
    tx_power_dbm: float | None = _field(
        None, doc="3GPP link models: this station's transmit power; unset = [link] tx_power_dbm"
    )
    downtilt_deg: float | None = _field(
        None, in_range(-90.0, 90.0), doc="sector antenna downtilt; unset = [link] downtilt_deg"
    )


@dataclass(frozen=True)
class Scenario:
    name: str
    description: str
    seed: int
    area: Area
    link: Link
    uav: Uav
    mission: Mission
    flight: Flight
    gnss: Gnss
    stations: tuple[Station, ...]
    source: str = field(default="<memory>", compare=False)
    text: str = field(default="", compare=False, repr=False)

    @property
    def max_disconnect_m(self) -> float:
        """``d_max = V * tau_max``."""
        return self.uav.speed_mps * self.mission.max_disconnect_s

    @property
    def min_reconnect_m(self) -> float:
        return self.uav.speed_mps * self.mission.min_reconnect_s

    def with_mission(self, **changes: float) -> Scenario:
        """A copy with mission fields replaced (validated like the file's values)."""
        values = dataclasses.asdict(self.mission) | changes
        mission = _build(Mission, values, self.source, "mission")
        new = dataclasses.replace(self, mission=mission)
        _check_cross(new)
        return new

    def with_changes(self, section: str, **changes: Any) -> Scenario:
        """A copy with fields of one table (``uav``, ``flight``, ``gnss``, ``link``) replaced."""
        cls = _TABLES[section][0]
        values = dataclasses.asdict(getattr(self, section)) | changes
        new = dataclasses.replace(self, **{section: _build(cls, values, self.source, section)})
        _check_cross(new)
        return new


_TABLES: dict[str, tuple[type, bool]] = {
    "area": (Area, True),
    "link": (Link, True),
    "uav": (Uav, True),
    "mission": (Mission, True),
    "flight": (Flight, False),
    "gnss": (Gnss, False),
}
_TOP_KEYS = {"name", "description", "seed", "stations", *_TABLES}


# ---------------------------------------------------------------------------------------------
# reading


def load_text(text: str, source: str) -> Scenario:
    """Parse TOML ``text`` (``source`` names it in messages) into a :class:`Scenario`."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(source, None, f"malformed TOML: {exc}") from None
    return from_mapping(data, source, text)


def load_file(path: str | Path) -> Scenario:
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ScenarioError(str(p), None, "no such file") from None
    except IsADirectoryError:
        raise ScenarioError(str(p), None, "is a directory, not a scenario file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(str(p), None, f"cannot read: {exc}") from None
    return load_text(text, str(p))


def from_mapping(data: Mapping[str, Any], source: str, text: str = "") -> Scenario:
    unknown = sorted(set(data) - _TOP_KEYS)
    if unknown:
        raise ScenarioError(source, unknown[0], f"unknown key (expected {_expected(_TOP_KEYS)})")
    name = _scalar(data, "name", str, source, required=True)
    if not name.strip():
        raise ScenarioError(source, "name", "must not be empty")
    description = _scalar(data, "description", str, source, default="")
    seed = _scalar(data, "seed", int, source, default=0)
    if seed < 0:
        raise ScenarioError(source, "seed", f"must be >= 0, got {seed}")
    tables: dict[str, Any] = {}
    for key, (cls, required) in _TABLES.items():
        if key not in data:
            if required:
                raise ScenarioError(source, key, "missing table")
            tables[key] = _build(cls, {}, source, key)
            continue
        if not isinstance(data[key], dict):
            raise ScenarioError(source, key, f"must be a table, got {_tname(data[key])}")
        tables[key] = _build(cls, data[key], source, key)
    raw_stations = data.get("stations", [])
    if not isinstance(raw_stations, list):
        raise ScenarioError(source, "stations", "must be an array of tables ([[stations]])")
    stations = []
    for i, st in enumerate(raw_stations):
        where = f"stations[{i}]"
        if not isinstance(st, dict):
            raise ScenarioError(source, where, f"must be a table, got {_tname(st)}")
        stations.append(_build(Station, st, source, where))
    scenario = Scenario(
        name=name,
        description=description,
        seed=seed,
        stations=tuple(stations),
        source=source,
        text=text,
        **tables,
    )
    _check_cross(scenario)
    return scenario


def _check_cross(s: Scenario) -> None:
    """Checks that involve more than one field."""
    for key in ("start_m", "finish_m"):
        x, y = getattr(s.mission, key)
        if not (0.0 <= x <= s.area.width_m and 0.0 <= y <= s.area.height_m):
            raise ScenarioError(
                s.source,
                f"mission.{key}",
                f"({x:g}, {y:g}) lies outside the area [0, {s.area.width_m:g}] x "
                f"[0, {s.area.height_m:g}]",
            )


def _build(cls: type, table: Mapping[str, Any], source: str, prefix: str) -> Any:
    fields = {f.name: f for f in dataclasses.fields(cls)}
    hints = typing.get_type_hints(cls)
    unknown = sorted(set(table) - set(fields))
    if unknown:
        raise ScenarioError(
            source, f"{prefix}.{unknown[0]}", f"unknown key (expected {_expected(fields)})"
        )
    values: dict[str, Any] = {}
    for name, f in fields.items():
        key = f"{prefix}.{name}"
        if name not in table:
            if f.default is dataclasses.MISSING:
                raise ScenarioError(source, key, "missing key")
            continue
        value = _coerce(table[name], hints[name], source, key)
        check = f.metadata.get("check")
        if check is not None:
            problem = check(value)
            if problem:
                raise ScenarioError(source, key, problem)
        values[name] = value
    return cls(**values)


def _coerce(value: Any, tp: Any, source: str, key: str) -> Any:
    origin = get_origin(tp)
    if origin is Literal:
        choices = get_args(tp)
        if value not in choices:
            raise ScenarioError(
                source, key, f"must be one of {', '.join(map(repr, choices))}, got {value!r}"
            )
        return value
    if origin in (typing.Union, types.UnionType):
        args = [a for a in get_args(tp) if a is not type(None)]
        return _coerce(value, args[0], source, key)
    if origin is tuple:
        parts = get_args(tp)
        if not isinstance(value, list | tuple) or len(value) != len(parts):
            raise ScenarioError(
                source, key, f"must be an array of {len(parts)} numbers, got {value!r}"
            )
        return tuple(
            _coerce(v, a, source, f"{key}[{i}]")
            for i, (v, a) in enumerate(zip(value, parts, strict=True))
        )
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ScenarioError(source, key, f"must be a number, got {_tname(value)} {value!r}")
        if not math.isfinite(value):
            raise ScenarioError(source, key, f"must be finite, got {value!r}")
        return float(value)
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ScenarioError(source, key, f"must be an integer, got {_tname(value)} {value!r}")
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise ScenarioError(source, key, f"must be true or false, got {value!r}")
        return value
    if tp is str:
        if not isinstance(value, str):
            raise ScenarioError(source, key, f"must be a string, got {_tname(value)} {value!r}")
        return value
    raise TypeError(f"unsupported field type {tp!r} for {key}")  # a programming error


def _scalar(
    data: Mapping[str, Any],
    key: str,
    tp: type,
    source: str,
    *,
    required: bool = False,
    default: Any = None,
) -> Any:
    if key not in data:
        if required:
            raise ScenarioError(source, key, "missing key")
        return default
    return _coerce(data[key], tp, source, key)


def _tname(v: Any) -> str:
    return {dict: "table", list: "array", str: "string", bool: "boolean"}.get(
        type(v), type(v).__name__
    )


def _expected(keys: Any) -> str:
    return ", ".join(sorted(keys))
