"""Scenario records and their TOML reader.

A scenario file is a contract other tools read, so the reader is strict: every table maps to
a frozen dataclass below, each field's type and range are checked, unknown keys are refused,
and every problem is one line ``FILE: KEY: problem`` (a :class:`ScenarioError`).

Fields are declared once, here; the reader derives its checks from the dataclass fields
(type annotation + ``check`` metadata; :mod:`scenarios.fields` reads a table by them), so
adding a field with a default is all it takes to extend the format. Units are SI and in the
field names. Positions are local east/north metres from the area's south-west corner (a file
may give them in latitude and longitude instead: :mod:`scenarios.geodetic` converts them).
"""

from __future__ import annotations

import dataclasses
import errno
import os
import stat
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from scenarios.errors import ScenarioError
from scenarios.fields import (
    between,
    both,
    build,
    each,
    expected,
    in_range,
    magnitude_at_most,
    non_empty,
    scalar,
    short,
    type_name,
)
from scenarios.fields import checked_field as _field

# Physical bounds (SI). Whatever the reader lets through, every stage computes with finite
# numbers and bounded work: no square of a coordinate overflows, no rate asks for unbounded
# samples. The limits are generous for any real flight of these airframes.

#: Largest side of the area, and how far outside it a station may stand (m).
MAX_AREA_M = 1_000_000.0
MAX_STATION_OFFSET_M = 1_000_000.0
#: Heights of stations, flight altitude (m; the bound is open: under 100 km).
MAX_HEIGHT_M = 100_000.0
#: Ground height of the area's origin above the WGS84 ellipsoid (m).
MAX_GROUND_ALT_M = 10_000.0
#: SNRs and per-dB settings (dB).
MAX_ABS_DB = 400.0
#: Transmit power (dBm): a base station radiates at most a few hundred watts (~ 55 dBm).
MAX_ABS_TX_DBM = 100.0
#: The speed of sound at sea level (m/s): every airframe here flies well below it.
SPEED_OF_SOUND_MPS = 343.0
#: Slowest mission speed (m/s): the grid methods' default cell is V x 1 s.
MIN_SPEED_MPS = 0.1
#: Wind and gusts (m/s).
MAX_WIND_MPS = 100.0
#: Longest time setting (s): the flight's time limit, tau_min, dropout durations (a day).
MAX_TIME_S = 86_400.0
#: Largest outage limit tau_max (s): larger is "no limit" for any flight here.
MAX_DISCONNECT_S = 1_000_000.0
#: The flight's output rate (Hz): the track's samples, which the link is measured on and the
#: logs hold. At least 1 Hz: at 0.1 Hz a flight that fails at 20 Hz passed (an outage fell
#: between samples); Map 2's flights give the same verdicts from 1 to 200 Hz.
OUTPUT_HZ_RANGE = (1.0, 200.0)
#: GNSS fix rate (Hz): receivers give 1-20 Hz; above the guidance rate a fix comes every step.
MAX_GNSS_HZ = 100.0
#: GNSS noise and bias (m).
MAX_GNSS_ERROR_M = 1_000.0
#: Scenario names: printable, at most this long.
MAX_NAME_CHARS = 200
#: Seeds: what numpy's generators take as one 64-bit word.
MAX_SEED = 2**64 - 1


# ---------------------------------------------------------------------------------------------
# records

LinkModel = Literal["free-space", "3gpp-rma-av", "3gpp-uma-av"]
Turbulence = Literal["none", "light", "moderate", "severe"]
Antenna = Literal["omni", "sector"]
#: How a flown outage is declared (``[link] outage``): ``threshold`` (the paper's: down while
#: the quality is below ``S_min``) or ``modem`` (radio link failure as a UE declares it).
OutageDefinition = Literal["threshold", "modem"]
#: What the planners treat as coverage (``[plan] coverage``; ``tether.coverage``).
Coverage = Literal["auto", "disks", "radio-map"]

#: Default geodetic origin of the area's south-west corner (a rural spot in North Carolina).
DEFAULT_ORIGIN_LAT_DEG = 35.7796
DEFAULT_ORIGIN_LON_DEG = -78.6382


@dataclass(frozen=True)
class Area:
    """The rectangle ``[0, width_m] x [0, height_m]`` the path must stay in."""

    width_m: float = _field(check=between(0.0, MAX_AREA_M, "m", lo_open=True))
    height_m: float = _field(check=between(0.0, MAX_AREA_M, "m", lo_open=True))
    origin_lat_deg: float = _field(DEFAULT_ORIGIN_LAT_DEG, in_range(-90.0, 90.0))
    origin_lon_deg: float = _field(DEFAULT_ORIGIN_LON_DEG, in_range(-180.0, 180.0))
    origin_alt_m: float = _field(
        0.0,
        between(-MAX_GROUND_ALT_M, MAX_GROUND_ALT_M, "m"),
        doc="ground height above the WGS84 ellipsoid at origin",
    )


#: Handover defaults: an A3 offset of 3 dB held for 320 ms, mid-range of the usual 1-6 dB and
#: 40-640 ms (TS 36.331 time-to-trigger values); 0 and 0 hand over to the strongest station.
HANDOVER_HYSTERESIS_DB = 3.0
HANDOVER_TTT_S = 0.32

#: Radio link monitoring and failure (TS 36.133 section 7.6, TS 36.331 section 5.3.11): the
#: value sets of T310 (ms), N310 and N311, and the defaults (docs/problem.md justifies them).
T310_MS = (0, 50, 100, 200, 500, 1000, 2000)
N310_VALUES = (1, 2, 3, 4, 6, 8, 10, 20)
N311_VALUES = (1, 2, 3, 4, 5, 6, 8, 10)
T310_DEFAULT_MS = 2000
N310_DEFAULT = 10
N311_DEFAULT = 1
QIN_MARGIN_DB = 2.0
#: Re-establishment on the cell the UE was measuring, from its return to connected: TS 38.133
#: section 6.2.1.2.1 budgets 50 ms + cell identification + system information + T_PRACH;
#: typical on a known intra-frequency cell with its SI re-read promptly ~0.15 s (its bound, SI
#: read at the spec's worst case, ~1.5 s). docs/problem.md, "reestablish_s", derives both.
REESTABLISH_S = 0.15
#: TS 36.331 FilterCoefficient values (k of the layer-3 filter a = 1/2^(k/4)); default fc4.
FILTER_COEFFICIENTS = (0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 11, 13, 15, 17, 19)
L3_FILTER_DEFAULT = 4


def one_of(values: tuple[int, ...]) -> Any:
    """A check: the value is one of ``values`` (a spec's value set)."""

    def check(v: Any) -> str | None:
        if v is None or v in values:
            return None
        return f"must be one of {', '.join(map(str, values))}, got {v!r}"

    return check


@dataclass(frozen=True)
class Link:
    """Radio link. Planning always uses the free-space disks from ``ref_snr_db``/``min_snr_db``;
    the 3GPP models (and their parameters) are used when measuring along the flown track."""

    ref_snr_db: float = _field(
        check=between(-MAX_ABS_DB, MAX_ABS_DB, "dB"), doc="SNR at 1 m (the paper's gamma_0)"
    )
    min_snr_db: float = _field(
        check=between(-MAX_ABS_DB, MAX_ABS_DB, "dB"),
        doc="SNR needed to be connected (the paper's S_min)",
    )
    model: LinkModel = _field("free-space")
    carrier_ghz: float = _field(2.0, between(0.0, 100.0, "GHz", lo_open=True))
    tx_power_dbm: float = _field(46.0, between(-MAX_ABS_TX_DBM, MAX_ABS_TX_DBM, "dBm"))
    bandwidth_mhz: float = _field(10.0, between(0.0, 10_000.0, "MHz", lo_open=True))
    noise_figure_db: float = _field(7.0, between(0.0, MAX_ABS_DB, "dB"))
    shadowing: bool = _field(True)
    shadow_decorrelation_m: float | None = _field(
        None,
        between(0.0, MAX_AREA_M, "m", lo_open=True),
        doc="shadowing field's correlation distance; unset: the model's (TR 38.901)",
    )
    antenna: Antenna = _field("omni")
    downtilt_deg: float = _field(10.0, in_range(-90.0, 90.0))
    handover_hysteresis_db: float = _field(
        HANDOVER_HYSTERESIS_DB,
        between(0.0, MAX_ABS_DB, "dB"),
        doc="a neighbour must beat the serving station by this much (3GPP event A3)",
    )
    handover_ttt_s: float = _field(
        HANDOVER_TTT_S,
        between(0.0, MAX_TIME_S, "s"),
        doc="... for this long before it takes over",
    )
    # -- the link a modem sees (docs/problem.md, "The link a modem sees")
    load: float = _field(
        0.0,
        in_range(0.0, 1.0),
        doc="fraction of their power every non-serving station radiates (0: SNR, no interference)",
    )
    outage: OutageDefinition | None = _field(
        None, doc="threshold | modem; unset: threshold for free-space, modem for the 3GPP models"
    )
    qin_margin_db: float = _field(
        QIN_MARGIN_DB, between(0.0, MAX_ABS_DB, "dB"), doc="Qin = S_min + this (Qout = S_min)"
    )
    t310_ms: int = _field(T310_DEFAULT_MS, one_of(T310_MS), doc="TS 36.331 T310")
    n310: int = _field(N310_DEFAULT, one_of(N310_VALUES), doc="TS 36.331 N310")
    n311: int = _field(N311_DEFAULT, one_of(N311_VALUES), doc="TS 36.331 N311")
    reestablish_s: float = _field(
        REESTABLISH_S,
        between(0.0, MAX_TIME_S, "s"),
        doc="after a radio link failure, from N311 in-sync to connected again",
    )
    filter_coefficient: int | None = _field(
        None,
        one_of(FILTER_COEFFICIENTS),
        doc="L3 filter k of the handover RSRP (TS 36.331); unset: 4 (3GPP models), 0 (free-space)",
    )
    handover_interruption_s: float = _field(
        0.0, between(0.0, MAX_TIME_S, "s"), doc="no data for this long at each handover"
    )
    los_decorrelation_m: float | None = _field(
        None,
        between(0.0, MAX_AREA_M, "m", lo_open=True),
        doc="LoS state field's correlation distance; unset: the model's (TR 38.901)",
    )
    field_seed: int = _field(
        0, lambda v: seed_problem(v), doc="seed of the shadowing and LoS fields (the same world)"
    )

    @property
    def outage_definition(self) -> OutageDefinition:
        """``outage``, or its model's default where unset."""
        if self.outage is not None:
            return self.outage
        return "threshold" if self.model == "free-space" else "modem"

    @property
    def l3_filter_k(self) -> int:
        """``filter_coefficient``, or its model's default where unset."""
        if self.filter_coefficient is not None:
            return self.filter_coefficient
        return 0 if self.model == "free-space" else L3_FILTER_DEFAULT


@dataclass(frozen=True)
class Uav:
    altitude_m: float = _field(check=between(0.0, MAX_HEIGHT_M, "m", lo_open=True, hi_open=True))
    speed_mps: float = _field(
        check=between(MIN_SPEED_MPS, SPEED_OF_SOUND_MPS, "m/s (the speed of sound)", hi_open=True)
    )
    airframe: str = _field("c172x", non_empty)


#: The mission epoch when a scenario gives none: fixed, so that runs stay reproducible.
DEFAULT_START_TIME = "2025-06-01T09:00:00Z"


def rfc3339_utc(v: Any) -> str | None:
    """A UTC time in RFC 3339 (``2025-06-01T09:00:00Z``, or ``+00:00``), in the years 1970 to
    2105: the logs' timestamps (Foxglove's ``Timestamp``) count seconds since 1970 in 32
    bits, which end in February 2106 (the MCAP clock's 64-bit nanoseconds, in April 2262)."""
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
    if t.year > LAST_START_YEAR:
        return (
            f"must be in {LAST_START_YEAR} or earlier (the logs' timestamps end in February "
            f"2106), got {v!r:.60}"
        )
    return None if t.year >= 1970 else problem


#: The last year a mission may start in (its logs' timestamps: uint32 seconds since 1970).
LAST_START_YEAR = 2105


@dataclass(frozen=True)
class Mission:
    start_m: tuple[float, float] = _field()
    finish_m: tuple[float, float] = _field()
    max_disconnect_s: float = _field(check=between(0.0, MAX_DISCONNECT_S, "s"), doc="tau_max")
    min_reconnect_s: float = _field(0.0, between(0.0, MAX_TIME_S, "s"), doc="tau_min (paper eq. 7)")
    start_time: str = _field(
        DEFAULT_START_TIME, rfc3339_utc, doc="mission epoch, RFC 3339 UTC: the logs' clock"
    )


@dataclass(frozen=True)
class Flight:
    """Disturbances and output of the flight simulation."""

    wind_mps: tuple[float, float] = _field(
        (0.0, 0.0),
        both(
            each(between(-MAX_WIND_MPS, MAX_WIND_MPS, "m/s")),
            magnitude_at_most(MAX_WIND_MPS, "m/s"),
        ),
        "steady wind, [east, north]; its speed at most 100 m/s",
    )
    wind_error_mps: float = _field(
        0.0,
        between(0.0, MAX_WIND_MPS, "m/s"),
        doc="the forecast's error: plans hold their outages for any steady wind this close",
    )
    turbulence: Turbulence = _field("none")
    gust_mps: float = _field(
        0.0, between(0.0, MAX_WIND_MPS, "m/s"), doc="1-cosine gust magnitude, 0 = no gusts"
    )
    gust_interval_s: float = _field(
        30.0, between(1.0, MAX_TIME_S, "s"), doc="mean time between gusts (Poisson)"
    )
    output_hz: float = _field(
        20.0,
        between(*OUTPUT_HZ_RANGE, "Hz (the link is measured on these samples)"),
        doc="the track's sample rate",
    )
    time_limit_s: float = _field(
        0.0, between(0.0, MAX_TIME_S, "s"), doc="0 = derived from the plan"
    )


@dataclass(frozen=True)
class PlanSettings:
    """``[plan]``: what the planners treat as coverage (see :mod:`scenarios.radiomap`)."""

    coverage_confidence: float = _field(
        0.95,
        between(0.0, 1.0, lo_open=True),
        doc="q: a point is covered where the link is up with probability >= q",
    )
    radio_map: str = _field(
        "",
        doc="a radio map file (GeoTIFF or .npy) to plan on, relative to the scenario file; "
        "empty: computed from [link]",
    )
    coverage: Coverage = _field(
        "auto",
        doc="what the planners treat as coverage: the radio map (auto: for a 3GPP link model "
        "or a radio_map file), the stations' disks, or the radio map whatever the model",
    )
    radio_map_cell_m: float = _field(
        0.0, between(0.0, 100_000.0, "m"), doc="the computed map's cell size; 0 = automatic"
    )


@dataclass(frozen=True)
class Gnss:
    """GNSS receiver model; a Kalman filter fuses its fixes."""

    rate_hz: float = _field(5.0, between(0.0, MAX_GNSS_HZ, "Hz", lo_open=True))
    sigma_h_m: float = _field(1.5, between(0.0, MAX_GNSS_ERROR_M, "m"))
    sigma_v_m: float = _field(3.0, between(0.0, MAX_GNSS_ERROR_M, "m"))
    bias_m: tuple[float, float, float] = _field(
        (0.0, 0.0, 0.0), each(between(-MAX_GNSS_ERROR_M, MAX_GNSS_ERROR_M, "m"))
    )
    dropout_rate_per_min: float = _field(0.0, between(0.0, 600.0, "per minute"))
    dropout_duration_s: float = _field(0.0, between(0.0, MAX_TIME_S, "s"))


@dataclass(frozen=True)
class Station:
    """A ground base station. May lie outside the area; may have no coverage at altitude."""

    x_m: float = _field(doc="within 1000 km of the area (checked with the area)")
    y_m: float = _field(doc="within 1000 km of the area (checked with the area)")
    height_m: float = _field(check=between(0.0, MAX_HEIGHT_M, "m", hi_open=True))
    name: str = _field("")
    azimuth_deg: float = _field(
        0.0, in_range(-360.0, 360.0), doc="boresight of a sector antenna, clockwise from north"
    )
    tx_power_dbm: float | None = _field(
        None,
        between(-MAX_ABS_TX_DBM, MAX_ABS_TX_DBM, "dBm"),
        doc="3GPP link models: this station's transmit power; unset = [link] tx_power_dbm",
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
    plan: PlanSettings = field(default_factory=PlanSettings)
    source: str = field(default="<memory>", compare=False)
    text: str = field(default="", compare=False, repr=False)

    @property
    def max_disconnect_m(self) -> float:
        """``d_max = V * tau_max``."""
        return self.uav.speed_mps * self.mission.max_disconnect_s

    @property
    def min_reconnect_m(self) -> float:
        return self.uav.speed_mps * self.mission.min_reconnect_s

    def with_mission(self, **changes: Any) -> Scenario:
        """A copy with mission fields replaced (validated like the file's values)."""
        values = dataclasses.asdict(self.mission) | changes
        mission = build(Mission, values, self.source, "mission")
        new = dataclasses.replace(self, mission=mission)
        _check_cross(new)
        return new

    def with_changes(self, section: str, **changes: Any) -> Scenario:
        """A copy with fields of one table (``uav``, ``flight``, ``gnss``, ``link``, ``plan``)
        replaced."""
        cls = _TABLES[section][0]
        values = dataclasses.asdict(getattr(self, section)) | changes
        new = dataclasses.replace(self, **{section: build(cls, values, self.source, section)})
        _check_cross(new)
        return new


_TABLES: dict[str, tuple[type, bool]] = {
    "area": (Area, True),
    "link": (Link, True),
    "uav": (Uav, True),
    "mission": (Mission, True),
    "flight": (Flight, False),
    "gnss": (Gnss, False),
    "plan": (PlanSettings, False),
}
_TOP_KEYS = {"name", "description", "seed", "stations", *_TABLES}


# ---------------------------------------------------------------------------------------------
# reading


def load_text(text: str, source: str) -> Scenario:
    """Parse TOML ``text`` (``source`` names it in messages) into a :class:`Scenario`. A UTF-8
    byte-order mark at the start (some editors write one) is dropped."""
    text = text.removeprefix("\ufeff")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(source, None, f"malformed TOML: {exc}") from None
    except ValueError as exc:  # an integer of more digits than Python converts (4300)
        raise ScenarioError(source, None, f"unreadable number: {exc}") from None
    return from_mapping(data, source, text)


#: Largest scenario file read (bytes): a scenario is a page of text.
MAX_FILE_BYTES = 16 * 1024 * 1024


def read_regular_file(path: str | Path, max_bytes: int = MAX_FILE_BYTES) -> bytes:
    """The bytes of a regular file, or one :class:`ScenarioError` naming ``path`` and what it
    is instead: missing, a broken link, a link loop, a folder, a FIFO or device (refused
    without blocking: it is opened non-blocking and checked before reading), too large, or
    unreadable."""
    p = str(path)
    try:
        fd = os.open(p, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except FileNotFoundError:
        kind = "a broken symbolic link" if os.path.islink(p) else "no such file"
        raise ScenarioError(p, None, kind) from None
    except IsADirectoryError:
        raise ScenarioError(p, None, "is a directory, not a scenario file") from None
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise ScenarioError(p, None, "a loop of symbolic links") from None
        raise ScenarioError(p, None, f"cannot read: {exc.strerror or exc}") from None
    st = os.fstat(fd)
    if not stat.S_ISREG(st.st_mode):
        os.close(fd)
        if stat.S_ISDIR(st.st_mode):
            raise ScenarioError(p, None, "is a directory, not a scenario file")
        raise ScenarioError(p, None, f"is not a regular file (a {_file_kind(st.st_mode)})")
    with os.fdopen(fd, "rb") as f:
        if st.st_size > max_bytes:
            raise ScenarioError(
                p, None, f"is {st.st_size} bytes, larger than the limit of {max_bytes}"
            )
        os.set_blocking(f.fileno(), True)
        try:
            data = f.read(max_bytes + 1)
        except OSError as exc:
            raise ScenarioError(p, None, f"cannot read: {exc.strerror or exc}") from None
    if len(data) > max_bytes:
        raise ScenarioError(p, None, f"is larger than the limit of {max_bytes} bytes")
    return data


def _file_kind(mode: int) -> str:
    for test, name in (
        (stat.S_ISFIFO, "FIFO"),
        (stat.S_ISCHR, "character device"),
        (stat.S_ISBLK, "block device"),
        (stat.S_ISSOCK, "socket"),
    ):
        if test(mode):
            return name
    return "special file"


def load_file(path: str | Path) -> Scenario:
    """Read a scenario file (a regular file of UTF-8 TOML; see :func:`read_regular_file`)."""
    data = read_regular_file(path)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ScenarioError(str(path), None, f"not UTF-8 text: {exc}") from None
    return load_text(text, str(path))


def from_mapping(data: Mapping[str, Any], source: str, text: str = "") -> Scenario:
    from scenarios.geodetic import resolve_geodetic  # latitude/longitude keys -> metres

    data = resolve_geodetic(data, source)
    unknown = sorted(set(data) - _TOP_KEYS)
    if unknown:
        raise ScenarioError(source, unknown[0], f"unknown key (expected {expected(_TOP_KEYS)})")
    name = scalar(data, "name", str, source, required=True)
    problem = name_problem(name)
    if problem:
        raise ScenarioError(source, "name", problem)
    description = scalar(data, "description", str, source, default="")
    seed = scalar(data, "seed", int, source, default=0)
    problem = seed_problem(seed)
    if problem:
        raise ScenarioError(source, "seed", problem)
    tables: dict[str, Any] = {}
    for key, (cls, required) in _TABLES.items():
        if key not in data:
            if required:
                raise ScenarioError(source, key, "missing table")
            tables[key] = build(cls, {}, source, key)
            continue
        if not isinstance(data[key], dict):
            raise ScenarioError(source, key, f"must be a table, got {type_name(data[key])}")
        tables[key] = build(cls, data[key], source, key)
    raw_stations = data.get("stations", [])
    if not isinstance(raw_stations, list):
        raise ScenarioError(source, "stations", "must be an array of tables ([[stations]])")
    stations = []
    for i, st in enumerate(raw_stations):
        where = f"stations[{i}]"
        if not isinstance(st, dict):
            raise ScenarioError(source, where, f"must be a table, got {type_name(st)}")
        stations.append(build(Station, st, source, where))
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


def name_problem(name: str) -> str | None:
    """What is wrong with a scenario name (``None``: nothing): empty, too long, or holding a
    control character (a NUL, a newline). Names are text for people; the default output
    folder is a slug made from one (``tether.outputs.output_folder``), never the name itself."""
    if not name.strip():
        return "must not be empty"
    if len(name) > MAX_NAME_CHARS:
        return f"must be at most {MAX_NAME_CHARS} characters, got {len(name)}"
    bad = next((c for c in name if not c.isprintable()), None)
    if bad is not None:
        return f"must not hold control characters, got {bad!r}"
    return None


def seed_problem(seed: int) -> str | None:
    """What is wrong with a seed (``None``: nothing): outside ``[0, 2**64 - 1]``."""
    if 0 <= seed <= MAX_SEED:
        return None
    return f"must be >= 0 and <= 2**64 - 1, got {short(seed)}"


def check_station_names(s: Scenario) -> None:
    """One line naming the second of two stations that share a name: logs, handover events
    and plots tell stations apart by name. Checked where a scenario is given to plan or fly
    (``tether.commands._common.load_scenario``, a sweep's tasks), not by :func:`load_text`,
    so a log written with such a scenario still reads."""
    named: dict[str, int] = {}
    for i, st in enumerate(s.stations):
        if st.name in named:
            raise ScenarioError(
                s.source,
                f"stations[{i}].name",
                f"{st.name!r} is also stations[{named[st.name]}]'s name (logs, handovers and "
                "plots tell stations apart by name)",
            )
        if st.name:
            named[st.name] = i


def _check_cross(s: Scenario) -> None:
    """Checks that involve more than one field."""
    if s.mission.start_m == s.mission.finish_m:
        x, y = s.mission.start_m
        raise ScenarioError(
            s.source,
            "mission.finish_m",
            f"({x:g}, {y:g}) is the start: a mission goes somewhere (nothing to plan or fly)",
        )
    w, h = s.area.width_m, s.area.height_m
    off = MAX_STATION_OFFSET_M
    for i, st in enumerate(s.stations):
        for key, v, side in (("x_m", st.x_m, w), ("y_m", st.y_m, h)):
            if not -off <= v <= side + off:
                raise ScenarioError(
                    s.source,
                    f"stations[{i}].{key}",
                    f"{v:g} m lies more than {off / 1000:g} km outside the area "
                    f"(must be >= {-off:g} and <= {side + off:g} m)",
                )
    for key in ("start_m", "finish_m"):
        x, y = getattr(s.mission, key)
        if not (0.0 <= x <= s.area.width_m and 0.0 <= y <= s.area.height_m):
            raise ScenarioError(
                s.source,
                f"mission.{key}",
                f"({x:g}, {y:g}) lies outside the area [0, {s.area.width_m:g}] x "
                f"[0, {s.area.height_m:g}]",
            )
