"""Gain tables keyed by MAVLink parameter name (uppercase, at most 16 characters), and the
declarations (unit, range, meaning) of the sliding-mode channel gains."""

from __future__ import annotations

from autopilot.control.sliding import ChannelGains
from common.param_def import ParamDef, real_param

#: suffix of each ChannelGains field for the terminal (nft) and linear channel laws
NFT_FIELDS = {"C1": "c1", "C2": "c2", "K": "k", "EPS": "eps", "MU1": "mu1", "MU2": "mu2", "DELTA": "delta"}
LINEAR_FIELDS = {"LAM": "c1", "K": "k", "EPS": "eps", "DELTA": "delta"}

#: (lo, hi, description) of each channel field; every range keeps the law well defined:
#: the terminal exponents in (1, 2) (nonsingular and finite-time), positive weights (zero would
#: make ds/de_dot or the surface degenerate), delta > 0 (s / delta)
_CHANNEL_FIELD = {
    "C1": (1e-3, 100.0, "weight of the error power term c1"),
    "C2": (1e-3, 100.0, "weight of the error-rate power term c2"),
    "LAM": (1e-3, 100.0, "surface slope lambda of s = e_dot + lambda e"),
    "K": (0.0, 1000.0, "exponential reaching gain k"),
    "EPS": (0.0, 100.0, "constant (switching) reaching gain eps"),
    "MU1": (1.01, 1.99, "error exponent mu1, 1 < mu1 < 2"),
    "MU2": (1.01, 1.99, "error-rate exponent mu2, 1 < mu2 < 2"),
    "DELTA": (1e-4, 10.0, "boundary-layer width on s (sat(s / delta))"),
}
_FIELD_UNIT = {"C1": "", "C2": "", "LAM": "1/s", "K": "1/s", "MU1": "", "MU2": ""}


def channel_params(prefix: str, fields: dict[str, str], what: str, unit: str, **values: float) -> tuple[ParamDef, ...]:
    """Declarations of one channel's gains; `what` names the channel, `unit` its error's unit (m, rad)."""
    out = []
    for suffix, field in fields.items():
        lo, hi, meaning = _CHANNEL_FIELD[suffix]
        u = _FIELD_UNIT.get(suffix, f"{unit}/s^2" if suffix == "EPS" else unit)
        out.append(real_param(f"{prefix}_{suffix}", float(values[field]), lo, hi, u, f"{what}: {meaning}"))
    return tuple(out)


def channel_gains(gains: dict[str, float], prefix: str, fields: dict[str, str]) -> ChannelGains:
    """The ChannelGains of channel `prefix` read from a parameter-name table."""
    values = {"c1": 0.0, "c2": 1.0, "k": 0.0, "eps": 0.0, "mu1": 1.0, "mu2": 1.0, "delta": 1.0}
    for suffix, field in fields.items():
        values[field] = float(gains[f"{prefix}_{suffix}"])
    if values["delta"] <= 0.0:
        raise ValueError(f"{prefix}_DELTA must be > 0")
    return ChannelGains(**values)


def defaults_of(params: tuple[ParamDef, ...]) -> dict[str, float]:
    """The default of each declared gain, by name."""
    return {d.name: float(d.default) for d in params}


def merged(defaults: dict[str, float], overrides: dict[str, float] | None) -> dict[str, float]:
    """defaults updated by overrides; unknown keys or non-finite values raise ValueError."""
    out = dict(defaults)
    for key, value in (overrides or {}).items():
        name = key.upper()
        if name not in out:
            raise ValueError(f"unknown gain {key!r}; known: {', '.join(sorted(out))}")
        value = float(value)
        if value != value or value in (float("inf"), float("-inf")):
            raise ValueError(f"gain {name} must be finite, got {value}")
        out[name] = value
    return out
