"""Reference shaping: a smooth join from where the shaped path is to the reference (docs/adaptive_law.md).

The shaped path is the reference plus an offset h(t) that decays to zero. Whenever the
reference jumps (a new set point, the first step, a trajectory that does not continue the
previous reference), a new offset segment is planned from the discrepancy at that instant
(position, velocity, acceleration, jerk of the shaped path minus the reference's) to zero,
where it arrives with zero rate, acceleration and jerk: per axis the seventh-order polynomial
`h(s) = (1 - s)^4 Q(s)`, `s = tau / T` in [0, 1] (one T horizontally, one vertically), `Q`
cubic and fixed by the four start conditions (the factor `(1 - s)^4` gives the four end
conditions). T comes from the largest horizontal and vertical offset, the speed mismatch and
the acceleration limits, so on a move from rest the offset's acceleration (hence the load's
extra swing) stays below `atan(a_xy / g)`. A set point is a constant reference; so a step
becomes a rest-to-rest move.

Dual form (`common.numeric`): floats or arrays over vehicles; the reference is shared.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Final

from common.numeric import anywhere, clamp, maximum, minimum, select, sqrt, zeros_like

DUAL_FORM = True

#: a reference jumps where it moves by more than JUMP_M (m) beyond what its velocity explains over
#: HOLD_S (s): a set point that changes, not a trajectory streamed as setpoints the autopilot holds
JUMP_M: Final = 1e-3
HOLD_S: Final = 0.5
JUMP_V: Final = 0.05  #: m/s, likewise for the velocity
#: 1/s: rate at which a replaced held setpoint's acceleration gives way to the new one's; what a stream's
#: jerk does not explain is blended at BLEND_SPAN / its setpoint interval (a time constant of three of
#: them), between BLEND_MIN and BLEND_RATE
BLEND_RATE: Final = 20.0
BLEND_SPAN: Final = 0.33
BLEND_MIN: Final = 2.0
#: rad/s: bandwidth of the critically damped blend of a replaced setpoint's position and velocity
POS_BLEND_RATE: Final = 10.0
#: a held acceleration replaced by the next one of a stream (at most JERK_SPAN_S s later, by at most MAX_JERK m/s^3
#: over the time it was held, summed over the axes) gives the stream's jerk, carried on for at most HOLD_S
JERK_SPAN_S: Final = 0.5
MAX_JERK: Final = 10.0
GAP_GAIN: Final = 0.25  #: the stream's setpoint interval follows each one measured by this fraction (arrival jitter)
#: peak of d2/ds2 of the rest-to-rest segment 35 s^4 - 84 s^5 + 70 s^6 - 20 s^7 (at s = 0.276)
PEAK_ACC_FACTOR: Final = 7.5132


Axis5 = tuple[float, float, float, float, float]


@dataclass(frozen=True, slots=True)
class ShaperGains:
    """Acceleration limits of the shaped path (m/s^2): horizontal, vertical, and of a join onto a
    moving reference; its shortest segment (s)."""

    acc_xy: float
    acc_z: float
    t_min: float
    acc_join: float


class AxisSegment:
    """One axis of the current offset segment: the coefficients c0..c7 of h(s), m."""

    __slots__ = ("c0", "c1", "c2", "c3", "c4", "c5", "c6", "c7")

    def __init__(self, like: float) -> None:
        z = zeros_like(like)
        self.c0, self.c1, self.c2, self.c3, self.c4, self.c5, self.c6, self.c7 = z, z, z, z, z, z, z, z


class ShaperState:
    """The offset segment (three axes), its time tau and durations T, Tz (s), the reference last
        given (position m, velocity m/s), the shaped path last given (p, v, a, j per axis); the position
        and acceleration last given as they came, how long (s) the position has been held, whether the
        acceleration was (1.0), and the blended part of the acceleration (m/s^2); how long (s) the given
        acceleration has been held, whether that time runs from a replaced held one (1.0, a setpoint
        interval; 2.0: and the stream's interval is known), the jerk (m/s^3) carried on from the last two,
        the blend's rate (1/s) and the stream's setpoint interval (s); the velocity last given (m/s), whether the
    last step's result repeats while the same reference is given (`still`, 1.0), whether `shape` returned it
    without computing it (`reused`, 1.0), and that result (`out`)."""

    __slots__ = (
        "ax",
        "ay",
        "az",
        "tau",
        "T",
        "Tz",
        "ref_p",
        "ref_v",
        "ref_a",
        "last",
        "started",
        "given_p",
        "given_a",
        "held",
        "a_held",
        "acc_r",
        "pos_r",
        "vel_r",
        "a_age",
        "paced",
        "jerk",
        "blend_rate",
        "gap",
        "given_v",
        "still",
        "reused",
        "out",
    )

    def __init__(self, like: float) -> None:
        z = zeros_like(like)
        self.ax, self.ay, self.az = AxisSegment(like), AxisSegment(like), AxisSegment(like)
        self.tau = z
        self.T = z + 1.0
        self.Tz = z + 1.0
        self.ref_p = (z, z, z)
        self.ref_v = (z, z, z)
        self.ref_a = (z, z, z)
        self.last = ((z, z, z, z), (z, z, z, z), (z, z, z, z))
        self.started = z
        self.given_p = (z, z, z)
        self.given_a = (z, z, z)
        self.held = z
        self.a_held = z
        self.acc_r = (z, z, z)
        self.pos_r = (z, z, z)
        self.vel_r = (z, z, z)
        self.a_age = z
        self.paced = z
        self.jerk = (z, z, z)
        self.blend_rate = z + BLEND_RATE
        self.gap = z
        self.given_v = (z, z, z)
        self.still = z
        self.reused = z
        a5 = (z, z, z, z, z)
        self.out: tuple[tuple[Axis5, Axis5, Axis5], tuple[Axis5, Axis5, Axis5]] = ((a5, a5, a5), (a5, a5, a5))


def _plan(seg: AxisSegment, replan: bool, p0: float, v0: float, a0: float, j0: float, p1: float, T: float) -> None:
    """Where `replan` holds, the offset segment from (p0 - p1, v0, a0, j0) to rest at zero in T seconds."""
    h0, h1, h2, h3 = p0 - p1, v0 * T, 0.5 * a0 * T * T, j0 * T * T * T / 6.0  # the offset at s = 0
    b0 = h0
    b1 = h1 + 4.0 * b0
    b2 = h2 + 4.0 * b1 - 6.0 * b0
    b3 = h3 + 4.0 * b2 - 6.0 * b1 + 4.0 * b0
    # h = (1 - s)^4 (b0 + b1 s + b2 s^2 + b3 s^3), (1 - s)^4 = 1 - 4 s + 6 s^2 - 4 s^3 + s^4
    c = (
        b0,
        b1 - 4.0 * b0,
        b2 - 4.0 * b1 + 6.0 * b0,
        b3 - 4.0 * b2 + 6.0 * b1 - 4.0 * b0,
        -4.0 * b3 + 6.0 * b2 - 4.0 * b1 + b0,
        6.0 * b3 - 4.0 * b2 + b1,
        -4.0 * b3 + b2,
        b3,
    )
    seg.c0 = select(replan, c[0], seg.c0)
    seg.c1 = select(replan, c[1], seg.c1)
    seg.c2 = select(replan, c[2], seg.c2)
    seg.c3 = select(replan, c[3], seg.c3)
    seg.c4 = select(replan, c[4], seg.c4)
    seg.c5 = select(replan, c[5], seg.c5)
    seg.c6 = select(replan, c[6], seg.c6)
    seg.c7 = select(replan, c[7], seg.c7)


def _evaluate(seg: AxisSegment, s: float, T: float) -> tuple[float, float, float, float, float]:
    """Offset (m), its rate, acceleration, jerk and snap (m/s^k) at s = tau / T."""
    c0, c1, c2, c3, c4, c5, c6, c7 = seg.c0, seg.c1, seg.c2, seg.c3, seg.c4, seg.c5, seg.c6, seg.c7
    h = c0 + s * (c1 + s * (c2 + s * (c3 + s * (c4 + s * (c5 + s * (c6 + s * c7))))))
    d1 = c1 + s * (2.0 * c2 + s * (3.0 * c3 + s * (4.0 * c4 + s * (5.0 * c5 + s * (6.0 * c6 + s * 7.0 * c7)))))
    d2 = 2.0 * c2 + s * (6.0 * c3 + s * (12.0 * c4 + s * (20.0 * c5 + s * (30.0 * c6 + s * 42.0 * c7))))
    d3 = 6.0 * c3 + s * (24.0 * c4 + s * (60.0 * c5 + s * (120.0 * c6 + s * 210.0 * c7)))
    d4 = 24.0 * c4 + s * (120.0 * c5 + s * (360.0 * c6 + s * 840.0 * c7))
    it = select(s < 1.0, 1.0 / T, 0.0)  # at rest once the segment ends
    return select(s < 1.0, h, 0.0), d1 * it, d2 * it * it, d3 * it * it * it, d4 * it * it * it * it


def shape(
    g: ShaperGains,
    st: ShaperState,
    pos: tuple[float, float, float],
    vel: tuple[float, float, float],
    acc: tuple[float, float, float],
    start: tuple[float, float, float],
    dt: float,
) -> tuple[tuple[Axis5, Axis5, Axis5], tuple[Axis5, Axis5, Axis5]]:
    """One step: the shaped path and its offset from the reference, per axis (p, v, a, j, snap),
    m and m/s^k; the reference's jerk and snap are taken as zero.

    The reference (pos m, vel m/s, acc m/s^2) jumps where it does not continue the last one
    (`pos` farther from `ref_p + ref_v dt` than JUMP_M plus HOLD_S of its speed, or `vel` from
    `ref_v` than JUMP_V plus HOLD_S of its acceleration); the first step starts from `start` at rest.

    In a steady hold (`still`: the last step held the same reference with nothing of it left to blend, no
    jerk carried, the offset segment over) a step gives the last step's result again and advances only the
    segment's and the held acceleration's clocks, which no longer enter the result: given the same
    reference again, that result is returned without computing it (`reused`), the same numbers.
    """
    gp, gv, ga = st.given_p, st.given_v, st.given_a
    moving = (st.still < 0.5) | (pos[0] != gp[0]) | (pos[1] != gp[1]) | (pos[2] != gp[2])
    moving = moving | (vel[0] != gv[0]) | (vel[1] != gv[1]) | (vel[2] != gv[2])
    moving = moving | (acc[0] != ga[0]) | (acc[1] != ga[1]) | (acc[2] != ga[2])
    if anywhere(moving):  # (a vehicle still where another moves: its full step gives the same numbers)
        st.reused = zeros_like(st.still)
        return _step(g, st, pos, vel, acc, start, dt)
    st.tau = st.tau + dt
    st.a_age = st.a_age + dt
    st.reused = zeros_like(st.still) + 1.0
    return st.out


def _step(
    g: ShaperGains,
    st: ShaperState,
    pos: tuple[float, float, float],
    vel: tuple[float, float, float],
    acc: tuple[float, float, float],
    start: tuple[float, float, float],
    dt: float,
) -> tuple[tuple[Axis5, Axis5, Axis5], tuple[Axis5, Axis5, Axis5]]:
    """`shape`'s step computed in full; it sets `still` for the next."""
    first = st.started < 0.5
    held_before, gv, bp0, bv0, r0, vel_in = st.held, st.given_v, st.pos_r, st.vel_r, st.acc_r, vel
    st.given_v = vel
    # a setpoint held between the updates of a stream is carried on along its own velocity and
    # acceleration (at most HOLD_S): the held steps otherwise reach the tilt as a 20 Hz jolt that
    # shakes the rotors, and their lag loses thrust the force observer reads as load
    gp = st.given_p
    same = (pos[0] == gp[0]) & (pos[1] == gp[1]) & (pos[2] == gp[2])
    th = select(same & (st.started > 0.5), minimum(st.held + dt, HOLD_S), 0.0)
    # where a held acceleration is replaced (a held setpoint, or one the autopilot extrapolates), the
    # old one is blended into the new one at BLEND_RATE (a trajectory given every step is never held)
    ga, r = st.given_a, st.acc_r
    a_step = abs(acc[0] - ga[0]) + abs(acc[1] - ga[1]) + abs(acc[2] - ga[2])
    renewed = (st.a_held > 0.5) & (a_step > 0.0)
    st.a_held = select((a_step <= 0.0) & (st.started > 0.5), 1.0, 0.0)
    # sparse setpoints of a trajectory hold each acceleration as a staircase, whose steps jolt the tilt
    # (and lose thrust to the rotors' lag, read as load): a replaced held acceleration's change over the
    # stream's setpoint interval (the times each was held, when the one before was replaced too, smoothed
    # at GAP_GAIN: their arrivals jitter, the sender's own period less) is the trajectory's jerk, carried
    # on from the new one until the next (HOLD_S at most); only what it missed is blended, slower the
    # sparser they come
    jo = st.jerk
    age_in = st.a_age + dt  # s the old acceleration has been held by now
    tj_old = minimum(age_in, HOLD_S)
    gap = select(st.paced > 1.5, st.gap + GAP_GAIN * (age_in - st.gap), age_in)
    j_new = ((acc[0] - ga[0]) / gap, (acc[1] - ga[1]) / gap, (acc[2] - ga[2]) / gap)
    paced = renewed & (st.paced > 0.5) & (age_in <= JERK_SPAN_S)
    paced = paced & (abs(j_new[0]) + abs(j_new[1]) + abs(j_new[2]) <= MAX_JERK)
    held_a = (a_step <= 0.0) & (st.started > 0.5)
    jk = (
        select(held_a, jo[0], select(paced, j_new[0], 0.0)),
        select(held_a, jo[1], select(paced, j_new[1], 0.0)),
        select(held_a, jo[2], select(paced, j_new[2], 0.0)),
    )
    a_age = select(held_a, age_in, 0.0)
    st.paced = select(held_a, st.paced, select(paced, 2.0, select(renewed, 1.0, 0.0)))
    st.gap = select(paced, gap, st.gap)
    # the old acceleration as carried on to now, less the new one: the step the blend takes out
    a_old = (ga[0] + jo[0] * tj_old, ga[1] + jo[1] * tj_old, ga[2] + jo[2] * tj_old)
    # (a step the stream does not explain, at BLEND_RATE)
    rate = select(renewed, select(paced, clamp(BLEND_SPAN / gap, BLEND_MIN, BLEND_RATE), BLEND_RATE), st.blend_rate)
    st.blend_rate = rate
    keep = 1.0 - rate * dt
    r = (
        r[0] * keep + select(renewed, a_old[0] - acc[0], 0.0),
        r[1] * keep + select(renewed, a_old[1] - acc[1], 0.0),
        r[2] * keep + select(renewed, a_old[2] - acc[2], 0.0),
    )
    st.held, st.given_p, st.given_a, st.acc_r = th, pos, acc, r
    acc_given = acc
    acc = (acc[0] + r[0], acc[1] + r[1], acc[2] + r[2])
    pos = (
        pos[0] + th * (vel[0] + 0.5 * th * acc_given[0]),
        pos[1] + th * (vel[1] + 0.5 * th * acc_given[1]),
        pos[2] + th * (vel[2] + 0.5 * th * acc_given[2]),
    )
    vel = (vel[0] + th * acc_given[0], vel[1] + th * acc_given[1], vel[2] + th * acc_given[2])
    # the jerk's part: tj s of it, then its acceleration held for the rest of a_age
    tj = minimum(a_age, HOLD_S)
    rest = a_age - tj
    kp = tj * (tj * tj / 6.0 + 0.5 * tj * rest + 0.5 * rest * rest)
    kv = tj * (a_age - 0.5 * tj)
    pos_nj, vel_nj = pos, vel
    pos = (pos[0] + jk[0] * kp, pos[1] + jk[1] * kp, pos[2] + jk[2] * kp)
    vel = (vel[0] + jk[0] * kv, vel[1] + jk[1] * kv, vel[2] + jk[2] * kv)
    acc = (acc[0] + jk[0] * tj, acc[1] + jk[1] * tj, acc[2] + jk[2] * tj)
    rp, rv = st.ref_p, st.ref_v
    # a trajectory streamed as held setpoints moves in steps its velocity explains (up to HOLD_S of it)
    moved = abs(pos[0] - rp[0] - rv[0] * dt) + abs(pos[1] - rp[1] - rv[1] * dt) + abs(pos[2] - rp[2] - rv[2] * dt)
    sped = abs(vel[0] - rv[0]) + abs(vel[1] - rv[1]) + abs(vel[2] - rv[2])
    ra = st.ref_a
    acc_l1 = maximum(abs(acc[0]) + abs(acc[1]) + abs(acc[2]), abs(ra[0]) + abs(ra[1]) + abs(ra[2]))
    jump = (moved > JUMP_M + HOLD_S * (abs(vel[0]) + abs(vel[1]) + abs(vel[2]))) | (
        sped > JUMP_V + HOLD_S * acc_l1
    )  # or a velocity step its acceleration does not explain (a trajectory that stops dead)
    replan = first | jump
    # a jump is planned from the reference as given: nothing of the held one is blended in, no jerk carried
    acc = (select(jump, acc_given[0], acc[0]), select(jump, acc_given[1], acc[1]), select(jump, acc_given[2], acc[2]))
    pos = (select(jump, pos_nj[0], pos[0]), select(jump, pos_nj[1], pos[1]), select(jump, pos_nj[2], pos[2]))
    vel = (select(jump, vel_nj[0], vel[0]), select(jump, vel_nj[1], vel[1]), select(jump, vel_nj[2], vel[2]))
    st.acc_r = (select(jump, 0.0, r[0]), select(jump, 0.0, r[1]), select(jump, 0.0, r[2]))
    st.jerk = (select(jump, 0.0, jk[0]), select(jump, 0.0, jk[1]), select(jump, 0.0, jk[2]))
    st.paced = select(jump, 0.0, st.paced)
    st.a_age = a_age
    # ...and its position and velocity steps too (setpoints computed at irregular trajectory times step
    # back and forth), through a critically damped decay at POS_BLEND_RATE so the blend's rate is its velocity
    steady = select(jump, 0.0, 1.0) > 0.5  # no jump (a float compared: compiled, a bool's would be generic)
    inject = renewed & steady
    w = POS_BLEND_RATE
    pos_e, vel_e = pos, vel
    bpx, bvx = _blend(bp0[0], bv0[0], inject, jump, rp[0] + rv[0] * dt - pos[0], rv[0] + a_old[0] * dt - vel[0], w, dt)
    bpy, bvy = _blend(bp0[1], bv0[1], inject, jump, rp[1] + rv[1] * dt - pos[1], rv[1] + a_old[1] * dt - vel[1], w, dt)
    bpz, bvz = _blend(bp0[2], bv0[2], inject, jump, rp[2] + rv[2] * dt - pos[2], rv[2] + a_old[2] * dt - vel[2], w, dt)
    st.pos_r = (bpx, bpy, bpz)
    st.vel_r = (bvx, bvy, bvz)
    pos = (pos[0] + bpx, pos[1] + bpy, pos[2] + bpz)
    vel = (vel[0] + bvx, vel[1] + bvy, vel[2] + bvz)
    (px, vx, ax, jx), (py, vy, ay, jy), (pz, vz, az, jz) = st.last
    zero = zeros_like(px + pos[0])
    if anywhere(first):  # the first step starts from `start` at rest
        px, py, pz = (
            select(first, start[0] + zero, px),
            select(first, start[1] + zero, py),
            select(first, start[2] + zero, pz),
        )
        vx, vy, vz = select(first, zero, vx), select(first, zero, vy), select(first, zero, vz)
        ax, ay, az = select(first, zero, ax), select(first, zero, ay), select(first, zero, az)
        jx, jy, jz = select(first, zero, jx), select(first, zero, jy), select(first, zero, jz)
    if anywhere(replan):  # a new offset segment where the reference jumped (or on the first step)
        # the discrepancy the new offset segment starts from
        ox, oy, oz = px - pos[0], py - pos[1], pz - pos[2]
        wx, wy, wz = vx - vel[0], vy - vel[1], vz - vel[2]
        dxy = maximum(abs(ox), abs(oy))
        speed = maximum(abs(wx), abs(wy))
        # the distance to cover includes the stopping distance of the speed mismatch
        # onto a moving reference the join may accelerate harder (acc_join): it should be on it soon
        moving = (abs(vel[0]) + abs(vel[1]) + abs(vel[2]) + abs(acc[0]) + abs(acc[1]) + abs(acc[2])) > 0.0
        a_xy = select(moving, maximum(g.acc_join, g.acc_xy), g.acc_xy)
        a_z = select(moving, maximum(g.acc_join, g.acc_z), g.acc_z)
        T = maximum(maximum(g.t_min, sqrt(PEAK_ACC_FACTOR * (dxy + speed * speed / a_xy) / a_xy)), 2.0 * speed / a_xy)
        Tz = maximum(maximum(g.t_min, sqrt(PEAK_ACC_FACTOR * (abs(oz) + wz * wz / a_z) / a_z)), 2.0 * abs(wz) / a_z)
        _plan(st.ax, replan, ox, wx, ax - acc[0], jx, 0.0, T)
        _plan(st.ay, replan, oy, wy, ay - acc[1], jy, 0.0, T)
        _plan(st.az, replan, oz, wz, az - acc[2], jz, 0.0, Tz)
        st.T = select(replan, T, st.T)
        st.Tz = select(replan, Tz, st.Tz)
    st.tau = select(replan, zero, st.tau) + dt
    s = clamp(st.tau / st.T, 0.0, 1.0)
    sz = clamp(st.tau / st.Tz, 0.0, 1.0)
    hx, hy, hz = _evaluate(st.ax, s, st.T), _evaluate(st.ay, s, st.T), _evaluate(st.az, sz, st.Tz)
    out = (
        (pos[0] + hx[0], vel[0] + hx[1], acc[0] + hx[2], hx[3], hx[4]),
        (pos[1] + hy[0], vel[1] + hy[1], acc[1] + hy[2], hy[3], hy[4]),
        (pos[2] + hz[0], vel[2] + hz[1], acc[2] + hz[2], hz[3], hz[4]),
    )
    ox_, oy_, oz_ = out
    st.last = ((ox_[0], ox_[1], ox_[2], ox_[3]), (oy_[0], oy_[1], oy_[2], oy_[3]), (oz_[0], oz_[1], oz_[2], oz_[3]))
    st.ref_p, st.ref_v, st.ref_a = pos_e, vel_e, acc
    st.started = zero + 1.0
    # still: this step held the same reference as the last (the same position held HOLD_S, its acceleration
    # held HOLD_S too, the same velocity), with no jump, no jerk carried, nothing left to blend (the blended
    # acceleration, position and velocity 0 before the step) and the offset segment over on every axis.
    # Then the step left every quantity its result depends on as it found it (those blends come out +0.0),
    # and the clocks it advanced (tau, a_age) enter no more: the same reference gives the same result again
    held = held_a & (th >= HOLD_S) & (held_before >= HOLD_S) & (a_age >= HOLD_S) & (s >= 1.0) & (sz >= 1.0)
    held = held & (vel_in[0] == gv[0]) & (vel_in[1] == gv[1]) & (vel_in[2] == gv[2])
    held = held & (jo[0] == 0.0) & (jo[1] == 0.0) & (jo[2] == 0.0)
    held = held & (r0[0] == 0.0) & (r0[1] == 0.0) & (r0[2] == 0.0)
    held = held & (bp0[0] == 0.0) & (bp0[1] == 0.0) & (bp0[2] == 0.0)
    held = held & (bv0[0] == 0.0) & (bv0[1] == 0.0) & (bv0[2] == 0.0)
    st.still = select(held & steady, 1.0, 0.0) + zero
    result = (out, (hx, hy, hz))
    st.out = result
    return result


def _blend(
    p: float, v: float, inject: bool, jump: bool, dp: float, dv: float, w: float, dt: float
) -> tuple[float, float]:
    """One axis of the critically damped blend of replaced setpoints (position m, velocity m/s): dp and dv
    added where inject holds, one step at rate w (rad/s), both cleared where the reference jumped."""
    pi = p + select(inject, dp, 0.0)
    vi = v + select(inject, dv, 0.0)
    vi = vi - (w * w * pi + 2.0 * w * vi) * dt
    pi = pi + vi * dt
    return select(jump, 0.0, pi), select(jump, 0.0, vi)
