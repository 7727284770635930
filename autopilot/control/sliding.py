"""Sliding-mode building blocks: sign-preserving powers, the boundary layer, the channel laws.

Every channel is a second-order system `xi_ddot = f + g u` with error `e = xi_d - xi`.
A channel law returns the wanted acceleration term `w` (so that `xi_ddot = xi_ddot_d + w`),
the sliding variable `s`, and `ds/de_dot` (the factor the adaptive laws need).
"""
from __future__ import annotations

from math import pow
from typing import NamedTuple


def sig(x: float, a: float) -> float:
    """Sign-preserving power |x|^a sgn(x); safe for negative x and fractional a."""
    if x >= 0.0:
        return x ** a
    return -((-x) ** a)


def sat(x: float) -> float:
    """Saturation: x clipped to [-1, 1] (the boundary-layer replacement of sgn)."""
    if x > 1.0:
        return 1.0
    if x < -1.0:
        return -1.0
    return x


def clip(x: float, limit: float) -> float:
    """x clipped to [-limit, limit]."""
    if x > limit:
        return limit
    if x < -limit:
        return -limit
    return x


class ChannelGains(NamedTuple):
    """Gains of one sliding-mode channel (Table 2 of the paper for NFTSMC)."""

    c1: float  #: weight of the error power term (NFTSMC) or lambda (linear SMC)
    c2: float  #: weight of the error-rate power term (NFTSMC only)
    k: float  #: exponential reaching gain, 1/s
    eps: float  #: constant reaching gain (switching term), channel units/s^2
    mu1: float  #: error exponent, 1 < mu1 < mu2 < 2
    mu2: float  #: error-rate exponent
    delta: float  #: boundary-layer width on s


class ChannelLaw:
    """One channel's sliding-mode law, its constants derived once from the channel's gains."""

    __slots__ = ()

    def evaluate(self, e: float, e_dot: float) -> tuple[float, float, float]:
        """(w, s, ds/de_dot) for the error e and its rate e_dot (channel units)."""
        raise NotImplementedError


class NftChannel(ChannelLaw):
    """Nonsingular fast terminal law: s = e + c1 sig(e)^mu1 + c2 sig(e_dot)^mu2.

    Two powers an evaluation (the hot path): with pe = |e|^(mu1-1) and pd = |e_dot|^(mu2-1),
    sig(e)^mu1 = e pe, sig(e_dot)^mu2 = e_dot pd, ds/de_dot = c2 mu2 pd, and the equivalent
    term sig(e_dot)^(2-mu2) (1 + c1 mu1 |e|^(mu1-1)) / (c2 mu2) = e_dot (1 + c1 mu1 pe) / (ds/de_dot),
    0 at e_dot = 0.
    """

    __slots__ = ("terms",)

    def __init__(self, g: ChannelGains) -> None:
        #: (c1, c2, k, eps, delta, c1 mu1, c2 mu2, mu1 - 1, mu2 - 1): a plain tuple, fastest to unpack
        self.terms: tuple[float, float, float, float, float, float, float, float, float] = (
            g.c1, g.c2, g.k, g.eps, g.delta, g.c1 * g.mu1, g.c2 * g.mu2, g.mu1 - 1.0, g.mu2 - 1.0)

    def evaluate(self, e: float, e_dot: float) -> tuple[float, float, float]:
        """(w, s, ds/de_dot) of the terminal surface."""
        c1, c2, k, eps, delta, c1mu1, c2mu2, mu1m1, mu2m1 = self.terms
        # math.pow, not **: the same C pow for a non-negative base, and typed float (compiled natively)
        pe = pow(abs(e), mu1m1)
        pd = pow(abs(e_dot), mu2m1)
        s = e + c1 * (e * pe) + c2 * (e_dot * pd)
        ds = c2mu2 * pd
        r = s / delta
        w = ((e_dot * (1.0 + c1mu1 * pe) / ds if ds else 0.0)
             + k * s + eps * (1.0 if r > 1.0 else -1.0 if r < -1.0 else r))
        return w, s, ds


class LinearChannel(ChannelLaw):
    """Conventional linear sliding-mode law: s = e_dot + lambda e (lambda = c1), ds/de_dot = 1."""

    __slots__ = ("terms",)

    def __init__(self, g: ChannelGains) -> None:
        #: (lambda, k, eps, delta)
        self.terms: tuple[float, float, float, float] = (g.c1, g.k, g.eps, g.delta)

    def evaluate(self, e: float, e_dot: float) -> tuple[float, float, float]:
        """(w, s, 1) of the linear surface."""
        lam, k, eps, delta = self.terms
        s = e_dot + lam * e
        return lam * e_dot + k * s + eps * sat(s / delta), s, 1.0
