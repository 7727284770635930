"""The figures of a flight from its tlog alone: PNGs and an index.html (`python -m gcs report LOG [--out DIR]`).

Position vs the autopilot's reference and the offboard set points, attitude, swing angles, cable
force and length estimates vs the simulator's truth, kinetic energy; world ENU, SI units, degrees for
angles, vehicle time in s. Mode changes are marked on every time plot.
"""

from __future__ import annotations

import argparse
import html
import math
import sys
from pathlib import Path

import matplotlib
import matplotlib.pyplot as plt
import numpy as np

from common.airframe import DEFAULT_AIRFRAME, DEFAULT_PAYLOAD
from gcs.commands import command_name
from gcs.flight_log import FlightLog, read_tlog

matplotlib.use("Agg")  # files only; pyplot picks its backend at the first figure, so after its import is in time

FIGURES = ("position", "path", "attitude", "swing", "cable", "energy")  #: PNG names, in page order


def _modes(ax, log: FlightLog) -> None:
    """Dotted vertical lines at mode changes, labelled at the top."""
    for t, mode, armed in log.modes:
        ax.axvline(t, color="0.6", lw=0.7, ls=":")
        ax.text(
            t,
            1.0,
            f" {mode}{'' if armed else ' (disarmed)'}",
            transform=ax.get_xaxis_transform(),
            rotation=90,
            va="top",
            ha="left",
            fontsize=6,
            color="0.4",
        )


def _time_figure(log: FlightLog, rows: int, title: str):
    fig, axes = plt.subplots(rows, 1, figsize=(10, 2.4 * rows), sharex=True, squeeze=False)
    axes = axes[:, 0]
    for ax in axes:
        _modes(ax, log)
        ax.grid(alpha=0.3)
    axes[0].set_title(title)
    axes[-1].set_xlabel("vehicle time (s)")
    return fig, axes


def _position(log: FlightLog):
    fig, axes = _time_figure(log, 3, "Position vs reference (world ENU)")
    for k, (ax, name) in enumerate(zip(axes, "xyz")):
        ax.plot(log.truth_pos.t, log.truth_pos.v[:, k], lw=1.0, label="truth (simulator)")
        if len(log.pos):
            ax.plot(log.pos.t, log.pos.v[:, k], lw=0.8, ls="--", label="reported (autopilot)")
        if len(log.references):
            ax.plot(log.references.t, log.references.v[:, k], lw=0.8, ls=":", label="reference (autopilot)")
        if len(log.setpoints):
            ax.plot(log.setpoints.t, log.setpoints.v[:, k], ".", ms=1.5, label="offboard setpoint")
        ax.set_ylabel(f"{name} (m)")
    axes[0].legend(loc="lower right", fontsize=7)
    return fig


def _path(log: FlightLog):
    fig = plt.figure(figsize=(7, 6))
    ax = fig.add_subplot(projection="3d")
    p = log.truth_pos.v
    ax.plot(p[:, 0], p[:, 1], p[:, 2], lw=1.0, label="quadrotor")
    load = log.load_pos()
    if len(load):
        ax.plot(load.v[:, 0], load.v[:, 1], load.v[:, 2], lw=0.6, alpha=0.7, label="load")
    if len(log.setpoints):
        s = log.setpoints.v
        ax.plot(s[:, 0], s[:, 1], s[:, 2], ".", ms=1.0, label="offboard setpoint")
    ax.set_xlabel("x east (m)")
    ax.set_ylabel("y north (m)")
    ax.set_zlabel("z up (m)")
    ax.set_title("Path (world ENU)")
    ax.legend(fontsize=7)
    return fig


def _attitude(log: FlightLog):
    fig, axes = _time_figure(log, 3, "Attitude (Z-Y-X Euler, FLU body in ENU)")
    for k, (ax, name) in enumerate(zip(axes, ("roll phi", "pitch theta", "yaw psi"))):
        ax.plot(log.truth_euler.t, np.degrees(log.truth_euler.v[:, k]), lw=1.0, label="truth (simulator)")
        if len(log.euler):
            ax.plot(log.euler.t, np.degrees(log.euler.v[:, k]), lw=0.8, ls="--", label="reported (autopilot)")
        ax.set_ylabel(f"{name} (deg)")
    axes[0].legend(loc="lower right", fontsize=7)
    return fig


def _swing(log: FlightLog):
    fig, axes = _time_figure(log, 2, "Swing angles of the cable")
    for k, (ax, name) in enumerate(zip(axes, ("alpha", "beta"))):
        ax.plot(log.swing.t, np.degrees(log.swing.v[:, k]), lw=1.0)
        ax.set_ylabel(f"{name} (deg)")
    return fig


def _cable(log: FlightLog):
    fig, axes = _time_figure(log, 2, "Cable force and length: estimate vs truth")
    for k, (ax, name) in enumerate(zip(axes, ("tension (N)", "length (m)"))):
        truth_col = 1 if k == 0 else 0  # cable: (length, tension); estimates: (tension, length)
        if len(log.cable):
            ax.plot(log.cable.t, log.cable.v[:, truth_col], lw=1.0, label="truth (CABLE_T / CABLE_L)")
        if len(log.estimates):
            ax.plot(log.estimates.t, log.estimates.v[:, k], lw=1.0, ls="--", label="estimate (EST_T / EST_L)")
        ax.set_ylabel(name)
    axes[0].legend(loc="lower right", fontsize=7)
    return fig


def _energy(log: FlightLog, mass: float, load_mass: float):
    fig, axes = _time_figure(log, 1, f"Kinetic energy (M = {mass:g} kg, m = {load_mass:g} kg)")
    ke = log.kinetic_energy(mass, load_mass)
    for k, name in enumerate(("quadrotor", "load", "total")):
        axes[0].plot(ke.t, ke.v[:, k], lw=1.0, label=name)
    axes[0].set_ylabel("energy (J)")
    axes[0].legend(loc="upper right", fontsize=7)
    return fig


def _facts(log: FlightLog, path: Path) -> list[tuple[str, str]]:
    t = log.truth_pos.t
    span = f"{t[0]:.1f} to {t[-1]:.1f} s" if len(t) else "no simulator frames"
    sw = np.degrees(np.max(np.abs(log.swing.v), axis=0)) if len(log.swing) else (math.nan, math.nan)
    return [
        ("tlog", str(path)),
        (
            "records",
            f"{log.records} ({log.bad_bytes} bad bytes, {'cut short at the end' if log.truncated else 'complete'})",
        ),
        ("simulated time", span),
        ("modes", " &rarr; ".join(html.escape(m) for _t, m, _a in log.modes) or "none"),
        ("max swing alpha, beta", f"{sw[0]:.1f}, {sw[1]:.1f} deg"),
        ("commands received", str(len(log.commands))),
        ("offboard setpoints received", str(len(log.setpoints))),
    ]


def _index(log: FlightLog, path: Path, images: list[str]) -> str:
    facts = "\n".join(f"<tr><th>{k}</th><td>{v}</td></tr>" for k, v in _facts(log, path))
    cmds = "\n".join(
        f"<li>{t:.2f} s {command_name(cmd)} ({', '.join(f'{x:g}' for x in params)})</li>"
        for t, cmd, params in log.commands
    )
    texts = "\n".join(f"<li>{t:.2f} s [{sev}] {html.escape(text)}</li>" for t, sev, text in log.statustexts)
    imgs = "\n".join(f'<h2>{name}</h2>\n<img src="{name}.png" alt="{name}">' for name in images)
    return f"""<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>Flight report: {html.escape(path.name)}</title>
<style>body{{font-family:sans-serif;max-width:1050px;margin:auto}} img{{max-width:100%}}
th{{text-align:left;padding-right:1em}}</style></head>
<body><h1>Flight report: {html.escape(path.name)}</h1>
<p>World ENU (x east, y north, z up), SI units, angles in degrees, vehicle time in seconds. Dotted lines:
the first autopilot HEARTBEAT in a new mode (heartbeats are 1 Hz, so a mark can trail the change by up to 1 s).</p>
<table>
{facts}
</table>
{imgs}
<h2>Commands received</h2>
<ul>
{cmds}
</ul>
<h2>Status texts</h2>
<ul>
{texts}
</ul>
</body></html>
"""


def write_report(log: FlightLog, tlog_path: Path, out: Path, mass: float, load_mass: float) -> list[Path]:
    """Write the PNGs and index.html of a read flight log into out; returns the files written."""
    out.mkdir(parents=True, exist_ok=True)
    makers = {
        "position": lambda: _position(log),
        "path": lambda: _path(log),
        "attitude": lambda: _attitude(log),
        "swing": lambda: _swing(log),
        "cable": lambda: _cable(log),
        "energy": lambda: _energy(log, mass, load_mass),
    }
    written = []
    for name in FIGURES:
        fig = makers[name]()
        fig.tight_layout()
        fig.savefig(out / f"{name}.png", dpi=110)
        plt.close(fig)
        written.append(out / f"{name}.png")
    index = out / "index.html"
    index.write_text(_index(log, tlog_path, list(FIGURES)))
    written.append(index)
    return written


def main(argv: list[str] | None = None) -> int:
    """`report LOG [--out DIR] [--mass M] [--load-mass m]`: write the report; 1 on an unreadable log."""
    p = argparse.ArgumentParser(prog="python -m gcs report", description=__doc__)
    p.add_argument("log", type=Path, help="the autopilot's .tlog")
    p.add_argument(
        "--out", type=Path, default=None, help="folder for the PNGs and index.html (default: LOG's name + _report)"
    )
    p.add_argument(
        "--mass",
        type=float,
        default=DEFAULT_AIRFRAME.M,
        help=f"quadrotor mass for the kinetic energy, kg (default {DEFAULT_AIRFRAME.M})",
    )
    p.add_argument(
        "--load-mass",
        type=float,
        default=DEFAULT_PAYLOAD.m,
        help=f"load mass for the kinetic energy, kg (default {DEFAULT_PAYLOAD.m})",
    )
    args = p.parse_args(argv)
    try:
        log = read_tlog(args.log)
    except OSError as exc:
        print(f"error: cannot read {args.log}: {exc.strerror or exc}", file=sys.stderr)
        return 1
    if len(log.truth_pos) == 0:
        print(
            f"error: {args.log}: no simulator frames (LOCAL_POSITION_NED from component 51) in "
            f"{log.records} records; is it an autopilot tlog?",
            file=sys.stderr,
        )
        return 1
    out = args.out or args.log.with_name(args.log.stem + "_report")
    write_report(log, args.log, out, args.mass, args.load_mass)
    print(out / "index.html")
    return 0


if __name__ == "__main__":
    sys.exit(main())
