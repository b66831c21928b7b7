"""JSON schemas of the log's channels (encoding ``jsonschema``, messages ``json``).

Foxglove recognises a channel by its schema *name* (``foxglove.LocationFix`` ...); the
schemas below give the fields Tether writes with Foxglove's layout and field names (the
upstream schemas are larger: optional fields Tether does not write, such as lineage, are
left out). Tether's own channels use ``tether.*`` names. Times are ``{"sec", "nsec"}``.
"""

from __future__ import annotations

from typing import Any

Schema = dict[str, Any]

NUMBER: Schema = {"type": "number"}
INTEGER: Schema = {"type": "integer"}
BOOLEAN: Schema = {"type": "boolean"}
STRING: Schema = {"type": "string"}
NULLABLE_NUMBER: Schema = {"type": ["number", "null"]}


def _obj(title: str | None, props: dict[str, Schema], required: list[str] | None = None) -> Schema:
    out: Schema = {"type": "object", "properties": props, "required": required or list(props)}
    if title:
        out = {"title": title, **out}
    return out


def _array(items: Schema, n: int | None = None) -> Schema:
    out: Schema = {"type": "array", "items": items}
    if n is not None:
        out |= {"minItems": n, "maxItems": n}
    return out


TIME = _obj(
    "time",
    {
        "sec": {"type": "integer", "minimum": 0},
        "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999},
    },
)
DURATION = _obj(
    "duration", {"sec": INTEGER, "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999}}
)
VECTOR3 = _obj("foxglove.Vector3", {"x": NUMBER, "y": NUMBER, "z": NUMBER})
POINT3 = _obj("foxglove.Point3", {"x": NUMBER, "y": NUMBER, "z": NUMBER})
QUATERNION = _obj("foxglove.Quaternion", {"x": NUMBER, "y": NUMBER, "z": NUMBER, "w": NUMBER})
POSE = _obj("foxglove.Pose", {"position": VECTOR3, "orientation": QUATERNION})
COLOR = _obj("foxglove.Color", {"r": NUMBER, "g": NUMBER, "b": NUMBER, "a": NUMBER})
KEY_VALUE = _obj("foxglove.KeyValuePair", {"key": STRING, "value": STRING})

LOCATION_FIX = _obj(
    "foxglove.LocationFix",
    {
        "timestamp": TIME,
        "frame_id": STRING,
        "latitude": NUMBER,
        "longitude": NUMBER,
        "altitude": NUMBER,
        "position_covariance": _array(NUMBER, 9),
        "position_covariance_type": {"type": "integer", "enum": [0, 1, 2, 3]},
        "heading": NUMBER,
        "velocity": VECTOR3,
    },
    [
        "timestamp",
        "frame_id",
        "latitude",
        "longitude",
        "altitude",
        "position_covariance",
        "position_covariance_type",
    ],
)

POSE_IN_FRAME = _obj("foxglove.PoseInFrame", {"timestamp": TIME, "frame_id": STRING, "pose": POSE})

LINE_PRIMITIVE = _obj(
    "foxglove.LinePrimitive",
    {
        "type": {"type": "integer", "enum": [0, 1, 2]},  # LINE_STRIP, LINE_LOOP, LINE_LIST
        "pose": POSE,
        "thickness": NUMBER,
        "scale_invariant": BOOLEAN,
        "points": _array(POINT3),
        "color": COLOR,
        "colors": _array(COLOR),
        "indices": _array({"type": "integer", "minimum": 0}),
    },
)
CYLINDER_PRIMITIVE = _obj(
    "foxglove.CylinderPrimitive",
    {"pose": POSE, "size": VECTOR3, "bottom_scale": NUMBER, "top_scale": NUMBER, "color": COLOR},
)
TEXT_PRIMITIVE = _obj(
    "foxglove.TextPrimitive",
    {
        "pose": POSE,
        "billboard": BOOLEAN,
        "font_size": NUMBER,
        "scale_invariant": BOOLEAN,
        "color": COLOR,
        "text": STRING,
    },
)
_UNUSED_PRIMITIVE: Schema = {"type": "object"}
SCENE_ENTITY = _obj(
    "foxglove.SceneEntity",
    {
        "timestamp": TIME,
        "frame_id": STRING,
        "id": STRING,
        "lifetime": DURATION,
        "frame_locked": BOOLEAN,
        "metadata": _array(KEY_VALUE),
        "arrows": _array(_UNUSED_PRIMITIVE),
        "cubes": _array(_UNUSED_PRIMITIVE),
        "spheres": _array(_UNUSED_PRIMITIVE),
        "cylinders": _array(CYLINDER_PRIMITIVE),
        "lines": _array(LINE_PRIMITIVE),
        "triangles": _array(_UNUSED_PRIMITIVE),
        "texts": _array(TEXT_PRIMITIVE),
        "models": _array(_UNUSED_PRIMITIVE),
    },
)
SCENE_UPDATE = _obj(
    "foxglove.SceneUpdate",
    {
        "deletions": _array(
            _obj("foxglove.SceneEntityDeletion", {"timestamp": TIME, "type": INTEGER, "id": STRING})
        ),
        "entities": _array(SCENE_ENTITY),
    },
)

LINK_SNR = _obj(
    "tether.LinkSnr",
    {
        "timestamp": TIME,
        "snr_db": _array(NUMBER),
        "best_snr_db": NULLABLE_NUMBER,
        "best_station": {"type": "integer", "minimum": -1},
        "min_snr_db": NUMBER,
    },
)
LINK_STATE = _obj(
    "tether.LinkState",
    {
        "timestamp": TIME,
        "connected": BOOLEAN,
        "serving_station": {"type": "integer", "minimum": -1},
        "serving_name": STRING,
        "outage_s": {"type": "number", "minimum": 0},
        "s_m": NUMBER,
    },
)
LINK_OUTAGE = _obj(
    "tether.LinkOutage",
    {
        "timestamp": TIME,
        "start": TIME,
        "end": TIME,
        "start_s": NUMBER,
        "end_s": NUMBER,
        "duration_s": {"type": "number", "minimum": 0},
        "start_m": NUMBER,
        "length_m": {"type": "number", "minimum": 0},
        "at_start": BOOLEAN,
        "at_finish": BOOLEAN,
        "over_limit": BOOLEAN,
    },
)
PLAN = _obj(
    "tether.Plan",
    {
        "scenario": STRING,
        "method": STRING,
        "feasible": BOOLEAN,
        "length_m": NULLABLE_NUMBER,
        "longest_outage_m": NULLABLE_NUMBER,
        "max_disconnect_s": NUMBER,
        "min_reconnect_s": NUMBER,
        "speed_mps": NUMBER,
        "waypoints_m": _array(_array(NUMBER, 2)),
        "outages": _array(_obj(None, {"start_m": NUMBER, "length_m": NUMBER})),
        "grazing_m": _array(NUMBER),
        "plan_time_s": NUMBER,
        "reason": STRING,
        "stats": {"type": "object"},
    },
)
_OUTAGE_ROW = _obj(
    None,
    {
        "start_s": NUMBER,
        "end_s": NUMBER,
        "duration_s": NUMBER,
        "start_m": NUMBER,
        "length_m": NUMBER,
        "at_start": BOOLEAN,
        "at_finish": BOOLEAN,
        "over_limit": BOOLEAN,
    },
)
SUMMARY = _obj(
    "tether.Summary",
    {
        "scenario": STRING,
        "method": STRING,
        "airframe": STRING,
        "link_model": STRING,
        "seed": INTEGER,
        "feasible": BOOLEAN,
        "planned_length_m": NULLABLE_NUMBER,
        "flown_length_m": NUMBER,
        "flight_status": STRING,
        "flight_reason": STRING,
        "duration_s": NUMBER,
        "max_disconnect_s": NUMBER,
        "min_reconnect_s": NUMBER,
        "planned_longest_outage_s": NULLABLE_NUMBER,
        "flown_longest_outage_s": NUMBER,
        "flown_longest_outage_m": NUMBER,
        "time_over_limit_s": NUMBER,
        "planned_outages": _array(
            _obj(None, {"start_m": NUMBER, "length_m": NUMBER, "duration_s": NUMBER})
        ),
        "outages": _array(_OUTAGE_ROW),
        "handovers": {"type": "integer", "minimum": 0},
        "handover_events": _array(
            _obj(None, {"t_s": NUMBER, "s_m": NUMBER, "from": STRING, "to": STRING})
        ),
        "short_reconnects": _array(
            _obj(None, {"start_s": NUMBER, "duration_s": NUMBER, "start_m": NUMBER})
        ),
        "verdict": {"type": "string", "enum": ["pass", "fail"]},
        "reason": STRING,
    },
)

#: Topic -> schema, in the order channels are registered.
CHANNELS: dict[str, Schema] = {
    "/plan": PLAN,
    "/scene": SCENE_UPDATE,
    "/uav/fix": LOCATION_FIX,
    "/uav/pose": POSE_IN_FRAME,
    "/link/snr": LINK_SNR,
    "/link/state": LINK_STATE,
    "/link/outage": LINK_OUTAGE,
    "/summary": SUMMARY,
}
