"""The generated PX4 parameter metadata: the schema's required fields and types, every parameter covered."""

import json
import subprocess
import sys

import pytest

from autopilot.param_binding import register_gains
from autopilot.params import INT32, ParamStore
from autopilot.params.metadata import metadata

#: MAVLink's component-metadata parameter schema (parameter.schema.json), with the top-level "uid" and
#: "scope" PX4's parameters.json carries and version 1 as PX4 writes it
ITEM_FIELDS = {
    "name": str,
    "type": str,
    "shortDesc": str,
    "longDesc": str,
    "units": str,
    "default": (int, float),
    "decimalPlaces": int,
    "min": (int, float),
    "max": (int, float),
    "increment": (int, float),
    "rebootRequired": bool,
    "group": str,
    "category": str,
    "volatile": bool,
    "values": list,
    "bitmask": list,
}
SCHEMA = {
    "type": "object",
    "required": ["version", "parameters"],
    "additionalProperties": False,
    "properties": {
        "version": {"type": "integer", "minimum": 1},
        "uid": {"type": "integer"},
        "scope": {"enum": ["Firmware", "VehicleGroup", "VehicleType", "Vehicle"]},
        "parameters": {
            "type": "array",
            "items": {
                "type": "object",
                "required": ["name", "type"],
                "additionalProperties": False,
                "properties": {
                    "name": {"type": "string", "pattern": r"^[\.\-a-zA-Z0-9_\{\}]{1,16}$"},
                    "type": {"enum": ["Uint8", "Int8", "Uint16", "Int16", "Uint32", "Int32", "Float"]},
                    "shortDesc": {"type": "string"},
                    "longDesc": {"type": "string"},
                    "units": {"type": "string"},
                    "default": {"type": "number"},
                    "decimalPlaces": {"type": "integer", "minimum": 0},
                    "min": {"type": "number"},
                    "max": {"type": "number"},
                    "increment": {"type": "number"},
                    "rebootRequired": {"type": "boolean"},
                    "group": {"type": "string"},
                    "category": {"type": "string"},
                    "volatile": {"type": "boolean"},
                    "values": {
                        "type": "array",
                        "items": {
                            "type": "object",
                            "properties": {"value": {"type": "number"}, "description": {"type": "string"}},
                        },
                    },
                    "bitmask": {"type": "array"},
                },
            },
        },
    },
}


def booted_store() -> ParamStore:
    store = ParamStore()
    register_gains(store)
    return store


def test_required_fields_and_types():
    doc = metadata()
    assert doc["version"] == 1 and doc["scope"] == "Firmware" and isinstance(doc["uid"], int)
    for p in doc["parameters"]:
        assert {"name", "type", "default", "min", "max", "shortDesc", "group"} <= set(p), p
        assert set(p) <= set(ITEM_FIELDS), p
        for key, value in p.items():
            assert isinstance(value, ITEM_FIELDS[key]), (p["name"], key)
        assert p["type"] in ("Float", "Int32") and p["min"] <= p["default"] <= p["max"]
        for v in p.get("values", []):
            assert set(v) == {"value", "description"} and isinstance(v["value"], int)


def test_validates_against_the_schema():
    jsonschema = pytest.importorskip("jsonschema")
    jsonschema.validate(metadata(), SCHEMA)


def test_covers_every_declared_parameter_as_declared():
    store = booted_store()
    params = metadata(store)["parameters"]
    assert [p["name"] for p in params] == store.names()  # every one, in wire order
    for p in params:
        d = store.definition(p["name"])
        assert p["type"] == ("Int32" if d.type == INT32 else "Float")
        assert (p["default"], p["min"], p["max"]) == (d.default, d.min, d.max)
        assert p["shortDesc"] == d.description and p.get("units", "") == d.unit
        assert {v["value"]: v["description"] for v in p.get("values", [])} == d.values
    assert next(p for p in params if p["name"] == "GF_ACTION")["values"][-1] == {"value": 5, "description": "land"}


def test_the_uid_follows_the_content():
    store = booted_store()
    assert metadata(store)["uid"] == metadata(booted_store())["uid"]
    smaller = ParamStore()
    assert metadata(smaller)["uid"] != metadata(store)["uid"]


def test_command_line_writes_the_file(tmp_path):
    out = tmp_path / "parameters.json"
    subprocess.run([sys.executable, "-m", "autopilot.params.metadata", "--out", str(out)], check=True)
    assert json.loads(out.read_text()) == metadata()
