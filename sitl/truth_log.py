"""Ground-truth CSV log of a simulator run (world ENU, body FLU, SI units), flushed row by row."""

from __future__ import annotations

from typing import TextIO

COLUMNS = (
    "t",
    "x",
    "y",
    "z",
    "vx",
    "vy",
    "vz",
    "phi",
    "theta",
    "psi",
    "p",
    "q",
    "r",
    "alpha",
    "beta",
    "load_x",
    "load_y",
    "load_z",
    "load_vx",
    "load_vy",
    "load_vz",
    "cable_length",
    "tension",
    "ke_quad",
    "ke_load",
    "ke_total",
    "w1",
    "w2",
    "w3",
    "w4",
    "armed",
)
_NO_SWING = (float("nan"), float("nan"))  #: swing columns without a load


class TruthLog:
    """Writes one CSV row of the plant's state per call (t s, m, m/s, rad, rad/s, N, J, rad/s)."""

    def __init__(self, stream: TextIO) -> None:
        self._out = stream
        self._out.write(",".join(COLUMNS) + "\n")
        self._out.flush()

    def write(self, t: float, plant, armed: bool) -> None:
        """Append the state of a `sitl.physics.Plant` at simulated time t (s)."""
        values = (
            t,
            *plant.pos,
            *plant.vel,
            *plant.euler,
            *plant.body_rates,
            *(plant.swing or _NO_SWING),
            *plant.load_pos,
            *plant.load_vel,
            plant.cable_length,
            plant.tension,
            *plant.kinetic_energy,
            *plant.rotor_speeds,
        )
        self._out.write(",".join(f"{float(v):.9g}" for v in values) + f",{int(armed)}\n")
        self._out.flush()

    def close(self) -> None:
        """Close the underlying file."""
        self._out.close()
