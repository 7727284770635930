"""Parameter values on the wire: PARAM_VALUE / PARAM_SET carry every value in a float32.

PX4 convention ("bytewise", MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE, what MAVProxy's
mavparm and MAVSDK expect from a non-ArduPilot autopilot): an integer parameter's bytes are
reinterpreted as a float32, not converted. REAL32 values are plain floats.

API: ``to_wire(value, param_type) -> float`` and ``from_wire(f, param_type) -> int | float``
for MAV_PARAM_TYPE INT8..INT32, UINT8..UINT32 and REAL32; ``float32(x)`` rounds to float32.
"""

from __future__ import annotations

import struct

from pymavlink.dialects.v20 import common as mav

_INT_FORMATS = {
    mav.MAV_PARAM_TYPE_UINT8: "<Bxxx",
    mav.MAV_PARAM_TYPE_INT8: "<bxxx",
    mav.MAV_PARAM_TYPE_UINT16: "<Hxx",
    mav.MAV_PARAM_TYPE_INT16: "<hxx",
    mav.MAV_PARAM_TYPE_UINT32: "<I",
    mav.MAV_PARAM_TYPE_INT32: "<i",
}
INT_TYPES = frozenset(_INT_FORMATS)
REAL32 = mav.MAV_PARAM_TYPE_REAL32
INT32 = mav.MAV_PARAM_TYPE_INT32


def float32(x: float) -> float:
    """x rounded to the nearest float32."""
    return struct.unpack("<f", struct.pack("<f", x))[0]


def to_wire(value: float, param_type: int) -> float:
    """The float32 field value for a parameter value of MAV_PARAM_TYPE param_type."""
    if param_type in _INT_FORMATS:
        return struct.unpack("<f", struct.pack(_INT_FORMATS[param_type], int(value)))[0]
    if param_type == REAL32:
        return float32(value)
    raise ValueError(f"unsupported MAV_PARAM_TYPE {param_type}")


def from_wire(f: float, param_type: int) -> float:
    """Parameter value from the float32 field of a message declaring MAV_PARAM_TYPE param_type."""
    if param_type in _INT_FORMATS:
        return struct.unpack(_INT_FORMATS[param_type], struct.pack("<f", f))[0]
    if param_type == REAL32:
        return float(f)
    raise ValueError(f"unsupported MAV_PARAM_TYPE {param_type}")
