"""Sliding-mode building blocks: sign-preserving powers, the boundary layer, the channel laws.

Every channel is a second-order system `xi_ddot = f + g u` with error `e = xi_d - xi`.
A channel law returns the wanted acceleration term `w` (so that `xi_ddot = xi_ddot_d + w`),
the sliding variable `s`, and `ds/de_dot` (the factor the adaptive laws need).
"""
from __future__ import annotations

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


NftTerms = tuple[float, float, float, float, float, float, float, float, float]


def nft_terms(g: ChannelGains) -> NftTerms:
    """The constants nft_channel needs, derived once from a channel's gains:
    (c1, c2, k, eps, delta, c1 mu1, c2 mu2, mu1 - 1, mu2 - 1), a plain tuple (fastest to unpack)."""
    return (g.c1, g.c2, g.k, g.eps, g.delta, g.c1 * g.mu1, g.c2 * g.mu2, g.mu1 - 1.0, g.mu2 - 1.0)


def nft_channel(e: float, e_dot: float, t: NftTerms) -> tuple[float, float, float]:
    """Nonsingular fast terminal law: (w, s, ds/de_dot) for s = e + c1 sig(e)^mu1 + c2 sig(e_dot)^mu2.

    Two powers a call (the hot path): with pe = |e|^(mu1-1) and pd = |e_dot|^(mu2-1),
    sig(e)^mu1 = e pe, sig(e_dot)^mu2 = e_dot pd, ds/de_dot = c2 mu2 pd, and the equivalent
    term sig(e_dot)^(2-mu2) (1 + c1 mu1 |e|^(mu1-1)) / (c2 mu2) = e_dot (1 + c1 mu1 pe) / (ds/de_dot),
    0 at e_dot = 0.
    """
    c1, c2, k, eps, delta, c1mu1, c2mu2, mu1m1, mu2m1 = t
    pe = abs(e) ** mu1m1
    pd = abs(e_dot) ** mu2m1
    s = e + c1 * (e * pe) + c2 * (e_dot * pd)
    ds = c2mu2 * pd
    r = s / delta
    w = ((e_dot * (1.0 + c1mu1 * pe) / ds if ds else 0.0)
         + k * s + eps * (1.0 if r > 1.0 else -1.0 if r < -1.0 else r))
    return w, s, ds


def linear_terms(g: ChannelGains) -> ChannelGains:
    """The constants linear_channel needs: the gains themselves."""
    return g


def linear_channel(e: float, e_dot: float, g: ChannelGains) -> tuple[float, float, float]:
    """Conventional linear sliding-mode law: (w, s, ds/de_dot) for s = e_dot + lambda e (lambda = c1)."""
    lam = g.c1
    s = e_dot + lam * e
    w = lam * e_dot + g.k * s + g.eps * sat(s / g.delta)
    return w, s, 1.0
