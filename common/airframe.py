"""The vehicle as both the flight controller and the simulator know it: mass, inertia,
geometry, rotor constants (the mixer is `common.allocation`), and the declared payload.

What only the simulated world knows (the true load, cable damping, drag, friction, motor lag)
is `sitl.physics.PlantParams`, built on these. SI units; body axes FLU.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import sqrt

GRAVITY = 9.81  #: m/s^2


@dataclass(frozen=True, slots=True)
class Airframe:
    """A quad-X airframe; defaults are the paper's Table 1."""

    M: float = 2.0  #: quadrotor mass, kg
    Ixx: float = 0.0211  #: inertia about body x, kg m^2
    Iyy: float = 0.0211  #: inertia about body y, kg m^2
    Izz: float = 0.0366  #: inertia about body z, kg m^2
    J_rp: float = 1.29e-4  #: rotor + motor inertia, kg m^2
    c_T: float = 1.10e-5  #: rotor thrust coefficient, N/(rad/s)^2
    c_M: float = 1.12e-7  #: rotor drag-torque coefficient, N m/(rad/s)^2
    d: float = 0.225  #: arm length (centre to rotor), m
    w_max: float = 1200.0  #: rotor speed limit, rad/s
    gear_height: float = 0.15  #: centre-of-mass height when standing on the ground, m
    g: float = GRAVITY  #: gravity, m/s^2

    @property
    def max_thrust(self) -> float:
        """Collective thrust with every rotor at w_max, 4 c_T w_max^2, N."""
        return 4.0 * self.c_T * self.w_max**2

    def hover_speed(self, carried_mass: float) -> float:
        """Rotor speed that carries M + carried_mass, sqrt((M + m) g / (4 c_T)), rad/s."""
        return sqrt((self.M + carried_mass) * self.g / (4.0 * self.c_T))


@dataclass(frozen=True, slots=True)
class Payload:
    """The load and cable as declared (nominal values; the simulator's truth may differ)."""

    m: float = 0.5  #: load mass, kg; 0 means no load attached
    L0: float = 0.6  #: unstretched cable length, m
    #: cable stiffness, N/m. The paper's Table 1 prints 12 N/m, but 16 N/m reproduces every
    #: "actual value" it reports (static length L0 + m g / k = 0.9066 m against 0.9064 m in its
    #: Table 6), so 16 is the default.
    k: float = 16.0


DEFAULT_AIRFRAME = Airframe()
DEFAULT_PAYLOAD = Payload()


@dataclass(frozen=True, slots=True)
class VehicleModel:
    """What a flight controller is told about its vehicle: the airframe and the declared payload."""

    airframe: Airframe = DEFAULT_AIRFRAME
    payload: Payload = DEFAULT_PAYLOAD
