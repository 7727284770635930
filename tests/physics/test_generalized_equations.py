"""The Cartesian plant agrees with the generalized (alpha, beta, L) equations of docs/model.md section 5.

An earlier transcription wrote the load-force terms as `+ n.F_d'/m`, `+ e_alpha.F_d'/(m L cos b)` and
`+ e_beta.F_d'/(m L)` with F_d' the force on the load. Newton's law gives the opposite sign:
d = p - p_l, so a force on the load enters d_ddot as -F/m. The terms below carry the sign that
follows from d = L n, as docs/model.md section 5 writes them ("The load-force sign").
"""

from __future__ import annotations

import random
from math import cos, sin, tan

from sitl.physics import Plant, PlantParams
from sitl.physics.dynamics import Dynamics, drag


def _dot(a, b) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def test_cartesian_accelerations_match_generalized_equations_on_random_taut_states() -> None:
    rng = random.Random(7)
    p = PlantParams(quad_K2=0.0, K1=0.05, K2=0.3)  # load drag on, so its terms are checked too
    plant = Plant(p, model="euler", ground=False)
    dyn: Dynamics = plant._dyn
    worst = 0.0
    for _ in range(100):
        a, b = rng.uniform(-1.2, 1.2), rng.uniform(-1.2, 1.2)
        length = rng.uniform(p.L0 + 0.01, 1.3)
        ldot = rng.uniform(-0.5 * p.k * (length - p.L0) / p.c, 2.0)  # keeps the tension positive
        da, db = rng.uniform(-3, 3), rng.uniform(-3, 3)
        euler = (rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), rng.uniform(-3, 3))
        plant.reset(
            pos=(rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(0, 9)),
            vel=(rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(-3, 3)),
            euler=euler,
            swing=(a, b),
            swing_rates=(da, db),
            cable_length=length,
            cable_rate=ldot,
        )
        u1 = rng.uniform(5.0, 40.0)
        dyn.rotor_cmd, dyn.thrust, dyn.torque = None, u1, (0.0, 0.0, 0.0)
        k = dyn.deriv(0.0, plant.y)
        cart = tuple(k[3 + i] - k[9 + i] for i in range(3))  # d_ddot from the Cartesian plant

        F = tuple(u1 * c for c in dyn.thrust_direction(plant.y))
        Fl = tuple(drag(plant.load_vel[i], p.K0, p.K1, p.K2) for i in range(3))  # drag force on the load
        T = plant.tension
        assert T > 0.0
        ca, sa, cb, sb = cos(a), sin(a), cos(b), sin(b)
        n = (sa * cb, sb, ca * cb)
        e_a = (ca, 0.0, -sa)
        e_b = (-sa * sb, cb, -ca * sb)
        M, m, L = p.M, p.m, length
        l_dd = _dot(n, F) / M + L * (db * db + da * da * cb * cb) - T * (1 / m + 1 / M) - _dot(n, Fl) / m
        a_dd = _dot(e_a, F) / (M * L * cb) - 2 * ldot * da / L + 2 * da * db * tan(b) - _dot(e_a, Fl) / (m * L * cb)
        b_dd = _dot(e_b, F) / (M * L) - 2 * ldot * db / L - da * da * sb * cb - _dot(e_b, Fl) / (m * L)

        # rebuild d_ddot from (L, alpha, beta) and their derivatives: d = L n(alpha, beta)
        n_a = (ca * cb, 0.0, -sa * cb)
        n_b = e_b
        n_aa = (-sa * cb, 0.0, -ca * cb)
        n_ab = (-ca * sb, 0.0, sa * sb)
        n_bb = (-sa * cb, -sb, -ca * cb)
        gen = tuple(
            l_dd * n[i]
            + 2 * ldot * (da * n_a[i] + db * n_b[i])
            + L * (a_dd * n_a[i] + b_dd * n_b[i] + da * da * n_aa[i] + 2 * da * db * n_ab[i] + db * db * n_bb[i])
            for i in range(3)
        )
        worst = max(worst, max(abs(x - y) for x, y in zip(cart, gen)))
    assert worst < 1e-9
