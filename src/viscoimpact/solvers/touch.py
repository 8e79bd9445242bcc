r"""Rebounds decided below the round-off of the contact history.

A layer loaded by a weight far heavier than its impact (``m g`` much larger
than :math:`m v_0 \omega`, :math:`\omega` the contact frequency) and damped
less than the round-off of one period oscillates about its static deflection
:math:`c = m g / k_\infty` with an amplitude :math:`A` that exceeds :math:`c`
by a relative :math:`\tfrac12 (v_0 \omega / g)^2`: the penetration returns to
:math:`x_* = c - A < 0` after one period, and the impactor leaves.  When that
excess is below the double-precision round-off of the history (``c`` and
``A`` are each known to ~1e-16 of themselves; fuzz_library seed 157, input
16875: 2.6e-24 of them), the event search sees a *touch* of zero, not a
crossing, and no decay proves that none follows: it stopped at its grid
bound (``RuntimeError`` after > 60 CPU-s).

The energy balance decides it without that cancellation.  With
:math:`U = \tfrac12 k_\infty x^2 + \sum_i F_i^2/(2k_i)` and the dissipated
energy :math:`W(t) = \int_0^t (b\dot x^2 + \sum_i F_i^2/(k_i\tau_i))\,dt`,

.. math::

   \tfrac12 m \dot x_*^2 + \tfrac12 k_\infty x_*^2 + \sum_i \frac{F_{i*}^2}{2k_i}
   - m g x_* = \tfrac12 m v_0^2 + U(0) - W(t_*)

at the touch :math:`t_*` (the minimum of the target), so that
:math:`R = \tfrac12 m v_0^2 + U(0) - W(t_*) - \sum_i F_{i*}^2/(2k_i) -
\tfrac12 m\dot x_*^2` -- a difference of terms of the size of the impact's
energy, not of the static load -- gives :math:`\tfrac12 k_\infty x_*^2 - m g
x_* = R`, :math:`x_* = -2R/(mg + \sqrt{(mg)^2 + 2k_\infty R})`.  Near the
touch the motion is the parabola :math:`x_* + \dot x_* s + \tfrac12 \ddot
x_* s^2` (:math:`s = t - t_*`), whose earlier zero is the end of contact; the
restitution is then the velocity there, which the history resolves (it is
the excess, not the velocity, that cancels).

Decided only where every step holds: gravity, :math:`k_\infty > 0`, a
solution with its branch forces (not merged branches), :math:`R` above
:math:`10^{-6}` of the energy brought in and above the round-off of its
terms, a dip much narrower than a period (:math:`\omega\,\delta t \le
10^{-3}`), and for the ``"force"`` convention a force that is elastic at the
touch (damper and branches below :math:`10^{-6}` of :math:`k_\infty|x_*|`,
so that :math:`F = 0` is :math:`x = 0`).  Every other stuck case is searched
again as before, to its proof or its ``RuntimeError``.
"""

from __future__ import annotations

import numpy as np

__all__ = ["resolve_touches", "kernel_may_miss"]

#: smallest rebound energy R, relative to the energy brought in, decided
R_MIN = 1e-6
#: widest dip, in radians of the fastest oscillation, taken as a parabola
DIP_MAX = 1e-3
#: largest non-elastic force at the touch, relative to k_inf |x_*| ("force")
NONELASTIC_MAX = 1e-6


def kernel_may_miss(kinf, k, m, g, res):
    """Cases (mask, flat) whose "no rebound" from the fused compiled kernel
    (``res`` (N, 6), the characteristics) may rest on a round-off touch: the
    kernel is a port of the search without this module's decision, so they
    are handed back to the numpy path.  A touch needs an oscillation about
    the static deflection whose amplitude equals it to round-off: x_m is then
    twice the deflection, between 2 m g/k0 and 2 m g/kinf (the stiffest and
    the softest the layer is), at a finite time (a creep has t_m = inf)."""
    with np.errstate(all="ignore"):
        k0 = kinf + np.sum(k, axis=1)
        xm = res[:, 2]
        return (np.isinf(res[:, 0]) & (g > 0) & (kinf > 0) & np.isfinite(res[:, 3])
                & (xm >= 2.0 * m * g / k0 * (1.0 - 1e-9))
                & (xm <= 2.0 * m * g / kinf * (1.0 + 1e-6)))


def _rebound_ends(sol, idx, t_star, separation, ev=None):
    """The end of contact and the velocity there (arrays of the cases ``idx``
    of ``sol`` that touched zero at ``t_star`` [s]), by the energy balance;
    nan where it does not decide; +inf where it proves that the contact never
    ends and the maxima of the search ``ev`` are settled, -inf where it never
    ends but they are not (:func:`_never_ends`)."""
    from ..energy import _panels_integral
    m, g, v0 = sol.m[idx], sol.g[idx], sol.v0[idx]
    kinf, b = sol.kinf[idx], sol.b[idx]
    n = sol.n
    k, tau = sol.k[idx], sol.tau[idx]
    x = sol.x.take(idx)
    v = x.derivative()
    a = v.derivative()
    out, vout = np.full(idx.size, np.nan), np.full(idx.size, np.nan)
    # branches relaxing > 1e8 times faster than the contact are their dashpots
    # k_i tau_i (to 1e-8; their own histories carry the round-off of residues
    # 1e30 times their size: W came out 1e39 J for 1e7)
    om0 = np.sqrt((kinf + k.sum(axis=1)) / m)
    fast = tau * om0[:, None] < 1e-8
    slow = [i for i in range(n) if not fast[:, i].all()]
    Fi = [sol.branch_force(i).take(idx) for i in slow]
    b_eff = b + np.sum(np.where(fast, k * tau, 0.0), axis=1)
    ok = (g > 0) & (kinf > 0) & np.isfinite(t_star) & (t_star > 0) & (sol.x0[idx] == 0)
    if not ok.any():
        return out, vout
    ts = np.where(ok, t_star, 0.0)
    # with "overlap" the touch is a minimum of x, polished where v = 0: its
    # exact velocity, not the history's (whose round-off, eps of the swing's
    # speed omega m g / k_inf, exceeded v0 30 times: fuzz_library seed 166,
    # input 50700, m = 1.7e21 kg under g = 4.6e5, searched to its grid bound)
    # With "force" and every branch a dashpot, the touch is a minimum of
    # F = k_inf x + b_eff v, where k_inf v + b_eff a = 0: v = -b_eff a / k_inf
    overlap = separation != "force"
    acc = a(ts)
    elastic = np.ones(idx.size, dtype=bool) if overlap else fast.all(axis=1)
    vs = np.where(elastic, 0.0 if overlap else -b_eff * acc / kinf, v(ts))
    Fs = [np.where(fast[:, i], k[:, i] * tau[:, i] * vs, f(ts)) for i, f in zip(slow, Fi)]
    E0 = 0.5 * m * v0 * v0
    U0 = np.sum(sol.F0[idx] ** 2 / (2 * k), axis=1) if n else np.zeros(idx.size)

    def integrand(j, tt):
        val = b_eff[j, None] * v.take(j)(tt) ** 2
        for f, i in zip(Fi, slow):
            fij = np.where(fast[j, i, None], 0.0, f.take(j)(tt))
            val = val + fij ** 2 / (k[j, i] * tau[j, i])[:, None]
        return val
    W = _panels_integral(integrand, [v] + Fi, ts)
    S = np.zeros(idx.size)
    for f, i in zip(Fs, slow):
        S = S + f ** 2 / (2 * k[:, i])
    S = S + np.sum(np.where(fast, k * tau * tau, 0.0), axis=1) * vs * vs / 2
    R = E0 + U0 - W - S - 0.5 * m * vs * vs
    # round-off of R's terms: each evaluated history is known to eps of the
    # bound of its terms at t_star
    eps = 64 * np.finfo(float).eps
    dv = np.where(elastic, eps * np.abs(vs), eps * (np.abs(v.c0) + v.transient_bound(ts)))
    err = eps * (E0 + U0 + W) + m * np.abs(vs) * dv + 0.5 * m * dv * dv
    for f, fs, i in zip(Fi, Fs, slow):
        dF = np.where(fast[:, i], 0.0, eps * (np.abs(f.c0) + f.transient_bound(ts)))
        err = err + (np.abs(fs) * dF + 0.5 * dF * dF) / k[:, i]
    # (D = W - E0 - U0 carries the round-off of W's history, not of the velocity)
    rtol = eps if ev is None or "tol" not in ev else np.maximum(ev["tol"][idx], eps)
    never, found = _never_ends(ok, W - E0 - U0, 4.0 * rtol * (E0 + U0 + W), m, g, kinf, b_eff,
                        np.sum(np.where(fast, 0.0, k), axis=1), separation, ev, idx)
    ok &= (R > R_MIN * (E0 + U0)) & (R > 1e3 * err) & (acc > 0)
    mg = m * g
    with np.errstate(all="ignore"):
        xs = -2.0 * R / (mg + np.sqrt(mg * mg + 2.0 * kinf * R))
        # the restitution at x = 0 from the same balance, 1/2 m v^2 = 1/2 m v0^2
        # + U(0) - W - sum F_i^2/(2 k_i) (the history's own velocity carries the
        # round-off of its terms: 1e-4 of it here)
        e2 = np.maximum(1.0 - (W + S - U0) / E0, 0.0)
        xe = np.zeros(idx.size)             # where the contact ends
        if separation == "force":
            # F = kinf x + N = 0 at x_F = -N/kinf, N = b_eff v + sum F_i (slow
            # branches; the velocity there ~ -e v0): the parabola meets x_F, at
            # a speed raised by 2 x'' x_F
            nonel = -np.sqrt(e2) * v0 * b_eff + sum(
                (np.where(fast[:, i], 0.0, f) for f, i in zip(Fs, slow)), np.zeros(idx.size))
            xe = -nonel / kinf
            e2 = e2 + 2.0 * acc * xe / (v0 * v0)
            ok &= np.abs(nonel) <= NONELASTIC_MAX * kinf * np.abs(xs)
        disc = vs * vs - 2.0 * acc * (xs - xe)
        s1 = -(vs + np.sqrt(disc)) / acc             # the earlier meeting of the parabola
        om = np.sqrt(np.maximum(x.w2, 0.0)).max(axis=1) if x.w2.shape[1] else np.zeros(idx.size)
        ok &= np.isfinite(s1) & (s1 < 0) & (-s1 * om <= DIP_MAX) & (ts + s1 > 0) & (e2 >= 0)
        vout[ok] = -(np.sqrt(np.maximum(e2, 0.0)) * v0)[ok]
    out[ok] = (ts + s1)[ok]
    out[never & ~ok] = np.where(found, np.inf, -np.inf)[never & ~ok]
    return out, vout


def _never_ends(ok, D, err, m, g, kinf, b, k_slow, separation, ev, idx):
    r"""Cases (mask) whose contact provably never ends: the energy dissipated
    by the touch exceeds the energy brought in by :math:`D > 0`.  With the
    energy :math:`E = \tfrac12 m\dot x^2 + \tfrac12 k_\infty x^2 + \sum_i
    F_i^2/(2k_i) - m g x = E_0 + U(0) - W(t)`, non-increasing, every later
    time has :math:`E \le -D`: at :math:`x = 0` that is impossible (``"overlap"``);
    at :math:`F = k_\infty x + N = 0` it needs :math:`m g x \ge D` and, as
    :math:`\tfrac12 m \dot x^2 + \sum_i F_i^2/(2k_i) \le (mg)^2/(2k_\infty)`,
    :math:`|N| = |b\dot x + \sum_i F_i| \le m g \sqrt{(b^2/m + \sum_i
    k_i)/k_\infty}`, so that :math:`D > (mg)^2/k_\infty \sqrt{(b^2/m + \sum_i
    k_i)/k_\infty}` rules it out (``"force"``; ``b`` with the fast branches'
    dashpots, the sum over the others).  A weakly damped layer loaded from near
    rest by gravity many orders above its impact (``fuzz_library`` far_rates:
    m = 1e174 kg, g = 9.8, v0 = 3e-3 m/s) returns to a minimum that is a
    round-off touch of zero, above it by the dissipation: no rebound.
    Returns (never, found): ``found`` where the maxima of the search ``ev``
    are at or above the bounds that the same energy sets on every later value
    (:math:`x \le x_+`, the larger root of :math:`\tfrac12 k_\infty x^2 - m g
    x = -D`, and :math:`F \le k_\infty x_+ + |N|`), to 1e-12; elsewhere the
    maxima are searched for (the contact never ends)."""
    if ev is None:
        return np.zeros(ok.size, dtype=bool), np.zeros(ok.size, dtype=bool)
    mg = m * g
    with np.errstate(all="ignore"):
        never = ok & (D > 1e3 * err)
        nmax = mg * np.sqrt((b * b / m + k_slow) / kinf)
        if separation == "force":
            never &= D > (1.0 + 1e-9) * mg * nmax / kinf + 1e3 * err
        xp = (mg + np.sqrt(np.maximum(mg * mg - 2.0 * kinf * D, 0.0))) / kinf
        found = ((ev["x_m"][idx] >= xp * (1.0 - 1e-12))
                 & (ev["F_M"][idx] >= (kinf * xp + nmax) * (1.0 - 1e-12)))
    return never, found


def _proven_touches(sol, ev, separation, hist):
    """First minima of the target that touch zero within round-off, of the
    cases whose search proved that no crossing follows (``t_c = inf``) with
    the round-off tolerance before it reached that minimum: the time after
    the first maximum where the derivative of the target changes sign, nan
    elsewhere (and where the minimum is clearly above zero)."""
    from .events import _EPS64, _fdf, polish_root
    target, dtarget = hist[0], hist[1]
    N = ev["t_c"].size
    out = np.full(N, np.nan)
    t_max = ev["t_M"] if separation == "force" else ev["t_m"]
    w = np.sqrt(np.maximum(sol.x.w2, 0.0)).max(axis=1) if sol.x.w2.shape[1] else np.zeros(N)
    cand = (np.isinf(ev["t_c"]) & np.isnan(ev["touch"]) & (sol.g > 0) & (sol.kinf > 0)
            & np.isfinite(t_max) & (w > 0))
    idx = np.flatnonzero(cand)
    if not idx.size:
        return out
    # the recorded maximum may be a later swing's peak, above the first by
    # round-off (fuzz_library seed 166, input 50700, "force": the end of contact
    # came out one period late): the peak as many whole periods earlier first
    with np.errstate(all="ignore"):
        period = 2.0 * np.pi / w[idx]
        first = t_max[idx] - np.floor(t_max[idx] / period) * period
    for peak in (first, t_max[idx]):
        left = np.isnan(out[idx])
        with np.errstate(all="ignore"):
            lo = peak + 0.5 * np.pi / w[idx]
            hi = peak + 1.5 * np.pi / w[idx]
            d = dtarget.take(idx)
            ok = left & np.isfinite(hi) & (d(lo) < 0) & (d(hi) > 0)
        j = idx[ok]
        if not j.size:
            continue
        tm = polish_root(_fdf(dtarget, dtarget.derivative(), j), None, lo[ok], hi[ok])
        tg = target.take(j)
        rtol = ev["tol"][j] if "tol" in ev else _EPS64
        tol = rtol * (np.abs(tg.c0) + tg.transient_bound(tm[:, None])[:, 0])
        near = np.abs(tg(tm)) <= tol
        out[j[near]] = tm[near]
    return out


def resolve_touches(sol, ev, separation, hist):
    """Decide the cases of the event search ``ev`` (a dict of
    :func:`~viscoimpact.solvers.events.find_events`) stuck at a round-off touch
    (``ev["touch"]`` finite) of ``sol`` (a
    :class:`~viscoimpact.solvers.linear.LinearImpactSolution`), in place:
    those the energy balance decides end there, with their maxima before
    that end, and ``ev["v_c"]`` their velocity there (nan for the others);
    the others are searched again to their proof or error.  ``hist`` =
    (target, dtarget, x, v, F, dF, ddF) of the search."""
    from .events import _find_events_numpy
    touch = ev.get("touch")
    ev["v_c"] = np.full(ev["t_c"].size, np.nan)
    if touch is None:
        return ev
    if hasattr(sol, "branch_force"):
        extra = _proven_touches(sol, ev, separation, hist)
        touch = ev["touch"] = np.where(np.isnan(touch), extra, touch)
    idx = np.flatnonzero(np.isfinite(touch))
    if not idx.size:
        return ev
    if hasattr(sol, "branch_force"):
        t_end, v_end = _rebound_ends(sol, idx, touch[idx], separation, ev)
    else:                                   # merged branches: not decided here
        t_end = v_end = np.full(idx.size, np.nan)
    ev["v_c"][idx] = v_end
    settled = np.isposinf(t_end)             # never ends, its maxima found
    ev["t_c"][idx[settled]] = np.inf
    # searched again: the decided ones to their end (or for their maxima only:
    # never ending), the stuck ones as before (a proof that none follows,
    # t_c = inf, stands where not decided)
    again = ~settled & (np.isfinite(t_end) | np.isnan(ev["t_c"][idx]))
    j = idx[again]
    if j.size:
        sub = _find_events_numpy(*(h.take(j) for h in hist),
                                 t_end=np.where(np.isneginf(t_end), np.nan, t_end)[again],
                                 touch_ok=False, tol=ev["tol"][j] if "tol" in ev else None,
                                 no_end=np.isneginf(t_end)[again])
        for key in ("t_c", "x_m", "t_m", "F_M", "t_M"):
            ev[key][j] = sub[key]
    ev["touch"][idx] = np.nan
    ev["v_c"][~np.isfinite(ev["t_c"])] = np.nan
    return ev
