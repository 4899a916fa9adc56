"""The JSON schemas of the MCAP topics (docs/logs.md): foxglove.LocationFix as Foxglove publishes
it, navbench.PositionErrors, navbench.ErrorStates and each aiding sensor's raw topic."""

from __future__ import annotations

import numpy as np

from navbench.models.error_state import STATE_NAMES
from navbench.sensors.aiding import LogTopic

_TIME = {
    "type": "object",
    "title": "time",
    "properties": {
        "sec": {"type": "integer", "minimum": 0},
        "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999},
    },
    "required": ["sec", "nsec"],
}
_NUM = {"type": ["number", "null"]}  # null where the value is not finite

# foxglove.LocationFix as Foxglove publishes it (schemas/jsonschema/LocationFix.json), less
# its optional metadata field.
LOCATION_FIX = {
    "title": "foxglove.LocationFix",
    "description": "A navigation satellite fix for any Global Navigation Satellite System",
    "type": "object",
    "properties": {
        "timestamp": _TIME,
        "frame_id": {"type": "string"},
        "latitude": {"type": "number", "description": "Latitude in degrees"},
        "longitude": {"type": "number", "description": "Longitude in degrees"},
        "altitude": {"type": "number", "description": "Altitude in meters"},
        "position_covariance": {
            "type": "array",
            "items": {"type": "number"},
            "minItems": 9,
            "maxItems": 9,
            "description": "ENU covariance (m^2), row-major",
        },
        "position_covariance_type": {
            "title": "foxglove.PositionCovarianceType",
            "oneOf": [
                {"title": "UNKNOWN", "const": 0},
                {"title": "APPROXIMATED", "const": 1},
                {"title": "DIAGONAL_KNOWN", "const": 2},
                {"title": "KNOWN", "const": 3},
            ],
        },
        "heading": {"type": "number", "description": "Heading (yaw angle), in radians, measured clockwise from north"},
        "velocity": {
            "title": "foxglove.Vector3",
            "type": "object",
            "properties": {"x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}},
            "required": ["x", "y", "z"],
            "description": "Velocity in local ENU frame in m/s",
        },
        "color": {
            "title": "foxglove.Color",
            "type": "object",
            "properties": {c: {"type": "number"} for c in "rgba"},
            "required": list("rgba"),
        },
    },
    "required": [
        "timestamp",
        "frame_id",
        "latitude",
        "longitude",
        "altitude",
        "position_covariance",
        "position_covariance_type",
    ],
}

POSITION_ERROR_KEYS = (
    "north_m",
    "east_m",
    "position_m",
    "north_3sigma_m",
    "east_3sigma_m",
    "position_3sigma_m",
    "nees",
)
POSITION_ERRORS = {
    "title": "navbench.PositionErrors",
    "description": "Position errors (estimate minus truth) with 3-sigma bounds from the fused covariance; "
    "position_3sigma_m = 3 sqrt(sigma_N^2 + sigma_E^2); NEES of the 7 navigation states",
    "type": "object",
    "properties": {"timestamp": _TIME, "t_s": {"type": "number"}, **{k: _NUM for k in POSITION_ERROR_KEYS}},
    "required": ["timestamp", "t_s", *POSITION_ERROR_KEYS],
    "additionalProperties": False,
}

_STATE = {
    "type": "object",
    "properties": {"estimate": _NUM, "sigma": _NUM, "truth": _NUM},
    "required": ["estimate", "sigma"],
    "additionalProperties": False,
}


def error_states_schema(truth_names) -> dict:
    """The JSON schema of /error_states; the states of truth_names require their true value."""
    props = {}
    for name in STATE_NAMES:
        state = dict(_STATE)
        if name in truth_names:
            state["required"] = ["estimate", "sigma", "truth"]
        props[name] = state
    return {
        "title": "navbench.ErrorStates",
        "description": "The 17 error states (docs/series.md): fed-back estimate, its 1-sigma, "
        "and the true value where known",
        "type": "object",
        "properties": {"timestamp": _TIME, "t_s": {"type": "number"}, **props},
        "required": ["timestamp", "t_s", *STATE_NAMES],
        "additionalProperties": False,
    }


def raw_schema(raw: LogTopic) -> dict:
    """The JSON schema of a sensor's raw topic (navbench.sensors.aiding.LogTopic)."""
    props = {}
    for name, values, *_ in raw.fields:
        if isinstance(values, tuple):
            props[name] = {
                "type": "array",
                "items": {"type": "string"},
                "minItems": len(values),
                "maxItems": len(values),
            }
        elif np.ndim(values) == 2:
            props[name] = {
                "type": "array",
                "items": _NUM,
                "minItems": np.shape(values)[1],
                "maxItems": np.shape(values)[1],
            }
        else:
            props[name] = _NUM
    return {
        "title": raw.title,
        "description": raw.description,
        "type": "object",
        "properties": {"timestamp": _TIME, "t_s": {"type": "number"}, "arrival_s": {"type": "number"}, **props},
        "required": ["timestamp", "t_s", "arrival_s", *props],
        "additionalProperties": False,
    }
