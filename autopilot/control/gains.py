"""Gain tables keyed by MAVLink parameter name (uppercase, at most 16 characters)."""
from __future__ import annotations

from autopilot.control.sliding import ChannelGains

#: suffix of each ChannelGains field for the terminal (nft) and linear channel laws
NFT_FIELDS = {"C1": "c1", "C2": "c2", "K": "k", "EPS": "eps", "MU1": "mu1", "MU2": "mu2", "DELTA": "delta"}
LINEAR_FIELDS = {"LAM": "c1", "K": "k", "EPS": "eps", "DELTA": "delta"}


def channel_table(prefix: str, fields: dict[str, str], **values: float) -> dict[str, float]:
    """Parameter-name table of one channel, e.g. channel_table('NFT_XY', NFT_FIELDS, c1=0.2, ...)."""
    return {f"{prefix}_{suffix}": float(values[field]) for suffix, field in fields.items()}


def channel_gains(gains: dict[str, float], prefix: str, fields: dict[str, str]) -> ChannelGains:
    """The ChannelGains of channel `prefix` read from a parameter-name table."""
    values = {"c1": 0.0, "c2": 1.0, "k": 0.0, "eps": 0.0, "mu1": 1.0, "mu2": 1.0, "delta": 1.0}
    for suffix, field in fields.items():
        values[field] = float(gains[f"{prefix}_{suffix}"])
    if values["delta"] <= 0.0:
        raise ValueError(f"{prefix}_DELTA must be > 0")
    return ChannelGains(**values)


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
