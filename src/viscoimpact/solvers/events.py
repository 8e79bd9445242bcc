r"""Event times of an impact: robust bracketing and polishing, vectorised.

Given exact histories (:class:`~viscoimpact.solvers.expsum.ExpSum`) of ``N`` impacts,
:func:`find_events` returns, for every case,

* the end of contact ``t_c``: the first ``t > 0`` at which the *target*
  (the force for ``separation="force"``, the penetration for ``"overlap"``)
  returns to zero, or ``inf`` when it provably never does;
* the largest penetration and force over ``[0, t_c]`` and their times.

The search walks a per-case grid that is geometric near ``t = 0`` (it resolves
every exponential time scale) and whose step never exceeds a tenth of the
half-period of any oscillatory term that is still alive.  It starts where
bounds of the derivatives prove that no event can come before
(:func:`_proven_start`), or at ``1e-2`` of the fastest time scale.  Sign changes of the
target and of the derivatives are bracketed on that grid, local minima of the
target are examined so that near-tangent crossings (the onset of plastic
impact) are not missed, and every bracket is polished by a safeguarded Newton
iteration to a relative width below ``1e-14``.  Where no crossing exists, the
search stops only once an explicit bound proves that none can follow
(:meth:`ExpSum.asymptote_sign_time`); it never returns a guess.
"""

from __future__ import annotations

import numpy as np

from .. import _accel
from .envelope import envelope_positive, envelope_sup

__all__ = ["find_events", "polish_root"]

#: grid points per chunk: 16 since the growth is 0.5 (32 at 0.25 before), so a
#: chunk spans about the same factor of time (1.5**16 ~ 657, 1.25**32 ~ 1262)
#: and the proof that no crossing follows comes as soon: with 32 points at
#: 0.5, the force of a critically damped Maxwell impact underflowed inside a
#: chunk before that proof was tried
_CHUNK = 16
_EPS64 = 64 * np.finfo(float).eps
#: a crossing's tolerance over the relative round-off shown at t = 0 (the
#: terms' errors need not cancel at later times as they do there)
_SAFETY = 8.0
#: geometric growth of the grid step (relative to t) before the step is capped
#: by the oscillation step; sign changes of real-exponential terms are
#: separated by more than this on a logarithmic scale, and every bracket is
#: polished, so the ratio only needs to resolve, not to be accurate.  0.5
#: since issue 17 (0.25 before): see docs/performance.md for the check that
#: both find the same events
_GROWTH = 0.5
_MAX_POINTS = 400_000
#: grid points after a round-off touch of the target (a local minimum within
#: round-off of zero) beyond which a case that has neither crossed nor proven
#: that it never will is returned as stuck at that touch (``touch``), for the
#: caller to decide by the energy balance (``impact.characteristics_of``)
_AFTER_TOUCH = 8192


def polish_root(f, df, ta, tb, rtol=2e-15, maxiter=100):
    """Root of ``f`` in brackets ``[ta, tb]`` (sign change), vectorised.

    ``f(idx, t)`` and ``df(idx, t)`` evaluate the function and its derivative
    for the cases ``idx`` at times ``t`` (both shape (k,)); with ``df=None``,
    ``f`` returns the pair ``(f, df)``.  Newton steps are taken when they stay
    inside the bracket, bisection otherwise; the bracket always shrinks.  The
    iteration stops when the Newton correction is below ``rtol`` relative (a
    few ulp), or the bracket is that narrow.
    """
    if df is None:
        fdf = f
    else:
        def fdf(i, t):
            return f(i, t), df(i, t)
    ta = np.array(ta, dtype=float)
    tb = np.array(tb, dtype=float)
    n = ta.size
    fa = fdf(np.arange(n), ta)[0]
    sa = np.sign(fa)
    root = np.full(n, np.nan)
    t = 0.5 * (ta + tb)
    act = np.arange(n)
    for _ in range(maxiter):
        if act.size == 0:
            break
        tt = t[act]
        ft, dft = fdf(act, tt)
        same = np.sign(ft) == sa[act]
        a = np.where(same, tt, ta[act])
        b = np.where(same, tb[act], tt)
        ta[act], tb[act] = a, b
        with np.errstate(divide="ignore", invalid="ignore"):
            step = ft / dft
        tn = tt - step
        lo, hi = np.minimum(a, b), np.maximum(a, b)
        # a converged Newton correction may land on the collapsed bracket end:
        # it is converged, not "bad" (found by benchmarks/, 3x fewer iterations)
        small = np.isfinite(tn) & (np.abs(step) <= rtol * np.abs(tt))
        bad = ~small & (~np.isfinite(tn) | (tn <= lo) | (tn >= hi))
        tn = np.where(bad, 0.5 * (a + b), tn)
        conv = (ft == 0) | small | (hi - lo <= rtol * np.abs(tt))
        root[act[conv]] = np.where(ft[conv] == 0, tt[conv],
                                   np.clip(tn[conv], lo[conv], hi[conv]))
        t[act] = tn
        act = act[~conv]
    if act.size:
        root[act] = 0.5 * (ta[act] + tb[act])
    return root


def _sign_change_down(y0, y1):
    # strict: an exact zero is (almost always) an underflow, not a crossing
    return (y0 > 0) & (y1 < 0)


def find_events(target, dtarget, x, v, F, dF, ddF, *, t_start=None, touch_ok=False,
                start_error=None):
    """Contact end, maxima of ``x`` and ``F`` (all ExpSums over N cases).

    ``v``, ``dF``, ``ddF`` are the derivatives of ``x`` and ``F`` (common
    exponents); ``target`` is ``F`` (with ``dtarget`` ``dF``) or ``x`` (with
    ``v``).  Returns a dict of arrays: ``t_c``, ``x_m``, ``t_m``, ``F_M``,
    ``t_M``; with ``touch_ok`` also ``touch`` (:func:`_find_events_numpy`:
    cases stuck at a round-off touch, for :mod:`.touch` to decide).

    With numba (:mod:`viscoimpact._accel`) the search runs case by case in
    the compiled port :mod:`._kernel_events` of this function; the cases it
    hands back (an envelope underflowing before the crossing, a grid leaving
    the double range or longer than ``_MAX_POINTS``) are searched here.

    ``start_error`` (N,), optional: the relative round-off of the history's
    terms, shown by its mismatch at ``t = 0`` (:func:`start_error`); where it
    exceeds the tolerance of a crossing (``_EPS64`` of the terms' size), that
    tolerance is widened to ``_SAFETY`` times it (those cases are searched
    here, not in the compiled port).
    """
    tol = wide = None
    if start_error is not None:
        se = np.asarray(start_error, dtype=float)
        tol = np.where(se > _EPS64, _SAFETY * se, _EPS64)
        wide = np.flatnonzero(se > _EPS64)
    if t_start is None and x.n and _accel.enabled(x.n):
        sep = 1 if (target is F and dtarget is dF) else 0 if (target is x and dtarget is v) else -1
        if sep >= 0 and _same_exponents(x, F):
            return _find_events_kernel(bool(sep), target, dtarget, x, v, F, dF, ddF,
                                       touch_ok=touch_ok, tol=tol, wide=wide)
    return _find_events_numpy(target, dtarget, x, v, F, dF, ddF, t_start=t_start,
                              touch_ok=touch_ok, tol=tol)


def start_error(x, v, x0, v0):
    r"""The relative round-off of the terms of a history ``x`` (ExpSum, N
    cases) shown at ``t = 0``: :math:`|x(0) - x_0|` and :math:`|\dot x(0) -
    v_0|` over the sizes of their terms there (0 where those are 0 or not
    finite).  Terms far apart in rate (relaxation times 1e33 times faster
    than the contact) carry residues known to ~1e-13 of themselves, which
    cancel at ``t = 0`` only to that (fuzz_library seed 160, input 24228)."""
    z = np.zeros(x.n)
    out = z
    with np.errstate(all="ignore"):
        for h, h0 in ((x, x0), (v, v0)):
            size = np.abs(h.c0) + h.transient_bound(z)
            rel = np.abs(h(z) - h0) / size
            out = np.maximum(out, np.where(np.isfinite(rel) & (size > 0), rel, 0.0))
    return out


def _same_exponents(x, F):
    return all(a is b or np.array_equal(a, b)
               for a, b in ((x.mu, F.mu), (x.beta, F.beta), (x.w2, F.w2)))


def _find_events_kernel(sep_force, target, dtarget, x, v, F, dF, ddF, touch_ok=False,
                        tol=None, wide=None):
    from ._kernel_events import events_kernel
    N = x.n

    def c(a):
        return np.ascontiguousarray(a, dtype=float)
    res = np.empty((N, 5))
    status = np.zeros(N, dtype=np.int64)
    events_kernel(sep_force, c(x.mu), c(x.beta), c(x.w2), c(x.c0), c(x.c1), c(x.a), c(x.P),
                  c(x.Q), c(F.c0), c(F.c1), c(F.a), c(F.P), c(F.Q), res, status)
    out = dict(t_c=res[:, 0], x_m=res[:, 1], t_m=res[:, 2], F_M=res[:, 3], t_M=res[:, 4])
    out["touch"] = np.full(N, np.nan)
    out["tol"] = np.full(N, _EPS64)
    back = np.nonzero(status)[0]
    if wide is not None and wide.size:
        back = np.union1d(back, wide)
    if back.size:
        sub = _find_events_numpy(*(h.take(back) for h in (target, dtarget, x, v, F, dF, ddF)),
                                 touch_ok=touch_ok,
                                 tol=None if tol is None else tol[back])
        for key in out:
            out[key][back] = sub[key]
    return out


def _find_events_numpy(target, dtarget, x, v, F, dF, ddF, *, t_start=None, t_end=None,
                       touch_ok=False, tol=None, no_end=None):
    """:func:`find_events` in numpy, vectorised over cases (the reference).

    Besides the events, ``touch``: with ``touch_ok``, the time of the first
    round-off touch of the target (a local minimum within round-off of zero)
    of each case that then did not cross: it either proved that no crossing
    follows (``t_c = inf``) or is *stuck*, neither crossed nor proved within
    ``_AFTER_TOUCH`` grid points (``t_c = nan``); nan elsewhere.  Without
    ``touch_ok`` a stuck case is searched on to its proof or the grid bound.  ``t_end`` (N,):
    the contact ends there (the end found by the caller for such a case;
    nan: searched), so that the maxima are those before it.  ``tol`` (N,):
    the relative tolerance of a crossing of each case (default ``_EPS64``;
    :func:`find_events`), returned as ``tol``.  ``no_end`` (N,) bool: cases
    proven never to end (``t_c = inf``), searched for their maxima only."""
    N = x.n
    rtol = np.full(N, _EPS64) if tol is None else np.asarray(tol, dtype=float)
    t_touch = np.full(N, np.nan)
    touch_pts = np.zeros(N, dtype=np.int64)
    t_end = np.full(N, np.nan) if t_end is None else np.asarray(t_end, float)
    a_ = v.derivative()
    scale = np.maximum.reduce([s.fastest_rate() for s in (x, F)])
    scale = np.where(scale > 0, scale, 1.0)
    # F(t) = F(0) + F'(0) t + O((scale t)^2): at 1e-2/scale the sign is that of
    # the initial slope, far above round-off; later where no event can come
    # before a later time (_proven_start)
    if t_start is None:
        t0 = _proven_start(np.full(N, 1e-2) / scale, target, dtarget, x, v, a_, dF, ddF, rtol)
    else:
        t0 = np.asarray(t_start, float)
    t_c = np.full(N, np.nan)
    # best maxima, starting from t = 0
    x_m = np.zeros(N)
    t_m = np.zeros(N)
    F0 = F(np.zeros(N))
    F_M = np.maximum(F0, 0.0)
    t_M = np.zeros(N)
    active = np.ones(N, dtype=bool)
    phase_max = np.zeros(N, dtype=bool)  # searching only for maxima (no rebound)
    if no_end is not None:
        phase_max |= np.asarray(no_end, dtype=bool)
        t_c[phase_max] = np.inf
    t_prev = t0.copy()
    y_prev = target(t_prev)
    dy_prev = dtarget(t_prev)
    v_prev = v(t_prev)
    dF_prev = dF(t_prev)
    # The maxima on (0, t0] are at t0 at most; include it
    x_m = np.maximum(x_m, x(t_prev))
    t_m = np.where(x_m > 0, t_prev, 0.0)
    Ft0 = F(t_prev)
    upd = Ft0 > F_M
    F_M = np.where(upd, Ft0, F_M)
    t_M = np.where(upd, t_prev, t_M)
    npts = np.zeros(N, dtype=np.int64)
    # a maximum of F (or x) inside (0, t0]: the derivative changes sign there
    for fn, dfn, val, best, tbest in ((dF, ddF, F, F_M, t_M), (v, a_, x, x_m, t_m)):
        d0 = fn(np.zeros(N))
        d1 = fn(t_prev)
        rows = np.nonzero((d0 > 0) & (d1 <= 0))[0]
        if rows.size:
            tt = polish_root(_fdf(fn, dfn, rows), None, np.zeros(rows.size), t_prev[rows])
            vals = _ev1(val, rows, tt)
            better = vals > best[rows]
            best[rows[better]] = vals[better]
            tbest[rows[better]] = tt[better]

    while active.any():
        act = np.nonzero(active)[0]
        xs, vs, Fs, dFs = x.take(act), v.take(act), F.take(act), dF.take(act)
        tg, dtg = target.take(act), dtarget.take(act)
        # build the next grid chunk
        grid = np.empty((act.size, _CHUNK))
        tcur = t_prev[act].copy()
        hcap = np.minimum(tg.oscillation_step(tcur), xs.oscillation_step(tcur))
        for j in range(_CHUNK):
            tcur = tcur + np.minimum(_GROWTH * tcur, hcap)
            grid[:, j] = tcur
        B = xs.basis(grid)   # every history shares the exponents of x
        y = tg.combine(B)
        dy = dtg.combine(B) if dtarget is not dF else None
        vv = vs.combine(B)
        dFF = dFs.combine(B)
        if dy is None:
            dy = dFF
        Y = np.concatenate([y_prev[act, None], y], axis=1)
        DY = np.concatenate([dy_prev[act, None], dy], axis=1)
        V = np.concatenate([v_prev[act, None], vv], axis=1)
        DF = np.concatenate([dF_prev[act, None], dFF], axis=1)
        T = np.concatenate([t_prev[act, None], grid], axis=1)
        pm = phase_max[act]
        # --- crossings of the target -------------------------------------
        # a dip of round-off depth is a touch, not a crossing: at exactly the
        # critical velocity the force touches zero and the impact is plastic.
        # Round-off is relative to the size of the terms at that time (a slow
        # mode can carry a genuinely tiny force long after the fast ones died)
        tolg = rtol[act, None] * (np.abs(tg.c0)[:, None] + tg.transient_bound(T))
        below = Y < -tolg
        down = (below[:, 1:] & ~below[:, :-1]) & ~pm[:, None]
        # bracket from the last positive sample (the one before may be in [-tol, 0])
        left_shift = (Y[:, :-1] <= 0)
        # local minima of the target with both ends positive
        locmin = ((DY[:, :-1] < 0) & (DY[:, 1:] >= 0) & (Y[:, :-1] > 0) & (Y[:, 1:] > 0)
                  & ~pm[:, None])
        # a contact end given by the caller (t_end) is a crossing at that time
        te_a = t_end[act]
        ends = np.isfinite(te_a)[:, None] & (T[:, 1:] >= te_a[:, None]) & ~pm[:, None]
        down = down | ends
        first_down = np.where(down.any(axis=1), np.argmax(down, axis=1), _CHUNK + 1)
        # only minima before the first plain crossing matter
        lm_r, lm_c = np.nonzero(locmin & (np.arange(_CHUNK)[None, :] < first_down[:, None]))
        cross_col = first_down.astype(float)
        cross_ta = np.full(act.size, np.nan)
        cross_tb = np.full(act.size, np.nan)
        has = first_down <= _CHUNK
        rows = np.nonzero(has)[0]
        lc = first_down[rows] - left_shift[rows, first_down[rows]].astype(int)
        cross_ta[rows] = T[rows, np.maximum(lc, 0)]
        cross_tb[rows] = T[rows, first_down[rows] + 1]
        if lm_r.size:
            ddtg = dtg.derivative()
            tmin = polish_root(_fdf(dtg, ddtg, lm_r), None,
                               T[lm_r, lm_c], T[lm_r, lm_c + 1])
            ymin = _ev1(tg, lm_r, tmin)
            hit = ymin < -tolg[lm_r, lm_c]
            # the first touch within round-off of zero of each case (not a crossing)
            tch = ~hit & (ymin <= tolg[lm_r, lm_c]) & np.isnan(te_a[lm_r])
            for r_, tm_ in zip(lm_r[tch][::-1], tmin[tch][::-1]):
                gi_ = act[r_]
                if np.isnan(t_touch[gi_]) or tm_ < t_touch[gi_]:
                    if np.isnan(t_touch[gi_]):
                        touch_pts[gi_] = npts[gi_]
                    t_touch[gi_] = tm_
            # earliest hit per row that precedes the row's plain crossing
            for r_, c_, tm_ in sorted(zip(lm_r[hit], lm_c[hit], tmin[hit]), key=lambda z: z[1],
                                      reverse=True):
                if c_ < cross_col[r_]:
                    cross_col[r_] = c_
                    cross_ta[r_] = T[r_, c_]
                    cross_tb[r_] = tm_
            has = np.isfinite(cross_ta)
        rows = np.nonzero(has)[0]
        tc_rows = np.full(act.size, np.inf)
        if rows.size:
            tc = polish_root(_fdf(tg, dtg, rows), None, cross_ta[rows], cross_tb[rows])
            given = np.isfinite(te_a[rows])
            tc[given] = te_a[rows[given]]
            tc_rows[rows] = tc
        # --- maxima candidates before the crossing ----------------------------
        col = np.arange(_CHUNK)[None, :]
        limit_col = np.where(has, cross_col, _CHUNK + 1)[:, None]
        within = col < limit_col
        at_cross = col == limit_col
        t_right = np.where(at_cross, tc_rows[:, None], T[:, 1:])
        for kind in ("x", "F"):
            D = V if kind == "x" else DF
            dd_right = np.where(at_cross, np.nan, D[:, 1:])
            if kind == "x":
                fn, dfn = vs, a_.take(act)
            else:
                fn, dfn = dFs, ddF.take(act)
            # the last interval ends at the crossing: derivative there
            if rows.size:
                dd_right[rows, cross_col[rows].astype(int)] = _ev1(fn, rows, tc_rows[rows])
            cand = (D[:, :-1] > 0) & (dd_right <= 0) & (within | at_cross)
            cr, cc = np.nonzero(cand)
            if cr.size:
                tl = T[cr, cc]
                trr = t_right[cr, cc]
                tt = polish_root(_fdf(fn, dfn, cr), None, tl, trr)
                vals = _ev1(xs if kind == "x" else Fs, cr, tt)
                gi = act[cr]
                best = x_m if kind == "x" else F_M
                tbest = t_m if kind == "x" else t_M
                order = np.lexsort((vals, gi))
                gi_s, vals_s, tt_s = gi[order], vals[order], tt[order]
                last = np.r_[gi_s[1:] != gi_s[:-1], True]
                gi_s, vals_s, tt_s = gi_s[last], vals_s[last], tt_s[last]
                better = vals_s > best[gi_s]
                best[gi_s[better]] = vals_s[better]
                tbest[gi_s[better]] = tt_s[better]
        lost = ~has & ~pm & (y[:, -1] == 0) & (dy[:, -1] == 0)
        if lost.any() and t_start is None:
            # the envelope underflowed before the crossing (damping near
            # critical): search exp(gamma t) F instead, which has the same zeros
            li = np.nonzero(lost)[0]
            gi = act[li]
            tgt = target.take(gi)
            transient = (tgt.c0 == 0) & (tgt.c1 == 0)
            if transient.all():
                gam = tgt.slowest_rate()
                ts = tgt.shifted(gam)
                dts = ts.derivative()
                sub = _find_events_numpy(ts, dts, ts, dts, ts, dts, dts.derivative(),
                                         t_start=grid[li, 0] / (1.0 + _GROWTH))
                t_c[gi] = sub["t_c"]
                active[gi] = False
                lost[li] = False
                has_l = np.isfinite(sub["t_c"])
                phase_max[gi[~has_l]] = True
                active[gi[~has_l]] = True
                active[gi[has_l]] = False
        if lost.any() or not np.all(np.isfinite(grid[:, -1])):
            i0 = act[np.nonzero(lost | ~np.isfinite(grid[:, -1]))[0][0]]
            raise RuntimeError(
                f"the contact history underflows before its end of contact can be found "
                f"(case {int(i0)}: damping within round-off of critical?); the quantities "
                "are not representable in double precision")
        # --- finished: crossing found ---------------------------------------
        t_c[act[has]] = tc_rows[has]
        active[act[has]] = False
        # --- update the walk ---------------------------------------------------
        t_prev[act] = grid[:, -1]
        y_prev[act] = y[:, -1]
        dy_prev[act] = dy[:, -1]
        v_prev[act] = vv[:, -1]
        dF_prev[act] = dFF[:, -1]
        npts[act] += _CHUNK
        # --- no crossing can come: switch to / finish the maxima phase --------
        still = np.nonzero(active)[0]
        if still.size:
            tl = t_prev[still]
            tg_s = target.take(still)
            never = (tg_s.asymptote_sign_time(tl) & ~phase_max[still]
                     & np.isnan(t_end[still]))
            # one oscillation >= 1e8 times faster than the rest: its lower
            # envelope stays above zero (solvers.envelope)
            maybe = np.flatnonzero(~never & ~phase_max[still] & np.isnan(t_end[still]))
            if maybe.size:
                tol_s = rtol[still[maybe]] * (np.abs(tg_s.c0[maybe])
                                              + tg_s.take(maybe).transient_bound(tl[maybe]))
                never[maybe] = envelope_positive(tg_s.take(maybe), tl[maybe], tol_s)
            if never.any():
                t_c[still[never]] = np.inf
                phase_max[still[never]] = True
            pmx = phase_max[still]
            if pmx.any():
                ii = still[pmx]
                done = _maxima_settled(x.take(ii), F.take(ii), tl[pmx], x_m, t_m, F_M, t_M, ii)
                active[ii[done]] = False
            # stuck at a round-off touch: returned for the caller to decide
            stuck = (touch_ok & np.isfinite(t_touch[still]) & active[still] & ~phase_max[still]
                     & (npts[still] - touch_pts[still] > _AFTER_TOUCH))
            if stuck.any():
                active[still[stuck]] = False
            over = npts[still] > _MAX_POINTS
            if over.any() and active[still[over]].any():
                bad = still[over & active[still]]
                raise RuntimeError(
                    f"could not find the end of contact for {bad.size} case(s) within "
                    f"{_MAX_POINTS} grid points (e.g. case {int(bad[0])}, t = {t_prev[bad[0]]:.6g} s); "
                    "the parameters are probably outside the supported range")
    t_touch[np.isfinite(t_c) | (not touch_ok)] = np.nan   # (kept: stuck, or t_c = inf)
    return dict(t_c=t_c, x_m=x_m, t_m=t_m, F_M=F_M, t_M=t_M, touch=t_touch, tol=rtol)


def _sup0(s):
    """A bound of ``|s(t)|`` over ``t >= 0`` for a derivative history ``s``
    (``c1 = 0``) whose real exponents are not positive."""
    return np.abs(s.c0) + s.transient_bound(np.zeros(s.n))


def _proven_start(t0, target, dtarget, x, v, a_, dF, ddF, rtol):
    r"""Where the grid starts: ``t0``, or later where no event can come before.

    With :math:`M_1 \ge \sup_{t \ge 0}|g'|`, a history ``g`` keeps the sign
    of :math:`g(0) \ne 0` on :math:`[0, |g(0)|/M_1)`; a target that starts at
    zero (within its round-off) and rises, :math:`y(t) \ge y'(0) t - M_2
    t^2/2 > 0` on :math:`(0, 2 y'(0)/M_2)`.  No crossing of the target, no zero
    of ``v`` or ``F'`` (no maximum) and no touch can then come before half the
    least of these times (the half: far from round-off), and the grid starts
    there instead of at ``t0`` where that is later.  The maxima on
    ``(0, t_start]`` are then at its ends.  Not used where a real exponent is
    positive or a pair grows (the bounds assume decaying terms)."""
    z = np.zeros(target.n)
    free = np.full(target.n, np.inf)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        for g, dg in ((v, a_), (dF, ddF)):
            g0 = g(z)
            shown = np.abs(g0) > rtol * (np.abs(g.c0) + g.transient_bound(z))
            free = np.minimum(free, np.where(shown, np.abs(g0) / _sup0(dg), 0.0))
        d2 = dtarget.derivative()
        y0, y1 = target(z), dtarget(z)
        zero = ~(np.abs(y0) > rtol * (np.abs(target.c0) + target.transient_bound(z)))
        ty = np.where(zero, np.where(y1 > 0, 2.0 * y1 / _sup0(d2), 0.0),
                      np.where(y0 > 0, y0 / _sup0(dtarget), 0.0))
        t1 = 0.5 * np.minimum(free, ty)
    growing = np.zeros(x.n, dtype=bool)
    if x.mu.shape[1]:
        growing |= np.any(x.mu > 0, axis=1)
    if x.beta.shape[1]:
        growing |= np.any(x._rates()[0] < 0, axis=1)
    return np.where(np.isfinite(t1) & (t1 > t0) & ~growing, t1, t0)


def _fdf(f, df, rows):
    """Function and derivative (ExpSums with common exponents) of the cases
    ``rows``, evaluated from one shared basis."""
    fs, dfs = f.take(rows), df.take(rows)
    n = len(rows)

    def fdf(i, t):
        if len(i) == n:
            a, b = fs, dfs
        else:
            a, b = fs.take(i), dfs.take(i)
        B = a.basis(np.asarray(t, dtype=float)[:, None])
        return a.combine(B)[:, 0], b.combine(B)[:, 0]
    return fdf


def _ev1(s, rows, t):
    """Evaluate ExpSum ``s`` for case rows ``rows`` at times ``t`` (1-D)."""
    return s.take(rows)(np.asarray(t, dtype=float))


def _maxima_settled(xs, Fs, t, x_m, t_m, F_M, t_M, ii):
    """For no-rebound cases: once no later value can exceed the best found,
    settle the maxima (the supremum may be the limit at t = inf)."""
    done = np.ones(ii.size, dtype=bool)
    for s, best, tbest in ((xs, x_m, t_m), (Fs, F_M, t_M)):
        creep = s.c1 > 0
        lim = s.c0
        bnd = s.transient_bound(t)
        b_ii = best[ii]
        top = np.maximum(b_ii, lim)
        ok = (lim + bnd <= top * (1 + 1e-14)) | (bnd <= 1e-14 * np.abs(lim))
        # below the limit from t on (a creep to it from below): the supremum is
        # the limit, long before the creep has decayed below round-off (a Prony
        # layer dropped from rest, whose creep rate is 1e-5 of its oscillation's
        # decay rate, walked 400000 grid points)
        ok = ok | creep | s.below_limit_time(t)
        # where the limit is the supremum, record it
        # a "maximum" within round-off of the limit is the limit itself (late
        # sign changes of the derivative are round-off once the transient died)
        sup_lim = ok & ((lim > b_ii - 8 * np.finfo(float).eps * np.abs(lim)) | creep)
        sel = ii[sup_lim]
        best[sel] = np.where(creep[sup_lim], np.inf, lim[sup_lim])
        tbest[sel] = np.inf
        # one oscillation >= 1e8 times faster than the rest: the envelope's
        # maximum (solvers.envelope; the largest swing ~1e12 periods on)
        if not ok.all():
            rest = np.flatnonzero(~ok)
            env, sup, tsup = envelope_sup(s.take(rest), t[rest])
            if env.any():
                er, gi = rest[env], ii[rest[env]]
                up = sup[env] > best[gi]
                best[gi[up]] = sup[env][up]
                tbest[gi[up]] = tsup[env][up]
                ok[er] = True
        done &= ok
    return done
