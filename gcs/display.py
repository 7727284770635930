"""Human-readable views of the ground station's telemetry (pure text formatting)."""

from __future__ import annotations

import math

from gcs.telemetry import Telemetry


def _vec(v, fmt: str = "{:+7.2f}") -> str:
    """A vector as space-separated fixed-width numbers."""
    return " ".join(fmt.format(x) for x in v)


def _global(lat_lon_alt: tuple[float, float, float]) -> str:
    lat, lon, alt = lat_lon_alt
    return f"lat {lat:.7f} lon {lon:.7f} alt {alt:.2f} m"


def _named(t: Telemetry, name: str, scale: float = 1.0, fmt: str = "{:6.2f}") -> str:
    """A NAMED_VALUE_FLOAT, scaled, or '-' if not received."""
    value = t.named.get(name)
    return fmt.format(value * scale) if value is not None else "-"


def watch_line(t: Telemetry) -> str:
    """One line: vehicle time, mode, armed, position NED, attitude deg, swing deg, estimates."""
    att = tuple(math.degrees(a) for a in t.attitude)
    return (
        f"t={t.time_boot:8.2f}s {t.mode or '?':<13} {'ARMED' if t.armed else 'disarmed':<8} "
        f"{t.landed_state:<9} NED[{_vec(t.position)}] m  rpy[{_vec(att, '{:+6.1f}')}] deg  "
        f"swing {_named(t, 'SWING_A', math.degrees(1.0), '{:+5.1f}')} "
        f"{_named(t, 'SWING_B', math.degrees(1.0), '{:+5.1f}')} deg  "
        f"T^ {_named(t, 'EST_T')} N  L^ {_named(t, 'EST_L', fmt='{:5.3f}')} m"
    )


def status_report(t: Telemetry) -> str:
    """A multi-line snapshot of everything known about the vehicle."""
    att = tuple(math.degrees(a) for a in t.attitude)
    lines = [
        f"vehicle time   {t.time_boot:.3f} s",
        f"mode           {t.mode or '?'} (custom_mode 0x{t.custom_mode:08x})",
        f"armed          {'yes' if t.armed else 'no'}; landed state {t.landed_state}; system status {t.system_status}",
        f"position NED   {_vec(t.position, '{:+.3f}')} m",
        f"velocity NED   {_vec(t.velocity, '{:+.3f}')} m/s",
        f"attitude       roll {att[0]:+.2f} pitch {att[1]:+.2f} yaw {att[2]:+.2f} deg",
        f"global         lat {t.global_position[0]:.7f} lon {t.global_position[1]:.7f} "
        f"alt {t.global_position[2]:.2f} m",
        f"home           {_global(t.home_global) if t.home_global else '-'}",
    ]
    for name in sorted(t.named):
        lines.append(f"{name:<14} {t.named[name]:.4f}")
    for severity, text in t.statustexts[-5:]:
        lines.append(f"statustext[{severity}] {text}")
    return "\n".join(lines)
