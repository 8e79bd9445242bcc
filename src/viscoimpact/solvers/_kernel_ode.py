r"""Compiled event-driven integration of the built-in non-linear laws (issue 17).

The same algorithm as :func:`viscoimpact.solvers.ode.integrate` -- which stays
the reference and the fallback -- in one compiled loop over the cases:
scipy's DOP853 (the same tableau, step-size control, initial step, dense
output and error norm), scipy's event handling (sign changes of the event
functions at the step ends with their direction, roots by Brent's method on
the dense output to ``4 eps`` in units of ``T = X/v0``, terminal events cut
the step), the same series start, scales, horizon, work bound and the same
no-rebound proof (the energy tests of ``settle_events``, with the bounded
Brent minimisation of scipy for the least energy on the curve ``F = 0``).
The force laws are compiled and chosen by an integer code with a parameter
row per case (no Python callback):

========  ==========================================  =========================
law       parameters ``P``                            model
========  ==========================================  =========================
``0``     ``K, C, n, p``                              :math:`F = Kx^n + Cx^p\dot x`
``1``     ``A, n, g_inf, g_1..g_nb, tau_1..tau_nb``   QLV, :math:`F_e = Ax^n`
``2``     ``A, B, g_inf, g_1..g_nb, tau_1..tau_nb``   QLV, :math:`F_e = A(e^{Bx}-1)`
========  ==========================================  =========================

A case the kernel does not finish the way the reference would -- scales out
of the double range, the horizon reached, the work bound exceeded, a rebound
velocity below the resolution, a failed step or root bracket, or a
non-rebounding decay that the reference integrates with Radau (stiff) -- is
returned with ``status != 0``; the caller solves it with the reference
(which then raises its error or gives its result).

:func:`solve` returns the six characteristics and the end state of every
case and, given query times, the state there (for the histories).
"""

from __future__ import annotations

import math

import numpy as np

from .._accel import enabled, njit
from . import _kernel_laws as _L
__all__ = ["solve", "LAW_POINT", "LAW_QLV_POWER", "LAW_QLV_EXP"]

from ._kernel_laws import (A_, B_, D_, E3_, E5_, EPS, NS, NSCAL, OK, FALLBACK_HORIZON,
                           FALLBACK_RESOLVE, FALLBACK_ROOT, FALLBACK_STEP, FALLBACK_STIFF,
                           FALLBACK_WORK, ATOL_SCALE, RTOL, MAX_RHS_EVALS, E_RESOLVE,
                           LAW_POINT, LAW_QLV_POWER, LAW_QLV_EXP)

_KERNELS = ("_ev", "_force", "_rhs", "_series", "_setup", "_stiff", "_brent_next")


def _bind():
    """Compile (or load from the cache) the laws module first, then use its
    compiled functions here (the accelerator compiles a module's own kernels
    together; the laws are another module)."""
    if enabled():
        _L._force(0, np.zeros(4), 0, np.zeros(2))
    g = globals()
    for name in _KERNELS:
        g[name] = getattr(_L, name)


_bind()


@njit(error_model="numpy")
def _stages(lo, hi, law, P, nb, m, g, unit, y, h, K, yt, tmp, nst):
    """The Runge--Kutta stages ``lo .. hi - 1`` (rows of ``K``) from ``y``, step ``h``."""
    for st in range(lo, hi):
        for j in range(nst):
            acc = 0.0
            for q in range(st):
                acc += K[q, j] * A_[st, q]
            yt[j] = y[j] + acc * h
        _rhs(law, P, nb, m, g, unit, yt, tmp)
        for j in range(nst):
            K[st, j] = tmp[j]


@njit(error_model="numpy")
def _dense(Fd, y_old, x, nst, out):
    """scipy's Dop853DenseOutput at the fraction x of the step."""
    for j in range(nst):
        yy = 0.0
        for i in range(7):
            yy += Fd[6 - i, j]
            if i % 2 == 0:
                yy *= x
            else:
                yy *= 1.0 - x
        out[j] = yy + y_old[j]


@njit(error_model="numpy")
def _ev_at(kind, law, P, nb, m, g, S, Fd, y_old, s_old, h, s, nst, tmp):
    _dense(Fd, y_old, (s - s_old) / h, nst, tmp)
    return _ev(kind, law, P, nb, m, g, S, tmp)


@njit(error_model="numpy")
def _event_root(kind, law, P, nb, m, g, S, Fd, y_old, s_old, h, xa, xb, nst, tmp):
    """scipy's brentq (xtol = rtol = 4 eps) of an event on the dense output;
    nan where the bracket has no sign change."""
    xtol = rtol = 4 * EPS
    xpre, xcur = xa, xb
    xblk, fblk, spre, scur = 0.0, 0.0, 0.0, 0.0
    fpre = _ev_at(kind, law, P, nb, m, g, S, Fd, y_old, s_old, h, xpre, nst, tmp)
    fcur = _ev_at(kind, law, P, nb, m, g, S, Fd, y_old, s_old, h, xcur, nst, tmp)
    if fpre == 0.0:
        return xpre
    if fcur == 0.0:
        return xcur
    if (fpre < 0.0) == (fcur < 0.0) or math.isnan(fpre) or math.isnan(fcur):
        return math.nan
    for _ in range(100):
        done, xpre, xcur, xblk, fpre, fblk, spre, scur = _brent_next(
            xpre, xcur, xblk, fpre, fcur, fblk, spre, scur, xtol, rtol)
        if done:
            return xcur
        fcur = _ev_at(kind, law, P, nb, m, g, S, Fd, y_old, s_old, h, xcur, nst, tmp)
    return xcur


# ---------------------------------------------------------------------------
# one solve_ivp(DOP853, dense_output=True, events=...) in units of T
# ---------------------------------------------------------------------------
@njit(error_model="numpy")
def _rms(v, scale, nst):
    s = 0.0
    for j in range(nst):
        s += (v[j] / scale[j]) ** 2
    return math.sqrt(s) / math.sqrt(nst)


@njit(error_model="numpy")
def _better(val, t, cand, k):
    """max() by (value, -time) of the reference's candidates."""
    if val > cand[k] or (val == cand[k] and t < cand[k + 1]):
        cand[k] = val
        cand[k + 1] = t


@njit(error_model="numpy")
def _phase(law, P, nb, m, g, S, nst, kinds, nev, nterm_sep, last_term, switch_final, s_start,
           y_start,
           s_bound, atol, rtol, cand, qt, qi, qend, qY, qF, y_out):
    """Integrate from ``s_start`` to the first terminal event or ``s_bound``.

    ``kinds[:nev]`` are the events (the first ``nterm_sep`` and, if
    ``last_term``, the last are terminal, the rest locate the maxima); ``switch_final`` is False when the
    last event only ends this phase (the switch to the settling phase).
    Returns (status, event index, s_end, next query): status 0 horizon, 1
    terminal event, or a FALLBACK code; the end state in ``y_out``; the
    queries ``qt[qi:qend]`` [s] up to the end are evaluated into qY, qF.
    """
    unit = S[0]
    K = np.empty((16, nst))
    y = y_start.copy()
    y_new = np.empty(nst)
    f = np.empty(nst)
    f_new = np.empty(nst)
    yt = np.empty(nst)
    sc = np.empty(nst)
    Fd = np.empty((7, nst))
    tmp = np.empty(nst)
    g_old = np.empty(nev)
    g_new = np.empty(nev)
    roots = np.empty(nev)
    idx = np.empty(nev, dtype=np.int64)
    s = s_start
    _rhs(law, P, nb, m, g, unit, y, f)
    calls = 1
    # select_initial_step (order 7)
    for j in range(nst):
        sc[j] = atol[j] + abs(y[j]) * rtol
    d0 = _rms(y, sc, nst)
    d1 = _rms(f, sc, nst)
    interval = abs(s_bound - s)
    h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
    h0 = min(h0, interval)
    for j in range(nst):
        yt[j] = y[j] + h0 * f[j]
    _rhs(law, P, nb, m, g, unit, yt, f_new)
    calls += 1
    for j in range(nst):
        tmp[j] = f_new[j] - f[j]
    d2 = _rms(tmp, sc, nst) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / 8.0)
    h_abs = min(100 * h0, h1, interval)
    for e in range(nev):
        g_old[e] = _ev(kinds[e], law, P, nb, m, g, S, y)
    k_q = qi
    while True:
        min_step = 10 * abs(np.nextafter(s, np.inf) - s)
        if h_abs < min_step:
            h_abs = min_step
        accepted = False
        rejected = False
        h = 0.0
        s_new = s
        while not accepted:
            if h_abs < min_step:
                return FALLBACK_STEP, -1, s, k_q
            h = h_abs
            s_new = s + h
            if s_new - s_bound > 0:
                s_new = s_bound
            h = s_new - s
            h_abs = abs(h)
            for j in range(nst):
                K[0, j] = f[j]
            _stages(1, NS, law, P, nb, m, g, unit, y, h, K, yt, tmp, nst)
            for j in range(nst):
                acc = 0.0
                for q in range(NS):
                    acc += K[q, j] * B_[q]
                y_new[j] = y[j] + h * acc
            _rhs(law, P, nb, m, g, unit, y_new, f_new)
            for j in range(nst):
                K[NS, j] = f_new[j]
            calls += NS
            if calls > MAX_RHS_EVALS:
                return FALLBACK_WORK, -1, s, k_q
            e5 = 0.0
            e3 = 0.0
            for j in range(nst):
                scj = atol[j] + max(abs(y[j]), abs(y_new[j])) * rtol
                a5 = 0.0
                a3 = 0.0
                for q in range(NS + 1):
                    a5 += K[q, j] * E5_[q]
                    a3 += K[q, j] * E3_[q]
                e5 += (a5 / scj) ** 2
                e3 += (a3 / scj) ** 2
            if e5 == 0 and e3 == 0:
                err = 0.0
            else:
                err = abs(h) * e5 / math.sqrt((e5 + 0.01 * e3) * nst)
            if not math.isfinite(err):
                return FALLBACK_STEP, -1, s, k_q
            if err < 1:
                if err == 0:
                    factor = 10.0
                else:
                    factor = min(10.0, 0.9 * err ** (-1.0 / 8.0))
                if rejected:
                    factor = min(1.0, factor)
                h_abs *= factor
                accepted = True
            else:
                h_abs *= max(0.2, 0.9 * err ** (-1.0 / 8.0))
                rejected = True
        finished = s_new - s_bound >= 0
        # dense output (three more stages)
        _stages(NS + 1, 16, law, P, nb, m, g, unit, y, h, K, yt, tmp, nst)
        calls += 3
        if calls > MAX_RHS_EVALS:
            return FALLBACK_WORK, -1, s, k_q
        for j in range(nst):
            dy = y_new[j] - y[j]
            Fd[0, j] = dy
            Fd[1, j] = h * f[j] - dy
            Fd[2, j] = 2 * dy - h * (f_new[j] + f[j])
            for r in range(4):
                acc = 0.0
                for q in range(16):
                    acc += D_[r, q] * K[q, j]
                Fd[3 + r, j] = h * acc
        # events
        na = 0
        for e in range(nev):
            g_new[e] = _ev(kinds[e], law, P, nb, m, g, S, y_new)
            if g_old[e] >= 0 and g_new[e] <= 0:
                rt = _event_root(kinds[e], law, P, nb, m, g, S, Fd, y, s, h, s, s_new,
                                 nst, tmp)
                if math.isnan(rt):
                    return FALLBACK_ROOT, -1, s, k_q
                # insertion in time order (stable)
                pos = na
                while pos > 0 and roots[pos - 1] > rt:
                    roots[pos] = roots[pos - 1]
                    idx[pos] = idx[pos - 1]
                    pos -= 1
                roots[pos] = rt
                idx[pos] = e
                na += 1
        term = -1
        for a in range(na):
            e = idx[a]
            if e < nterm_sep or (last_term and e == nev - 1):
                term = a
                break
        nrec = na if term < 0 else term + 1
        s_term = roots[term] if term >= 0 else s_new
        t_term = s_term * unit
        final = term >= 0 and (idx[term] < nterm_sep or switch_final)
        for a in range(nrec):
            e = idx[a]
            kd = kinds[e]
            if kd == 3 or kd == 4:
                te = roots[a] * unit
                if final and not te < t_term:
                    continue
                _dense(Fd, y, (roots[a] - s) / h, nst, tmp)
                if kd == 3:
                    _better(tmp[0], te, cand, 0)
                else:
                    _better(_force(law, P, nb, tmp), te, cand, 2)
        for e in range(nev):
            g_old[e] = g_new[e]
        if term >= 0:
            while k_q < qend and qt[k_q] <= t_term:
                _dense(Fd, y, (qt[k_q] / unit - s) / h, nst, tmp)
                for j in range(nst):
                    qY[k_q, j] = tmp[j]
                qF[k_q] = _force(law, P, nb, tmp)
                k_q += 1
            _dense(Fd, y, (s_term - s) / h, nst, y_out)
            return 1, idx[term], s_term, k_q
        while k_q < qend and qt[k_q] / unit <= s_new:
            _dense(Fd, y, (qt[k_q] / unit - s) / h, nst, tmp)
            for j in range(nst):
                qY[k_q, j] = tmp[j]
            qF[k_q] = _force(law, P, nb, tmp)
            k_q += 1
        if finished:
            for j in range(nst):
                y_out[j] = y_new[j]
            return 0, -1, s_new, k_q
        s = s_new
        for j in range(nst):
            y[j] = y_new[j]
            f[j] = f_new[j]


# ---------------------------------------------------------------------------
# one case, all cases
# ---------------------------------------------------------------------------
@njit(error_model="numpy")
def _case(law, P, nb, m, v0, g, sepforce, ch, yend, qt, q0, q1, qY, qF):
    """Solve one case (ode.integrate); returns (status, t_end [s], settled)."""
    nst = 2 + (0 if law == LAW_POINT else nb)
    S = np.zeros(NSCAL)
    y0 = np.empty(nst)
    scale = np.empty(nst)
    tail = np.zeros(nst)
    work = np.empty(nst)
    st = _setup(law, P, nb, m, v0, g, sepforce, S, y0, scale, tail, work)
    if st != OK:
        return st, math.nan, False
    unit, t0, horizon = S[0], S[1], S[2]
    atol = np.empty(nst)
    for j in range(nst):
        atol[j] = ATOL_SCALE * scale[j] * (RTOL / RTOL)
    # events: separation (terminal), x max, F max, [settle (terminal)]
    kinds = np.empty(5, dtype=np.int64)
    nsep = 1
    if law == LAW_POINT:
        kinds[0] = 0
        if sepforce and P[1] > 0:
            kinds[1] = 1
            nsep = 2
    else:
        kinds[0] = 2 if sepforce else 0
    kinds[nsep] = 3
    kinds[nsep + 1] = 4
    settle = S[6] > 0
    nev = nsep + 2
    if settle:
        kinds[nev] = 5
        nev += 1
    # candidates of the maxima: (x, t), (F, t)
    cand = np.zeros(4)
    for j in range(nst):
        work[j] = 0.0
    work[1] = v0
    cand[2] = _force(law, P, nb, work)
    _better(_force(law, P, nb, y0), t0, cand, 2)
    # the series part of the queries
    k = q0
    while k < q1 and qt[k] < t0:
        _series(law, P, nb, m, v0, g, S[3], S[4], qt[k], work)
        for j in range(nst):
            qY[k, j] = work[j]
        qF[k] = _force(law, P, nb, work)
        k += 1
    t_bound = t0 + horizon
    y1 = np.empty(nst)
    ph, ev, s_end, k = _phase(law, P, nb, m, g, S, nst, kinds, nev, nsep, settle, False,
                              t0 / unit, y0, t_bound / unit, atol, RTOL, cand, qt, k, q1,
                              qY, qF, y1)
    if ph >= 2:
        return ph, math.nan, False
    if ph == 0:
        return FALLBACK_HORIZON, math.nan, False
    trapped = settle and ev == nev - 1
    rebound = not trapped
    if trapped:
        if _stiff(law, P, nb, m, S):
            return FALLBACK_STIFF, math.nan, False
        kinds[nev - 1] = 6
        ta = s_end * unit
        y2 = y1.copy()
        ph, ev, s_end, k = _phase(law, P, nb, m, g, S, nst, kinds, nev, nsep, True, True,
                                  ta / unit, y2, t_bound / unit, atol, RTOL, cand, qt, k,
                                  q1, qY, qF, y1)
        if ph >= 2:
            return ph, math.nan, False
        if ph == 0:
            return FALLBACK_HORIZON, math.nan, False
        rebound = ev < nsep
    t_end = s_end * unit
    if rebound:
        e = -y1[1] / v0
        if not e > E_RESOLVE:
            return FALLBACK_RESOLVE, math.nan, False
        _better(y1[0], t_end, cand, 0)
        _better(_force(law, P, nb, y1), t_end, cand, 2)
        ch[0], ch[1] = t_end, e
    else:
        _better(S[7], math.inf, cand, 0)
        _better(S[8], math.inf, cand, 2)
        ch[0], ch[1] = math.inf, 0.0
    ch[2], ch[3], ch[4], ch[5] = cand[0], cand[1], cand[2], cand[3]
    for j in range(nst):
        yend[j] = y1[j] if rebound else tail[j]
    # the queries after the end: the state at the end (or the equilibrium)
    while k < q1:
        for j in range(nst):
            qY[k, j] = y1[j] if (rebound or qt[k] <= t_end) else tail[j]
        qF[k] = _force(law, P, nb, qY[k])
        k += 1
    return OK, t_end, not rebound


@njit(error_model="numpy")
def _solve_all(law, P, nb, m, v0, g, sepforce, qptr, qt, ch, status, tend, settled,
               yend, qY, qF):
    for i in range(P.shape[0]):
        st, te, se = _case(law, P[i], nb, m[i], v0[i], g[i], sepforce, ch[i], yend[i], qt,
                           qptr[i], qptr[i + 1], qY, qF)
        status[i] = st
        tend[i] = te
        settled[i] = se


def solve(law, P, nb, m, v0, g, separation, qptr=None, qt=None):
    """Solve the cases ``P`` (N, npar) of one law (module docstring) with the
    masses, velocities, gravities ``m, v0, g`` (N,) [kg, m/s, m/s^2].

    ``qptr`` (N + 1,) and ``qt`` (sorted within each case [s]): query times,
    case ``i`` at ``qt[qptr[i]:qptr[i+1]]``.  Returns a dict: ``ch`` (N, 6)
    (duration, restitution, max_displacement, time_of_max_displacement,
    max_force, time_of_max_force), ``status`` (N,) (0 = solved, else the
    reference must solve the case), ``t_end`` [s], ``settled`` (no rebound),
    ``y_end`` (N, nstate) (the state at separation or the equilibrium),
    ``qY`` (nq, nstate) and ``qF`` (nq,) the state and force at the queries.
    """
    P = np.ascontiguousarray(P, dtype=np.float64)
    N = P.shape[0]
    nst = 2 + (0 if law == LAW_POINT else nb)
    if qptr is None:
        qptr = np.zeros(N + 1, dtype=np.int64)
        qt = np.zeros(0)
    qptr = np.ascontiguousarray(qptr, dtype=np.int64)
    qt = np.ascontiguousarray(qt, dtype=np.float64)
    nq = qt.size
    out = dict(ch=np.full((N, 6), np.nan), status=np.zeros(N, dtype=np.int64),
               t_end=np.full(N, np.nan), settled=np.zeros(N, dtype=np.bool_),
               y_end=np.full((N, nst), np.nan), qY=np.full((nq, nst), np.nan),
               qF=np.full(nq, np.nan))
    _solve_all(int(law), P, int(nb), np.ascontiguousarray(m, dtype=np.float64),
               np.ascontiguousarray(v0, dtype=np.float64),
               np.ascontiguousarray(g, dtype=np.float64), separation == "force", qptr, qt,
               out["ch"], out["status"], out["t_end"], out["settled"], out["y_end"],
               out["qY"], out["qF"])
    return out



def force_np(law, P, nb, Y):
    """``system.force`` for states ``Y`` (nstate, ...) of cases ``P`` (npar, ...)."""
    x, v = Y[0], Y[1]
    with np.errstate(all="ignore"):
        if law == LAW_POINT:
            K, C, n, p = P[0], P[1], P[2], P[3]
            F = K * np.where(n == 0, 1.0, np.sign(x) * np.abs(x) ** n)
            return F + C * np.where(p == 0, 1.0, np.sign(x) * np.abs(x) ** p) * v
        if law == LAW_QLV_POWER:
            fe = P[0] * np.where(P[1] == 0, 1.0, np.sign(x) * np.abs(x) ** P[1])
        else:
            fe = P[0] * np.expm1(P[1] * x)
        F = P[2] * fe
        for j in range(nb):
            F = F + P[3 + j] * (fe - Y[2 + j])
        return F


class KernelSolution:
    """Contact-phase histories of impacts solved by :func:`solve` (the impact
    protocol: ``history(t, which)`` with ``t`` (N, M)).

    The kernel keeps no dense output: a history integrates the cases again
    (the same steps) with the query times; a case whose times are all 0 or
    at or after its separation needs no integration (the start state, the
    state at separation).  Cases solved by the reference (``ref``: index ->
    :class:`~viscoimpact.solvers.ode._Case`) use its dense output.
    """

    def __init__(self, law, P, nb, m, v0, g, separation, res, ref):
        self.law, self.P, self.nb = law, P, nb
        self.m, self.v0, self.g, self.separation = m, v0, g, separation
        self.t_end, self.settled = res["t_end"], res["settled"]
        self.y_end = res["y_end"]
        self.ref = ref
        self.cases = None

    @property
    def N(self):
        return self.P.shape[0]

    def states(self, t, cases=None):
        """(Y (nstate, R, M), F (R, M)) at times ``t`` (R, M) [s] of the
        cases ``cases`` (R,) (default: every case, R = N; a case may repeat)."""
        idx = np.arange(self.N) if cases is None else np.asarray(cases, dtype=np.int64)
        t = np.asarray(t, float)
        t = np.broadcast_to(t, (idx.size, t.shape[-1]))
        R, M = t.shape
        nst = self.y_end.shape[1]
        Y = np.empty((nst, R, M))
        F = np.empty((R, M))
        kern = np.ones(R, dtype=bool)
        for r, i in enumerate(idx):
            case = self.ref.get(int(i))
            if case is not None:
                kern[r] = False
                Yi = case.state(t[r])
                Y[:, r] = Yi
                F[r] = case.system.force(Yi)
        # no integration for times 0 (the start state) and at or after the end
        # of a rebound (the state at separation)
        te = np.where(self.settled, np.inf, self.t_end)[idx]
        after = t >= te[:, None]
        late = kern & np.all(after | (t == 0), axis=1)
        if late.any():
            il = idx[late]
            y_at0 = np.zeros((nst, il.size, 1))
            y_at0[1] = self.v0[il][:, None]
            Y[:, late] = np.where(after[late][None], self.y_end[il].T[:, :, None], y_at0)
            F[late] = force_np(self.law, self.P[il].T[:, :, None], self.nb, Y[:, late])
        run = np.nonzero(kern & ~late)[0]
        if run.size:
            ir = idx[run]
            tr = t[run]
            order = np.argsort(tr, axis=1, kind="stable")
            ts = np.take_along_axis(tr, order, axis=1)
            qptr = np.arange(run.size + 1, dtype=np.int64) * M
            res = solve(self.law, self.P[ir], self.nb, self.m[ir], self.v0[ir],
                        self.g[ir], self.separation, qptr, ts.reshape(-1))
            if np.any(res["status"]):                 # pragma: no cover - deterministic
                raise RuntimeError("the kernel did not reproduce its own integration")
            qY = res["qY"].reshape(run.size, M, nst)
            qF = res["qF"].reshape(run.size, M)
            inv = np.argsort(order, axis=1)
            Y[:, run] = np.take_along_axis(qY, inv[:, :, None], axis=1).transpose(2, 0, 1)
            F[run] = np.take_along_axis(qF, inv, axis=1)
        return Y, F

    def history(self, t, which):
        if which not in ("x", "v", "F"):
            raise ValueError(f"which must be 'x', 'v' or 'F', got {which!r}")
        Y, F = self.states(t)
        return {"x": Y[0], "v": Y[1]}.get(which, F)
