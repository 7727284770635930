"""Physical parameters of the quadrotor, the elastic cable and the load."""
from __future__ import annotations

from dataclasses import dataclass
from math import sqrt


@dataclass(frozen=True, slots=True)
class PlantParams:
    """Plant parameters in SI units; defaults are the paper's Table 1 except `k`."""

    M: float = 2.0  #: quadrotor mass, kg
    m: float = 0.5  #: load mass, kg; 0 means no load attached
    L0: float = 0.6  #: unstretched cable length, m
    #: cable stiffness, N/m. Table 1 prints 12 N/m, but 16 N/m reproduces every "actual
    #: value" the paper reports (static length L0 + m g / k = 0.9066 m vs 0.9064 m in Table 6),
    #: so 16 is the default; pass k=12.0 for Table 1's value.
    k: float = 16.0
    c: float = 6.0  #: cable damping, N s/m
    g: float = 9.81  #: gravity, m/s^2
    Ixx: float = 0.0211  #: inertia about body x, kg m^2
    Iyy: float = 0.0211  #: inertia about body y, kg m^2
    Izz: float = 0.0366  #: inertia about body z, kg m^2
    J_rp: float = 1.29e-4  #: rotor + motor inertia, kg m^2
    c_T: float = 1.10e-5  #: rotor thrust coefficient, N/(rad/s)^2
    c_M: float = 1.12e-7  #: rotor drag-torque coefficient, N m/(rad/s)^2
    d: float = 0.225  #: arm length (centre to rotor), m
    w_max: float = 1200.0  #: rotor speed limit, rad/s (max thrust 2.6 (M + m) g)
    tau_motor: float = 0.02  #: first-order motor time constant (rigid-body model), s
    K0: float = 0.0  #: load Coulomb-like drag, N (0: keeps the ODE smooth at v = 0)
    K1: float = 0.0  #: load linear drag, N s/m
    K2: float = 0.012  #: load quadratic drag, kg/m (force K2/2 v^2 per axis; ~0.01 m^2 bluff body)
    quad_K1: float = 0.0  #: quadrotor linear drag, N s/m
    quad_K2: float = 0.06  #: quadrotor quadratic drag, kg/m (force quad_K2/2 v^2 per axis; ~0.05 m^2 frame)
    gear_height: float = 0.15  #: quadrotor centre-of-mass height when standing on the ground, m
    friction: float = 0.6  #: ground friction coefficient (quadrotor and load), dimensionless

    @property
    def has_load(self) -> bool:
        """True when a load hangs on the cable (m > 0)."""
        return self.m > 0.0

    @property
    def static_length(self) -> float:
        """Cable length with the load hanging at rest, L0 + m g / k, m."""
        return self.L0 + self.m * self.g / self.k

    @property
    def max_thrust(self) -> float:
        """Collective thrust with every rotor at w_max, 4 c_T w_max^2, N."""
        return 4.0 * self.c_T * self.w_max ** 2

    @property
    def hover_speed(self) -> float:
        """Rotor speed that carries quadrotor and load, sqrt((M + m) g / (4 c_T)), rad/s."""
        return sqrt((self.M + self.m) * self.g / (4.0 * self.c_T))
