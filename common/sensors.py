"""What the vehicle's sensors report to the flight controller, in the internal frames.

World x east, y north, z up (ENU); body x forward, y left, z up (FLU); Z-Y-X Euler angles.
"""

from __future__ import annotations

from dataclasses import dataclass

Vec3 = tuple[float, float, float]


@dataclass(slots=True)
class Measurement:
    """What the autopilot's sensors give, world ENU / body FLU, SI units."""

    t: float  #: s
    pos: Vec3  #: quadrotor position, m
    vel: Vec3  #: quadrotor velocity, m/s
    euler: Vec3  #: (phi, theta, psi), rad
    rates: Vec3  #: body angular rates (p, q, r) about FLU axes, rad/s (a gyro's reading)
    swing: tuple[float, float] | None  #: cable angles (alpha, beta), rad; None without a load sensor


@dataclass(frozen=True, slots=True)
class SensorErrors:
    """White noise (1 sigma) and a pure delay on what the flight controller measures, SI units.

    `TYPICAL` holds values of common sensors on a small quadrotor (docs/physics.md, "Sensor realism"):
    position and velocity from an RTK GNSS fused by an EKF (PX4's EKF2 output: ~1 cm, ~2 cm/s, a 20 ms
    lag of the output predictor behind the IMU), attitude and gyro rates from a MEMS IMU (0.2 deg after
    the attitude filter, a 0.015 rad/s gyro like EKF2_GYR_NOISE, 4 ms of filtering), the swing angles
    from a cable-angle encoder or a downward camera (0.5 deg, 20 ms: a 50 Hz vision pipeline or a
    filtered magnetic encoder). `IDEAL` is the paper's: exact and immediate."""

    pos_noise: float = 0.0  #: m
    vel_noise: float = 0.0  #: m/s
    att_noise: float = 0.0  #: rad, on each Euler angle
    rate_noise: float = 0.0  #: rad/s, on each body rate
    swing_noise: float = 0.0  #: rad, on each swing angle
    pos_delay: float = 0.0  #: s, position and velocity
    att_delay: float = 0.0  #: s, attitude and body rates
    swing_delay: float = 0.0  #: s, swing angles

    @property
    def ideal(self) -> bool:
        """True when nothing is added: the measurement is the plant's state."""
        return not any(getattr(self, f) for f in self.__slots__)


IDEAL_SENSORS = SensorErrors()
TYPICAL_SENSORS = SensorErrors(
    pos_noise=0.01,
    vel_noise=0.02,
    att_noise=0.0035,
    rate_noise=0.015,
    swing_noise=0.0087,
    pos_delay=0.02,
    att_delay=0.004,
    swing_delay=0.02,
)
#: sensor sets by name (qspse campaign --sensors)
SENSOR_SETS = {"ideal": IDEAL_SENSORS, "typical": TYPICAL_SENSORS}
