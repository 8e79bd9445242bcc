r"""The supremum of a history whose one oscillation is far faster than the rest.

A layer whose branches relax 1e8 or more times slower than it oscillates,
loaded from near rest by gravity, swings about a static deflection that
creeps from :math:`mg/k_0` to :math:`mg/k_\infty` over the relaxation times,
while the swing decays as slowly: its largest penetration comes after ~1e12
periods, which no walk of the event search reaches (§4 of the guarantees: a
``RuntimeError`` after 400000 grid points, > 60 CPU-s).

Written as :math:`y(t) = S(t) + A e^{-\beta t}\cos(\omega t - \varphi)`, the
slow part :math:`S` (the limit, the real terms and the non-oscillating
pairs) and the one oscillating pair of amplitude :math:`A =
\sqrt{P^2 + Q^2/\omega^2}`, every value is bounded by the envelope
:math:`U(t) = S(t) + A e^{-\beta t}`, and the peaks of the swing touch it:
where :math:`\omega` exceeds every other rate (and :math:`\beta`) by
:math:`\rho \ge 10^8`, the largest peak is :math:`\max U` to a relative
:math:`O(\rho^{-2})`, below round-off.  :math:`U` varies on the slow scales
only, so that its maximum is found on a logarithmic grid and polished as a
root of :math:`U'`; the time reported is that of the nearest peak of the
swing, :math:`(\varphi + 2\pi n)/\omega`.
"""

from __future__ import annotations

import numpy as np

__all__ = ["envelope_sup"]

#: least ratio of the oscillation frequency to every other rate of the history
RATIO = 1e8
#: points of the logarithmic grid of the envelope
GRID = 4000


def _split(s):
    """(rows with one oscillating pair far faster than the rest, the column
    of that pair) of the ExpSum ``s``."""
    N = s.n
    col = np.zeros(N, dtype=int)
    if not s.beta.shape[1]:
        return np.zeros(N, dtype=bool), col
    live = (s.P != 0) | (s.Q != 0)
    osc = (s.w2 > 0) & live
    one = osc.sum(axis=1) == 1
    col = np.argmax(osc, axis=1)
    rows = np.arange(N)
    om = np.sqrt(np.where(one, s.w2[rows, col], 0.0))
    slow = np.abs(s.beta) * live
    slow = np.where(live & ~osc, np.abs(s.beta) + np.sqrt(np.abs(s.w2)), slow)
    fast = slow.max(axis=1)
    if s.mu.shape[1]:
        fast = np.maximum(fast, np.max(np.where(s.a != 0, np.abs(s.mu), 0.0), axis=1))
    rate = np.where(s.c1 != 0, np.inf, fast)
    ok = one & (om > 0) & (rate > 0) & (om >= RATIO * rate) & np.isfinite(om)
    return ok, col


def envelope_sup(s, t):
    r"""For each case of the ExpSum ``s``, the supremum over ``t' >= t`` (shape
    (N,)) where it is settled by the envelope of the module notes: returns
    ``(ok, sup, t_sup)``, ``ok`` False (and nan) where the history has no
    oscillation that much faster than the rest, or its envelope no maximum
    before its limit (approached from below: not settled here)."""
    return _extreme(s, t, 1.0)


def envelope_positive(s, t, tol):
    r"""Cases (mask) of the ExpSum ``s`` that stay above ``tol`` (N,) for every
    ``t' >= t``, proven by the lower envelope :math:`S - A e^{-\beta t}`, below
    every value (its minimum on the slow scales, with a margin of ``tol``).
    The penetration of the layer of the module notes returns towards zero once
    per period, above it by the creep of its static deflection: no crossing."""
    ok, low, _ = _extreme(s, t, -1.0)
    with np.errstate(invalid="ignore"):
        return ok & (-low > 2.0 * np.asarray(tol, dtype=float))


def _extreme(s, t, sign):
    """(ok, extreme value, its time) of ``sign * (S + sign A e^{-beta t})``:
    the envelope's maximum (sign 1) or minus the lower envelope's minimum."""
    from .expsum import ExpSum
    N = s.n
    ok, col = _split(s)
    sup, tsup = np.full(N, np.nan), np.full(N, np.nan)
    idx = np.flatnonzero(ok)
    if not idx.size:
        return ok, sup, tsup
    s = s.take(idx)
    c = col[idx]
    r = np.arange(idx.size)
    P, Q, w2, beta = s.P[r, c], s.Q[r, c], s.w2[r, c], s.beta[r, c]
    om = np.sqrt(w2)
    amp = np.hypot(P, Q / om)
    keep = np.arange(s.beta.shape[1])[None, :] != c[:, None]
    # U = S + amp exp(-beta t): S with the pair replaced by a real term
    U = ExpSum(sign * s.c0, sign * s.c1, np.concatenate([s.mu, -beta[:, None]], axis=1),
               np.concatenate([sign * s.a, amp[:, None]], axis=1), s.beta,
               s.w2, sign * np.where(keep, s.P, 0.0), sign * np.where(keep, s.Q, 0.0))
    dU = U.derivative()
    t0 = np.asarray(t, dtype=float)[idx]
    with np.errstate(all="ignore"):
        rates = np.concatenate([np.abs(U.mu), U.beta + np.sqrt(np.abs(U.w2))], axis=1)
        coef = np.concatenate([U.a, np.abs(U.P) + np.abs(U.Q)], axis=1)
        live = (coef != 0) & (rates > 0)
        slowest = np.min(np.where(live, rates, np.inf), axis=1)
        fastest = np.max(np.where(live, rates, 0.0), axis=1)
        span = 60.0 / slowest                     # every term decayed by e^-60 there
        good = np.isfinite(span) & (span > 0) & np.isfinite(t0 + span)
        span = np.where(good, span, 1.0)
        # from a thousandth of the fastest slow time scale to the slowest
        lo = np.log(np.clip(1e-3 / (fastest * span), 1e-300, 1e-12))
        frac = np.exp(lo[:, None] * np.linspace(1.0, 0.0, GRID - 1)[None, :])
        T = t0[:, None] + span[:, None] * np.concatenate([np.zeros((r.size, 1)), frac], axis=1)
        Y = U(T)
    j = np.argmax(np.where(np.isfinite(Y), Y, -np.inf), axis=1)
    tu = T[r, j]
    rows = np.flatnonzero(good & (j > 0) & (j < GRID - 1))
    if rows.size:
        lo_t, hi_t = T[rows, j[rows] - 1], T[rows, j[rows] + 1]
        dlo, dhi = dU.take(rows)(lo_t), dU.take(rows)(hi_t)
        br = (dlo > 0) & (dhi < 0)
        if br.any():
            tu[rows[br]] = _bisect(dU.take(rows[br]), lo_t[br], hi_t[br])
    with np.errstate(all="ignore"):
        phi = np.arctan2(Q / om, P)
        n = np.round((om * tu - phi) / (2.0 * np.pi))
        tp = (phi + 2.0 * np.pi * n) / om
        tp = np.where(tp < t0, tp + 2.0 * np.pi / om, tp)
        # the peaks touch the envelope to O(1/RATIO^2): the supremum is the
        # nearest one; a bound (sign -1) is the envelope's own extreme
        val = U(tp) if sign > 0 else U(tu)
    # a maximum at the far end is the limit approached from below: not settled here
    fin = good & (j < GRID - 1) & np.isfinite(val) & np.isfinite(tp)
    sup[idx[fin]] = val[fin]
    tsup[idx[fin]] = tp[fin]
    ok[idx[~fin]] = False
    return ok, sup, tsup


def _bisect(f, lo, hi):
    """The zero of the ExpSum ``f`` (N cases) between ``lo`` (f > 0) and ``hi``
    (f < 0), by bisection to adjacent doubles (the envelope's maximum; the
    Newton polish of :mod:`.events` would make the two modules import each
    other)."""
    lo, hi = lo.copy(), hi.copy()
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if not np.any((mid > lo) & (mid < hi)):
            break
        up = f(mid) > 0
        lo = np.where(up, mid, lo)
        hi = np.where(up, hi, mid)
    return 0.5 * (lo + hi)
