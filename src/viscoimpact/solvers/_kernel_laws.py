"""The compiled force laws and the set-up of one case for
:mod:`viscoimpact.solvers._kernel_ode` (issue 17): the scales, series start,
horizon, the no-rebound proof's constants (``PointSystem``/``QLVSystem`` and
``settle_events`` of :mod:`viscoimpact.solvers.ode`, line by line), the
right-hand sides, forces and event functions chosen by an integer law code.

numba's disk cache is keyed per source file: the cached functions of
``_kernel_ode`` contain compiled copies of these, so after an edit here touch
``_kernel_ode.py`` too (or delete its ``__pycache__/_kernel_ode.*.nb?``).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate._ivp import dop853_coefficients as _dc

from .._accel import njit
# the constants of the reference solvers.ode (one definition; numba freezes
# them into the compiled code: after editing them there, touch this module)
from .ode import (ATOL_SCALE, E_RESOLVE, HORIZON, HORIZON_FLUID, MAX_RHS_EVALS, RTOL,
                  SERIES_EPS, SETTLE_TOL, STIFF_RATIO)
from .ode import _TINY as TINY

LAW_POINT, LAW_QLV_POWER, LAW_QLV_EXP = 0, 1, 2

EPS = float(np.finfo(float).eps)

# status codes (0 = done)
OK, FALLBACK_SCALES, FALLBACK_STIFF, FALLBACK_WORK, FALLBACK_HORIZON, \
    FALLBACK_RESOLVE, FALLBACK_STEP, FALLBACK_ROOT = range(8)

# DOP853 (scipy.integrate._ivp.dop853_coefficients)
NS = _dc.N_STAGES
A_ = np.ascontiguousarray(_dc.A, dtype=np.float64)
B_ = np.ascontiguousarray(_dc.B, dtype=np.float64)
C_ = np.ascontiguousarray(_dc.C, dtype=np.float64)
E3_ = np.ascontiguousarray(_dc.E3, dtype=np.float64)
E5_ = np.ascontiguousarray(_dc.E5, dtype=np.float64)
D_ = np.ascontiguousarray(_dc.D, dtype=np.float64)
# the grid of the least energy on F = 0 (PointSystem.settle_events)
UGRID = np.concatenate([np.geomspace(1e-12, 1e-2, 400), np.linspace(1e-2, 1.0, 2000)])


# ---------------------------------------------------------------------------
# scalar helpers (as in solvers.ode)
# ---------------------------------------------------------------------------
@njit(error_model="numpy")
def _spow(x, a):
    if a == 0.0:
        return 1.0
    r = abs(x) ** a
    return r if x >= 0.0 else -r


@njit(error_model="numpy")
def _spow_sign(x, a):
    """numpy's ``sign(x) * |x|**a`` (``_spow_arr``), 1 for a == 0."""
    if a == 0.0:
        return 1.0
    s = 1.0 if x > 0.0 else (-1.0 if x < 0.0 else 0.0)
    return s * abs(x) ** a


@njit(error_model="numpy")
def _mono(direct, b1, e1, b2, e2, b3, e3, b4, e4, nb):
    """solvers.ode._monomial: ``direct`` or the product of ``nb`` powers in logs."""
    if math.isfinite(direct) and direct > 0.0:
        return direct
    bs = (b1, b2, b3, b4)
    es = (e1, e2, e3, e4)
    s = 0.0
    for i in range(nb):
        b = bs[i]
        if not (b > 0.0) or not math.isfinite(b):
            return math.nan
        s += es[i] * math.log(b)
    return math.exp(s) if s < 709.78 else math.inf


@njit(error_model="numpy")
def _energy_scale(K, n, m, v0):
    a = 1.0 / (n + 1.0)
    return _mono(((n + 1.0) * m * v0 * v0 / (2.0 * K)) ** a,
                 (n + 1.0) / 2.0, a, m, a, v0, 2.0 * a, K, -a, 4)


@njit(error_model="numpy")
def _spring_time(K, n, m, v0):
    a = 1.0 / (n + 1.0)
    return _mono((m / (K * v0 ** (n - 1.0))) ** a, m, a, K, -a, v0, -(n - 1.0) * a,
                 1.0, 0.0, 3)


@njit(error_model="numpy")
def _damper_time(C, p, m, v0):
    a = 1.0 / (p + 1.0)
    return _mono((m / (C * v0 ** p)) ** a, m, a, C, -a, v0, -p * a, 1.0, 0.0, 3)


@njit(error_model="numpy")
def _series_start(m, v0, g, K, n, C, p, ti):
    eps = SERIES_EPS
    a = 1.0 / (n + 1.0)
    best = _mono((eps * m / (K * v0 ** (n - 1.0))) ** a, eps, a, m, a, K, -a,
                 v0, -(n - 1.0) * a, 4)
    if C > 0.0:
        b = 1.0 / (p + 1.0)
        c2 = _mono((eps * m / (C * v0 ** p)) ** b, eps, b, m, b, C, -b, v0, -p * b, 4)
        best = min(best, c2)
    for j in range(ti.size):
        best = min(best, eps * ti[j])
    if g > 0:
        best = min(best, eps * v0 / g)
    return best


@njit(error_model="numpy")
def _series_terms(t, dv, dx, a, v0, tau):
    if not (math.isfinite(dv) and math.isfinite(dx)) or (dv == 0.0 and t > 0.0):
        u = (t / tau) ** a
        dv = v0 * u / a
        dx = v0 * t * u / (a * (a + 1.0))
    return dv, dx


@njit(error_model="numpy")
def _excess(u, a):
    if abs(u) < 1e-2:
        s = 0.0
        term = a * (a - 1.0) / 2.0 * u * u
        k = 2
        while k < 12:
            s += term
            term *= (a - k) / (k + 1) * u
            k += 1
        return s
    return max(1.0 + u, 0.0) ** a - 1.0 - a * u


@njit(error_model="numpy")
def _is_int(a):
    return math.isfinite(a) and math.floor(a) == a


# ---------------------------------------------------------------------------
# the laws
# ---------------------------------------------------------------------------
@njit(error_model="numpy")
def _fe(law, P, x):
    """QLV elastic response F_e(x) (the scalar ``el.f``)."""
    if law == LAW_QLV_POWER:
        return P[0] * _spow(x, P[1])
    return P[0] * math.expm1(P[1] * x)


@njit(error_model="numpy")
def _fe_arr(law, P, x):
    """``el.f_arr`` (numpy's sign for the power law)."""
    if law == LAW_QLV_POWER:
        return P[0] * _spow_sign(x, P[1])
    return P[0] * math.expm1(P[1] * x)


@njit(error_model="numpy")
def _dfe(law, P, x):
    if law == LAW_QLV_POWER:
        return P[1] * P[0] * max(x, TINY) ** (P[1] - 1.0)
    return P[0] * P[1] * math.exp(P[1] * x)


@njit(error_model="numpy")
def _rhs(law, P, nb, m, g, unit, y, out):
    x, v = y[0], y[1]
    if law == LAW_POINT:
        K, C, n, p = P[0], P[1], P[2], P[3]
        F = K * _spow(x, n)
        if C != 0.0:
            F += C * _spow(x, p) * v
        out[0] = unit * v
        out[1] = unit * (g - F / m)
        return
    fe = _fe(law, P, x)
    F = P[2] * fe
    out[0] = unit * v
    for j in range(nb):
        z = y[2 + j]
        F += P[3 + j] * (fe - z)
        out[2 + j] = unit * ((fe - z) / P[3 + nb + j])
    out[1] = unit * (g - F / m)


@njit(error_model="numpy")
def _force(law, P, nb, y):
    """``system.force`` of one state."""
    x, v = y[0], y[1]
    if law == LAW_POINT:
        F = P[0] * _spow_sign(x, P[2])
        if P[1] != 0.0:
            F = F + P[1] * _spow_sign(x, P[3]) * v
        return F
    fe = _fe_arr(law, P, x)
    F = P[2] * fe
    for j in range(nb):
        F = F + P[3 + j] * (fe - y[2 + j])
    return F


@njit(error_model="numpy")
def _dforce(law, P, nb, m, g, y):
    x, v = y[0], y[1]
    if law == LAW_POINT:
        K, C, n, p = P[0], P[1], P[2], P[3]
        xe = max(x, TINY)
        F = K * xe ** n + C * xe ** p * v
        a = g - F / m
        fx = n * K * xe ** (n - 1.0)
        if C != 0.0 and p != 0.0:
            fx += p * C * xe ** (p - 1.0) * v
        return fx * v + C * xe ** p * a
    fe = _fe(law, P, x)
    gs = 0.0
    for j in range(nb):
        gs += P[3 + j]
    out = (P[2] + gs) * _dfe(law, P, x) * v
    for j in range(nb):
        out -= P[3 + j] * (fe - y[2 + j]) / P[3 + nb + j]
    return out


@njit(error_model="numpy")
def _series(law, P, nb, m, v0, g, tK, tC, t, out):
    """``system.series`` at one time ``t`` [s] (first-order series start)."""
    if law == LAW_POINT:
        K, C, n, p = P[0], P[1], P[2], P[3]
        sv, sx = _series_terms(t, K * v0 ** n * t ** (n + 1) / (m * (n + 1)),
                               K * v0 ** n * t ** (n + 2) / (m * (n + 1) * (n + 2)),
                               n + 1.0, v0, tK)
        dv = g * t - sv
        dx = 0.5 * g * t * t - sx
        if C != 0.0:
            cv, cx = _series_terms(
                t, C * v0 ** (p + 1) * t ** (p + 1) / (m * (p + 1)),
                C * v0 ** (p + 1) * t ** (p + 2) / (m * (p + 1) * (p + 2)),
                p + 1.0, v0, tC)
            dv = dv - cv
            dx = dx - cx
        out[0] = v0 * t + dx
        out[1] = v0 + dv
        return
    A, n = P[0], P[1]
    dv, dx = _series_terms(t, A * v0 ** n * t ** (n + 1) / (n + 1) / m,
                           A * v0 ** n * t ** (n + 2) / ((n + 1) * (n + 2)) / m,
                           n + 1.0, v0, tK)
    out[0] = v0 * t + 0.5 * g * t * t - dx
    out[1] = v0 + g * t - dv
    I1 = A * v0 ** n * t ** (n + 1) / (n + 1)
    if not math.isfinite(I1):
        I1 = m * dv
    for j in range(nb):
        out[2 + j] = I1 / P[3 + nb + j]


# ---------------------------------------------------------------------------
# root finding and minimisation (scipy's brentq and bounded Brent)
# ---------------------------------------------------------------------------
@njit(error_model="numpy")
def _brent_next(xpre, xcur, xblk, fpre, fcur, fblk, spre, scur, xtol, rtol):
    """One iteration of scipy's brentq (its C code, ``brentq.c``) after ``fcur
    = f(xcur)``: returns ``(done, xpre, xcur, xblk, fpre, fblk, spre, scur)``;
    done: ``xcur`` is the root, else evaluate ``f`` at the new ``xcur``."""
    if fpre != 0.0 and fcur != 0.0 and (fpre < 0.0) != (fcur < 0.0):
        xblk, fblk = xpre, fpre
        spre = scur = xcur - xpre
    if abs(fblk) < abs(fcur):
        xpre, xcur, xblk = xcur, xblk, xcur
        fpre, fcur, fblk = fcur, fblk, fcur
    delta = (xtol + rtol * abs(xcur)) / 2
    sbis = (xblk - xcur) / 2
    if fcur == 0.0 or abs(sbis) < delta:
        return True, xpre, xcur, xblk, fpre, fblk, spre, scur
    if abs(spre) > delta and abs(fcur) < abs(fpre):
        if xpre == xblk:
            stry = -fcur * (xcur - xpre) / (fcur - fpre)
        else:
            dpre = (fpre - fcur) / (xpre - xcur)
            dblk = (fblk - fcur) / (xblk - xcur)
            stry = -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre))
        if 2 * abs(stry) < min(abs(spre), 3 * abs(sbis) - delta):
            spre, scur = scur, stry
        else:
            spre, scur = sbis, sbis
    else:
        spre, scur = sbis, sbis
    xpre, fpre = xcur, fcur
    if abs(scur) > delta:
        xcur += scur
    else:
        xcur += delta if sbis > 0 else -delta
    return False, xpre, xcur, xblk, fpre, fblk, spre, scur


@njit(error_model="numpy")
def _exp_scale_fun(y, r):
    return math.expm1(y) - y - r


@njit(error_model="numpy")
def _brent_exp(r, xa, xb, xtol, rtol):
    """scipy.optimize.brentq of expm1(y) - y - r on [xa, xb] (ExpEl.energy_scale)."""
    xpre, xcur = xa, xb
    xblk, fblk, spre, scur = 0.0, 0.0, 0.0, 0.0
    fpre = _exp_scale_fun(xpre, r)
    fcur = _exp_scale_fun(xcur, r)
    if fpre == 0.0:
        return xpre
    if fcur == 0.0:
        return xcur
    if (fpre < 0.0) == (fcur < 0.0):
        return math.nan
    for _ in range(100):
        done, xpre, xcur, xblk, fpre, fblk, spre, scur = _brent_next(
            xpre, xcur, xblk, fpre, fcur, fblk, spre, scur, xtol, rtol)
        if done:
            return xcur
        fcur = _exp_scale_fun(xcur, r)
    return xcur


@njit(error_model="numpy")
def _phi(x, m, g, K, C, n, p):
    return 0.5 * m * (K / C) ** 2 * x ** (2 * (n - p)) - m * g * x + K * x ** (n + 1) / (n + 1)


@njit(error_model="numpy")
def _fminbound_phi(x1, x2, xatol, m, g, K, C, n, p):
    """scipy's bounded Brent minimisation (minimize_scalar, 'bounded') of phi."""
    sqrt_eps = math.sqrt(2.2e-16)
    golden_mean = 0.5 * (3.0 - math.sqrt(5.0))
    a, b = x1, x2
    fulc = a + golden_mean * (b - a)
    nfc, xf = fulc, fulc
    rat = e = 0.0
    x = xf
    fx = _phi(x, m, g, K, C, n, p)
    num = 1
    ffulc = fnfc = fx
    xm = 0.5 * (a + b)
    tol1 = sqrt_eps * abs(xf) + xatol / 3.0
    tol2 = 2.0 * tol1
    while abs(xf - xm) > (tol2 - 0.5 * (b - a)):
        golden = True
        if abs(e) > tol1:
            golden = False
            r = (xf - nfc) * (fx - ffulc)
            q = (xf - fulc) * (fx - fnfc)
            pp = (xf - fulc) * q - (xf - nfc) * r
            q = 2.0 * (q - r)
            if q > 0.0:
                pp = -pp
            q = abs(q)
            r = e
            e = rat
            if abs(pp) < abs(0.5 * q * r) and pp > q * (a - xf) and pp < q * (b - xf):
                rat = (pp + 0.0) / q
                x = xf + rat
                if (x - a) < tol2 or (b - x) < tol2:
                    d = xm - xf
                    si = (1.0 if d > 0 else (-1.0 if d < 0 else 0.0)) + (1.0 if d == 0 else 0.0)
                    rat = tol1 * si
            else:
                golden = True
        if golden:
            if xf >= xm:
                e = a - xf
            else:
                e = b - xf
            rat = golden_mean * e
        si = (1.0 if rat > 0 else (-1.0 if rat < 0 else 0.0)) + (1.0 if rat == 0 else 0.0)
        x = xf + si * max(abs(rat), tol1)
        fu = _phi(x, m, g, K, C, n, p)
        num += 1
        if fu <= fx:
            if x >= xf:
                a = xf
            else:
                b = xf
            fulc, ffulc = nfc, fnfc
            nfc, fnfc = xf, fx
            xf, fx = x, fu
        else:
            if x < xf:
                a = x
            else:
                b = x
            if fu <= fnfc or nfc == xf:
                fulc, ffulc = nfc, fnfc
                nfc, fnfc = x, fu
            elif fu <= ffulc or fulc == xf or fulc == nfc:
                fulc, ffulc = x, fu
        xm = 0.5 * (a + b)
        tol1 = sqrt_eps * abs(xf) + xatol / 3.0
        tol2 = 2.0 * tol1
        if num >= 500:
            break
    return fx


# ---------------------------------------------------------------------------
# the set-up of one case (PointSystem / QLVSystem.__init__, check_scales,
# settle_events)
# ---------------------------------------------------------------------------
# S: 0 unit T, 1 t0, 2 horizon, 3 tK, 4 tC, 5 X, 6 has settle events, 7 xs,
#    8 m g, 9 eps (settled), 10 switch offset, 11 Ks (point) / ke (QLV),
#    12 fs (QLV), 13 Emin (point)
NSCAL = 14


@njit(error_model="numpy")
def _pymax(vals, k):
    """Python's max() of the first k values (nan never replaces)."""
    best = vals[0]
    for i in range(1, k):
        if vals[i] > best:
            best = vals[i]
    return best


@njit(error_model="numpy")
def _setup(law, P, nb, m, v0, g, sepforce, S, y0, scale, tail, work):
    """Fill S, y0, scale, tail; OK or FALLBACK_SCALES."""
    nst = 2 + (0 if law == LAW_POINT else nb)
    times = np.empty(4 + nb)
    S[6] = 0.0
    S[7] = math.nan
    S[8] = m * g
    ti = P[3 + nb:3 + 2 * nb] if law != LAW_POINT else np.empty(0)
    if law == LAW_POINT:
        K, C, n, p = P[0], P[1], P[2], P[3]
        X = _energy_scale(K, n, m, v0)
        T = X / v0
        tK = _spring_time(K, n, m, v0)
        tC = _damper_time(C, p, m, v0) if C > 0 else math.inf
        scale[0], scale[1] = X, v0
        smooth = _is_int(n) and (C == 0.0 or _is_int(p))
        t0 = 0.0 if smooth else _series_start(m, v0, g, K, n, C, p, ti)
        times[0] = T
        k = 1
        if g > 0:
            xs = _mono((m * g / K) ** (1.0 / n), m, 1.0 / n, g, 1.0 / n, K, -1.0 / n,
                       1.0, 0.0, 3)
            S[7] = xs
            times[1] = math.sqrt(xs / g)
            k = 2
            if C > 0:
                cs, ks = C * xs ** p, n * K * xs ** (n - 1.0)
                times[2] = m / cs
                times[3] = cs / ks
                k = 4
                if not (math.isfinite(cs) and math.isfinite(ks)):
                    return FALLBACK_SCALES
        horizon = HORIZON * _pymax(times, k)
    else:
        A = P[0]
        ginf = P[2]
        if law == LAW_QLV_POWER:
            n = P[1]
            X = _energy_scale(A, n, m, v0)
            smooth = _is_int(n)
            tK = _spring_time(A, n, m, v0)
        else:
            B = P[1]
            r = m * v0 * v0 * B / (2.0 * A)
            hi = min(math.sqrt(2.0 * r), 2.0 * math.log1p(r) + 2.0)
            yb = _brent_exp(r, 0.0, hi, 1e-300, 1e-13)
            if not math.isfinite(yb):
                return FALLBACK_SCALES
            X = yb / B
            smooth = True
            n = 1.0
            tK = math.inf
        tC = math.inf
        T = X / v0
        Fs = _fe(law, P, X)
        scale[0], scale[1] = X, v0
        for j in range(nb):
            scale[2 + j] = Fs
        t0 = 0.0 if smooth else _series_start(m, v0, g, A, n, 0.0, 0.0, ti)
        times[0] = T
        for j in range(nb):
            times[1 + j] = ti[j]
        k = 1 + nb
        factor = HORIZON
        if g > 0 and ginf > 0:
            F = m * g / ginf
            if law == LAW_QLV_POWER:
                a = 1.0 / n
                xs = _mono((F / A) ** a, F, a, A, -a, 1.0, 0.0, 1.0, 0.0, 2)
            else:
                xs = math.log1p(F / A) / P[1]
            S[7] = xs
            times[k] = math.sqrt(xs / g)
            k += 1
        elif g > 0:
            factor = HORIZON_FLUID
        horizon = factor * _pymax(times, k)
    S[0], S[1], S[2], S[3], S[4], S[5] = T, t0, horizon, tK, tC, X
    # check_scales
    for val in (X, T, horizon, t0 if t0 > 0 else 1.0):
        if not (math.isfinite(val) and val > 0):
            return FALLBACK_SCALES
    for j in range(nst):
        if not (math.isfinite(scale[j]) and scale[j] > 0):
            return FALLBACK_SCALES
    if t0 > 0:
        _series(law, P, nb, m, v0, g, tK, tC, t0, y0)
    else:
        y0[0] = 0.0
        y0[1] = v0
        for j in range(2, nst):
            y0[j] = 0.0
    _rhs(law, P, nb, m, g, 1.0, y0, work)
    for j in range(nst):
        if not (math.isfinite(y0[j]) and math.isfinite(work[j])):
            return FALLBACK_SCALES
    # the no-rebound proof (settle_events)
    xs = S[7]
    if law == LAW_POINT:
        K, C, n, p = P[0], P[1], P[2], P[3]
        if g > 0 and C > 0:
            E0 = 0.5 * m * v0 * v0
            Emin = -m * g * xs * n / (n + 1.0)
            Ecrit = 0.0
            x0 = 0.0
            a2 = 2 * (n - p)
            if sepforce:
                x0 = ((n + 1.0) * m * g / K) ** (1.0 / n)
                if not math.isfinite(x0):
                    return FALLBACK_SCALES
            if sepforce and a2 <= 1 and 0.5 * m * (K / C) ** 2 * x0 ** (a2 - 1) >= 2 * m * g:
                # phi(x) >= x (0.5 m (K/C)^2 x0^(a2-1) - m g) >= m g x > 0 on (0, x0]
                # (x^a2 >= x x0^(a2-1) for a2 <= 1): the grid and its refinement
                # give min(0, ...) = 0 (Hunt-Crossley: a2 = 0), no need to search
                Ecrit = 0.0
            elif sepforce:
                j = 0
                vj = math.inf
                for i in range(UGRID.size):
                    vi = _phi(x0 * UGRID[i], m, g, K, C, n, p)
                    if math.isnan(vi):
                        return FALLBACK_SCALES
                    if vi < vj:
                        vj = vi
                        j = i
                lo = x0 * UGRID[max(j - 1, 0)]
                hi = x0 * UGRID[min(j + 1, UGRID.size - 1)]
                fmin = _fminbound_phi(lo, hi, 1e-14 * x0, m, g, K, C, n, p)
                if math.isnan(fmin):
                    return FALLBACK_SCALES
                Ecrit = min(0.0, vj, fmin)
            gap = Ecrit - Emin
            if gap > 1e-9 * (abs(E0) + abs(Emin)):
                ks = n * K * xs ** (n - 1.0)
                cs = C * xs ** p
                tol = SETTLE_TOL
                eps = min(0.5 * gap, 0.5 * ks * (tol * xs) ** 2,
                          (tol * m * g) ** 2 / (2.0 * (math.sqrt(ks) + cs / math.sqrt(m)) ** 2))
                S[6] = 1.0
                S[9] = eps
                S[10] = 0.5 * abs(Emin)
                S[11] = K * xs ** (n + 1.0) / (n + 1.0)
                S[13] = Emin
                tail[0], tail[1] = xs, 0.0
    elif math.isfinite(xs):
        ginf = P[2]
        fs = _fe(law, P, xs)
        ke = _dfe(law, P, xs)
        tol = SETTLE_TOL
        eps = min(0.5 * ke * ginf * (tol * xs) ** 2, (tol * m * g) ** 2 / (2.0 * ke))
        Lsep = min((m * g) ** 2 / (2.0 * ke), 0.5 * ke * ginf * xs * xs)
        S[6] = 1.0
        S[9] = eps
        S[10] = 0.01 * Lsep
        S[11] = ke
        S[12] = fs
        tail[0], tail[1] = xs, 0.0
        for j in range(nb):
            tail[2 + j] = fs
    return OK


@njit(error_model="numpy")
def _stiff(law, P, nb, m, S):
    """The reference's test on the linearised modes at the equilibrium."""
    nst = 2 + (0 if law == LAW_POINT else nb)
    J = np.zeros((nst, nst), dtype=np.complex128)
    x = S[7]
    J[0, 1] = 1.0
    if law == LAW_POINT:
        K, C, n, p = P[0], P[1], P[2], P[3]
        xe = max(abs(x), TINY)
        fx = n * K * xe ** (n - 1.0)
        fv = 0.0
        if C != 0.0:
            fv = C * _spow(x, p)
            if p != 0.0:
                fx += p * C * xe ** (p - 1.0) * 0.0
        J[1, 0] = -fx / m
        J[1, 1] = -fv / m
    else:
        d = _dfe(law, P, abs(x))
        gs = 0.0
        for j in range(nb):
            gs += P[3 + j]
        J[1, 0] = -(P[2] + gs) * d / m
        for j in range(nb):
            tj = P[3 + nb + j]
            J[1, 2 + j] = P[3 + j] / m
            J[2 + j, 0] = d / tj
            J[2 + j, 2 + j] = -1.0 / tj
    lam = np.linalg.eigvals(J)
    big = 0.0
    small = math.inf
    for i in range(nst):
        big = max(big, abs(lam[i]))
        small = min(small, abs(lam[i].real))
    return big > STIFF_RATIO * small


# ---------------------------------------------------------------------------
# events
# ---------------------------------------------------------------------------
# kinds: 0 gap x, 1 reduced force F/x^q (point), 2 force (QLV), 3 v (x max),
#        4 dF/dt (F max), 5 switch (energy deep in the well), 6 settled
@njit(error_model="numpy")
def _ev(kind, law, P, nb, m, g, S, y):
    if kind == 0:
        return y[0]
    if kind == 1:
        K, C, n, p = P[0], P[1], P[2], P[3]
        q = min(n, p)
        xe = max(y[0], 0.0)
        a = K * xe ** (n - q) if n > q else K
        b = C * xe ** (p - q) if p > q else C
        return a + b * y[1]
    if kind == 2:
        return _force(law, P, nb, y)
    if kind == 3:
        return y[1]
    if kind == 4:
        return _dforce(law, P, nb, m, g, y)
    if law == LAW_POINT:
        u = y[0] / S[7] - 1.0
        E = 0.5 * m * y[1] ** 2 + S[11] * _excess(u, P[2] + 1.0)
    else:
        xs, ke, fs, ginf = S[7], S[11], S[12], P[2]
        dx = y[0] - xs
        E = 0.5 * m * y[1] ** 2 + 0.5 * ke * ginf * dx * dx
        for j in range(nb):
            h = ke * dx - (y[2 + j] - fs)
            E += 0.5 * P[3 + j] * h * h / ke
    return E - (S[10] if kind == 5 else S[9])


