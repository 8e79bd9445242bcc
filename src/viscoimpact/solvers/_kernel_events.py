"""Compiled per-case event search over exponential sums (issue 17).

A case-by-case port of :func:`viscoimpact.solvers.events.find_events` (the
numpy path, which stays the reference): the same grid (from the same proven
start, :func:`events._proven_start`, geometric near 0, chunks of
``events._CHUNK`` points whose step is capped by the oscillation
step at the start of the chunk), the same bracketing of sign changes, local
minima and maxima, the same safeguarded Newton polish (started at the secant,
stopped one step early where the convergence is shown quadratic: the roots
agree to a few ulp) and the same proofs that no crossing can follow
(:meth:`ExpSum.asymptote_sign_time`) and that the maxima are settled.  Every
history of a case (``x, x', x'', F, F', F''``) is evaluated from one shared
basis per time; where the grid step is the oscillation cap, that basis is
carried from the previous point by a rotation (:func:`_advance`).

The functions take arrays but allocate none: they are compiled without
numba's reference counting (``_nrt=False``), whose atomic increments and
decrements of every array argument were about a quarter of the search's time
(perf, standard solid).

Cases that the numpy path handles by other means are *handed back*
(``status != 0``): an envelope that underflows before the crossing (the numpy
path then searches ``exp(gamma t) F``), a grid that leaves the double range,
and more than ``_MAX_POINTS`` grid points (the numpy path raises there).
"""

from __future__ import annotations

import math

import numpy as np

from .._accel import njit

#: the grid of the numpy path (events._CHUNK, _GROWTH, _MAX_POINTS; not imported:
#: events imports this module; tests/solvers/test_kernel_linear.py holds them equal)
_CHUNK = 16
_GROWTH = 0.5
_MAX_POINTS = 400_000
_EPS = 2.220446049250313e-16
_EPS64 = 64 * _EPS
_TOUCH = 64 * _EPS
_INF = math.inf
_NAN = math.nan

#: status codes
OK, LOST, NONFINITE, TOO_LONG = 0, 1, 2, 3


@njit(error_model="numpy", inline="always", _nrt=False)
def _fmin(a, b):
    # np.minimum: NaN propagates
    if a != a or b != b:
        return _NAN
    return a if a <= b else b


@njit(error_model="numpy", inline="always", _nrt=False)
def _fmax(a, b):
    if a != a or b != b:
        return _NAN
    return a if a >= b else b


@njit(error_model="numpy", inline="always", _nrt=False)
def _sign(x):
    if x > 0.0:
        return 1.0
    if x < 0.0:
        return -1.0
    if x == 0.0:
        return 0.0
    return _NAN


# Packed per-case arrays (few arguments per call: passing many arrays to a
# compiled function costs more than the arithmetic):
#   H (6, 2 + L + 2K): rows x, x', x'', F, F', F''; columns c0, c1, a (L), P (K), Q (K)
#   X (L + 4K): mu (L), beta, w2, gam, smax (K each)
#   B (L + 2K): exp(mu t) (L), the pair basis C~, S~ (K each)


@njit(error_model="numpy", inline="always", _nrt=False)
def _basis(t, X, B, L, K):
    """``exp(mu t)`` and the pair basis of :func:`expsum._pair_basis` at ``t``."""
    for j in range(L):
        B[j] = math.exp(X[j] * t)
    for k in range(K):
        b = X[L + k]
        w = X[L + K + k]
        if w >= 0.0:
            om = math.sqrt(w)
            e = math.exp(-b * t)
            wt = om * t
            B[L + k] = e * math.cos(wt)
            if wt != 0.0:
                B[L + K + k] = e * math.sin(wt) / (om if om != 0.0 else 1.0)
            else:
                B[L + K + k] = e * t
        else:
            om = math.sqrt(-w)
            u = om * t
            if u < 1.0:
                e2 = math.exp(-b * t)
                shc = math.sinh(u) / u if u > 0.0 else 1.0
                B[L + k] = e2 * math.cosh(u)
                B[L + K + k] = e2 * t * shc
            else:
                g = math.exp((om - b) * t)
                em = math.exp(-2.0 * u)
                B[L + k] = g * 0.5 * (1.0 + em)
                B[L + K + k] = g * 0.5 * (1.0 - em) / (om if om > 0.0 else 1.0)


@njit(error_model="numpy", inline="always", _nrt=False)
def _rot(h, X, R, L, K):
    """Factors that carry the basis from ``t`` to ``t + h`` (:func:`_advance`)
    into ``R``: ``exp(mu h)`` (L), then per pair ``exp(-beta h) c`` and
    ``exp(-beta h) s`` (K each) with ``c, s = cos(om h), sin(om h)/om``
    (``cosh``, ``sinh(om h)/om`` for ``w2 < 0``; ``1, h`` for ``w2 = 0``).
    Returns False where a factor is not finite (the caller then evaluates)."""
    for j in range(L):
        R[j] = math.exp(X[j] * h)
    for k in range(K):
        b = X[L + k]
        w = X[L + K + k]
        eb = math.exp(-b * h)
        if w > 0.0:
            om = math.sqrt(w)
            c = math.cos(om * h)
            so = math.sin(om * h) / om
        elif w < 0.0:
            om = math.sqrt(-w)
            c = math.cosh(om * h)
            so = math.sinh(om * h) / om
        else:
            c = 1.0
            so = h
        R[L + k] = eb * c
        R[L + K + k] = eb * so
        if not (math.isfinite(R[L + k]) and math.isfinite(R[L + K + k])):
            return False
    return True


@njit(error_model="numpy", inline="always", _nrt=False)
def _advance(X, R, B, L, K):
    """The basis ``B`` at ``t`` carried to ``t + h`` by the factors ``R`` of
    :func:`_rot`: ``C' = e c C - w2 e s S``, ``S' = e c S + e s C``."""
    for j in range(L):
        B[j] = B[j] * R[j]
    for k in range(K):
        C = B[L + k]
        S = B[L + K + k]
        ec = R[L + k]
        es = R[L + K + k]
        B[L + k] = ec * C - X[L + K + k] * es * S
        B[L + K + k] = ec * S + es * C


@njit(error_model="numpy", inline="always", _nrt=False)
def _size(h, t, H, B, L, K):
    """Sum of the magnitudes of the terms of history ``h`` at ``t`` (basis ``B``)."""
    out = abs(H[h, 0]) + abs(H[h, 1] * t)
    for j in range(L):
        out += abs(H[h, 2 + j] * B[j])
    for k in range(K):
        out += abs(H[h, 2 + L + k] * B[L + k]) + abs(H[h, 2 + L + K + k] * B[L + K + k])
    return out


@njit(error_model="numpy", inline="always", _nrt=False)
def _comb(h, t, H, B, L, K):
    """History ``h`` (row of ``H``) from a basis ``B`` at ``t``."""
    out = H[h, 0] + H[h, 1] * t
    if L:
        s = 0.0
        for j in range(L):
            s += H[h, 2 + j] * B[j]
        out = out + s
    if K:
        sp = 0.0
        sq = 0.0
        for k in range(K):
            sp += H[h, 2 + L + k] * B[L + k]
            sq += H[h, 2 + L + K + k] * B[L + K + k]
        out = out + sp + sq
    return out


@njit(error_model="numpy", inline="always", _nrt=False)
def _eval(h, t, H, X, B, L, K):
    _basis(t, X, B, L, K)
    return _comb(h, t, H, B, L, K)


@njit(error_model="numpy", _nrt=False)
def _rates(X, L, K):
    """gam and smax of :meth:`ExpSum._rates` into ``X``."""
    for k in range(K):
        w = X[L + K + k]
        om = math.sqrt(abs(w))
        X[L + 2 * K + k] = X[L + k] - om if w < 0.0 else X[L + k]
        if om > 0.0:
            X[L + 3 * K + k] = (0.5 if w < 0.0 else 1.0) / om
        else:
            X[L + 3 * K + k] = _INF


@njit(error_model="numpy", inline="always", _nrt=False)
def _tbound(h, t, H, X, L, K, xl, xk):
    r""":meth:`ExpSum.transient_bound` of history ``h`` at ``t``, leaving out
    the real term ``xl`` and the pair ``xk`` (-1: none)."""
    out = 0.0
    if L:
        s = 0.0
        for j in range(L):
            if j != xl:
                s += abs(H[h, 2 + j]) * math.exp(X[j] * t)
        out = out + s
    if K:
        s = 0.0
        for k in range(K):
            if k == xk:
                continue
            g = X[L + 2 * K + k]
            Pk = H[h, 2 + L + k]
            Qk = H[h, 2 + L + K + k]
            env = math.exp(-g * t)
            if g * t >= 1.0:
                te = t * env
            elif g > 0.0:
                te = 1.0 / (math.e * g)
            else:
                te = _INF
            sm = X[L + 3 * K + k]
            if math.isfinite(sm):
                sb = _fmin(sm * env, te)
            else:
                sb = te
            each = abs(Pk) * env + abs(Qk) * sb
            w = X[L + K + k]
            if w > 0.0:
                amp = math.sqrt(Pk ** 2 + Qk ** 2 / w)
                each = _fmin(each, amp * env)
            s += each
        out = out + s
    return out


@njit(error_model="numpy", inline="always", _nrt=False)
def _tbound0(h, H, X, L, K):
    """:func:`_tbound` at ``t = 0`` (every term out), without the exponentials
    of zero: the same value."""
    out = 0.0
    if L:
        s = 0.0
        for j in range(L):
            s += abs(H[h, 2 + j])
        out = out + s
    if K:
        s = 0.0
        for k in range(K):
            g = X[L + 2 * K + k]
            Pk = H[h, 2 + L + k]
            Qk = H[h, 2 + L + K + k]
            te = 1.0 / (math.e * g) if g > 0.0 else _INF
            sm = X[L + 3 * K + k]
            sb = _fmin(sm, te) if math.isfinite(sm) else te
            each = abs(Pk) + abs(Qk) * sb
            w = X[L + K + k]
            if w > 0.0:
                each = _fmin(each, math.sqrt(Pk ** 2 + Qk ** 2 / w))
            s += each
        out = out + s
    return out


@njit(error_model="numpy", inline="always", _nrt=False)
def _tol(h, t, H, X, L, K):
    """Round-off level of history ``h`` at ``t`` (as in find_events)."""
    return _EPS64 * (abs(H[h, 0]) + _tbound(h, t, H, X, L, K, -1, -1))


@njit(error_model="numpy", inline="always", _nrt=False)
def _slowest(h, H, X, L, K, xl, xk):
    r = _INF
    for j in range(L):
        if j != xl and H[h, 2 + j] != 0.0:
            r = _fmin(r, -X[j])
    for k in range(K):
        if k != xk and (H[h, 2 + L + k] != 0.0 or H[h, 2 + L + K + k] != 0.0):
            r = _fmin(r, X[L + 2 * K + k])
    return r


@njit(error_model="numpy", inline="always", _nrt=False)
def _fastest(h, H, X, L, K):
    r = 0.0
    for j in range(L):
        if H[h, 2 + j] != 0.0:
            r = _fmax(r, abs(X[j]))
    for k in range(K):
        if H[h, 2 + L + k] != 0.0 or H[h, 2 + L + K + k] != 0.0:
            r = _fmax(r, abs(X[L + k]) + math.sqrt(abs(X[L + K + k])))
    return r


@njit(error_model="numpy", inline="always", _nrt=False)
def _osc_step(h, t, H, X, L, K):
    """:meth:`ExpSum.oscillation_step` (fraction 0.1) of history ``h``."""
    if K == 0:
        return _INF
    size = -1.0
    hmin = _INF
    for k in range(K):
        w = X[L + K + k]
        om = math.sqrt(w) if w > 0.0 else 0.0
        Pk = H[h, 2 + L + k]
        Qk = H[h, 2 + L + K + k]
        if not (om > 0.0 and X[L + k] * t < 40.0 and (Pk != 0.0 or Qk != 0.0)):
            continue
        if size < 0.0:
            size = abs(H[h, 0]) + abs(H[h, 1]) * t + _tbound(h, t, H, X, L, K, -1, -1)
        amp = math.sqrt(Pk ** 2 + Qk ** 2 / (om * om)) * math.exp(-X[L + k] * t)
        if amp <= _TOUCH * size:
            continue
        hmin = _fmin(hmin, 0.1 * math.pi / om)
    return hmin


@njit(error_model="numpy", _nrt=False)
def _never(h, t, H, X, L, K):
    """:meth:`ExpSum.asymptote_sign_time` of history ``h`` at ``t``."""
    c0 = H[h, 0]
    c1 = H[h, 1]
    lim = c0 + c1 * t
    if c1 >= 0.0 and lim > 0.0 and _tbound(h, t, H, X, L, K, -1, -1) < lim * (1 + _TOUCH):
        return True
    transient = c0 == 0.0 and c1 == 0.0
    if L:
        j = 0
        r_s = _INF
        for i in range(L):
            ri = -X[i] if H[h, 2 + i] != 0.0 else _INF
            if i == 0 or ri < r_s:
                r_s = ri
                j = i
        a_s = H[h, 2 + j]
        slower = r_s < _slowest(h, H, X, L, K, j, -1) * (1 - 1e-9)
        dom = a_s * math.exp(-r_s * t)
        if transient and a_s > 0.0 and slower and _tbound(h, t, H, X, L, K, j, -1) < dom:
            return True
    if K:
        k = 0
        gmin = _INF
        for i in range(K):
            nz = H[h, 2 + L + i] != 0.0 or H[h, 2 + L + K + i] != 0.0
            gi = X[L + 2 * K + i] if nz else _INF
            if i == 0 or gi < gmin:
                gmin = gi
                k = i
        w2k = X[L + K + k]
        om = math.sqrt(abs(w2k))
        betak = X[L + k]
        Pk = H[h, 2 + L + k]
        Qk = H[h, 2 + L + K + k]
        om_s = om if om > 0.0 else 1.0
        A_slow = 0.5 * (Pk + Qk / om_s)
        A_fast = 0.5 * abs(Pk - Qk / om_s)
        g_slow = betak - om
        rest_slow = _slowest(h, H, X, L, K, -1, k)
        rest_rate = _fmin(rest_slow, betak + om)
        rest_b = _tbound(h, t, H, X, L, K, -1, k)
        dom = A_slow * math.exp(-g_slow * t)
        if (w2k < 0.0 and transient and A_slow > 0.0 and g_slow < rest_rate * (1 - 1e-9)
                and rest_b + A_fast * math.exp(-(betak + om) * t) < dom):
            return True
        if w2k <= 0.0:
            lb = math.exp(-betak * t) * (Pk + Qk * t / (1.0 + om * t))
        else:
            lb = -_INF
        if (transient and Qk >= 0.0 and lb > 0.0 and rest_slow > betak * (1 + 1e-9)
                and rest_b < lb):
            return True
    return False


@njit(error_model="numpy", inline="always", _nrt=False)
def _polish(h, ta, tb, fa, fb, H, X, B, L, K):
    """:func:`events.polish_root` (rtol 2e-15, 100 iterations) of history
    ``h``, whose derivative is row ``h + 1``; ``fa``, ``fb`` are its values
    at ``ta``, ``tb`` (known to the caller).  Unlike polish_root, the first
    point is the secant's (the midpoint if that is not inside the bracket),
    and the iteration also stops when two Newton steps in a row show
    quadratic convergence whose next error, ``|step|^3 / |previous step|^2``,
    is below a quarter of the tolerance: about two evaluations fewer per
    root; the root is the same to a few ulp.  Returns the root, the last
    point evaluated, the history and its derivative there (:func:`_at_root`)."""
    rtol = 2e-15
    sa = _sign(fa)
    t = 0.5 * (ta + tb)
    if fa != fb and math.isfinite(fa) and math.isfinite(fb):
        ts = ta + (tb - ta) * (fa / (fa - fb))
        if _fmin(ta, tb) < ts < _fmax(ta, tb):
            t = ts
    prev = _INF                       # the previous Newton step (inf: none)
    for _ in range(100):
        _basis(t, X, B, L, K)
        ft = _comb(h, t, H, B, L, K)
        dft = _comb(h + 1, t, H, B, L, K)
        if _sign(ft) == sa:
            a, b = t, tb
        else:
            a, b = ta, t
        ta, tb = a, b
        step = ft / dft
        tn = t - step
        lo = _fmin(a, b)
        hi = _fmax(a, b)
        small = math.isfinite(tn) and abs(step) <= rtol * abs(t)
        bad = (not small) and ((not math.isfinite(tn)) or tn <= lo or tn >= hi)
        if bad:
            tn = 0.5 * (a + b)
        elif prev < _INF and abs(step) ** 3 <= 0.25 * rtol * abs(t) * prev * prev:
            small = True
        if ft == 0.0 or small or hi - lo <= rtol * abs(t):
            if ft == 0.0:
                return t, t, ft, dft
            return min(max(tn, lo), hi), t, ft, dft
        prev = _INF if bad else abs(step)
        t = tn
    return 0.5 * (ta + tb), _NAN, _NAN, _NAN


@njit(error_model="numpy", inline="always", _nrt=False)
def _at_root(h, root, t, ft, dft, H, X, B, L, K):
    """History ``h`` at the ``root`` of its derivative found by :func:`_polish`
    (which returned ``root, t, ft, dft``; ``B`` still holds the basis at its last
    point ``t``): ``h(t) + ft d + dft d^2 / 2`` with ``d = root - t``, a Newton
    step or less (error O(d^3), below round-off); evaluated at ``root`` where
    the polish did not converge (``t`` NaN)."""
    if t != t:
        return _eval(h, root, H, X, B, L, K)
    d = root - t
    return _comb(h, t, H, B, L, K) + d * (ft + 0.5 * d * dft)


@njit(error_model="numpy", _nrt=False)
def _derivs(H, X, L, K, base):
    """Rows base+1, base+2 of ``H``: the derivatives of row ``base``."""
    for h in (base + 1, base + 2):
        H[h, 0] = H[h - 1, 1]
        H[h, 1] = 0.0
        for j in range(L):
            H[h, 2 + j] = H[h - 1, 2 + j] * X[j]
        for k in range(K):
            b = X[L + k]
            w = X[L + K + k]
            Pp = H[h - 1, 2 + L + k]
            Qp = H[h - 1, 2 + L + K + k]
            H[h, 2 + L + k] = -b * Pp + Qp
            H[h, 2 + L + K + k] = -w * Pp - b * Qp


# rows of H
_X, _V, _AX, _F, _DF, _DDF = 0, 1, 2, 3, 4, 5


@njit(error_model="numpy", inline="always", _nrt=False)
def _sup0(h, H, X, L, K):
    """:func:`events._sup0` of history ``h`` (a derivative row)."""
    return abs(H[h, 0]) + _tbound0(h, H, X, L, K)


@njit(error_model="numpy", _nrt=False)
def _proven_start(t0, tg, H, X, B, L, K):
    """:func:`events._proven_start` (``B``: the basis at 0); rows ``_V``,
    ``_DF`` and the target ``tg`` with its two derivatives."""
    for j in range(L):
        if X[j] > 0.0:
            return t0
    for k in range(K):
        if X[L + 2 * K + k] < 0.0:
            return t0
    free = _INF
    for g in (_V, _DF):
        g0 = _comb(g, 0.0, H, B, L, K)
        if abs(g0) > _EPS64 * (abs(H[g, 0]) + _tbound0(g, H, X, L, K)):
            free = _fmin(free, abs(g0) / _sup0(g + 1, H, X, L, K))
        else:
            free = 0.0
    y0 = _comb(tg, 0.0, H, B, L, K)
    y1 = _comb(tg + 1, 0.0, H, B, L, K)
    if not abs(y0) > _EPS64 * (abs(H[tg, 0]) + _tbound0(tg, H, X, L, K)):
        ty = 2.0 * y1 / _sup0(tg + 2, H, X, L, K) if y1 > 0.0 else 0.0
    else:
        ty = y0 / _sup0(tg + 1, H, X, L, K) if y0 > 0.0 else 0.0
    t1 = 0.5 * _fmin(free, ty)
    if math.isfinite(t1) and t1 > t0:
        return t1
    return t0


@njit(error_model="numpy", _nrt=False)
def events_one(sep_force, H, X, B, L, K, W, out):
    """Events of one case (packed arrays ``H``, ``X``, ``B``, see above).
    ``W`` (7, _CHUNK + 1) is scratch (row 6: the factors of :func:`_rot`).
    Writes t_c, x_m, t_m, F_M, t_M into ``out`` (and, if it has room, v at
    t_c where the search evaluated it, NaN elsewhere) and returns the status."""
    tg = _F if sep_force else _X
    T, Y, DY, V, DF, TOL, R = W[0], W[1], W[2], W[3], W[4], W[5], W[6]
    # the rotation's factors fit in R (-1: never rotate)
    rot_fits = 0 if L + 2 * K <= R.shape[0] else -1
    prev_cap = False
    scale = _fmax(_fastest(_X, H, X, L, K), _fastest(_F, H, X, L, K))
    if not scale > 0.0:
        scale = 1.0
    t0 = 1e-2 / scale
    t_c = _NAN
    _basis(0.0, X, B, L, K)
    F0 = _comb(_F, 0.0, H, B, L, K)
    dF_0 = _comb(_DF, 0.0, H, B, L, K)
    v_0 = _comb(_V, 0.0, H, B, L, K)
    t0 = _proven_start(t0, tg, H, X, B, L, K)
    F_M = _fmax(F0, 0.0)
    t_M = 0.0
    _basis(t0, X, B, L, K)
    y_prev = _comb(tg, t0, H, B, L, K)
    dy_prev = _comb(tg + 1, t0, H, B, L, K)
    v_prev = _comb(_V, t0, H, B, L, K)
    dF_prev = _comb(_DF, t0, H, B, L, K)
    x_m = _fmax(0.0, _comb(_X, t0, H, B, L, K))
    t_m = t0 if x_m > 0.0 else 0.0
    Ft0 = _comb(_F, t0, H, B, L, K)
    if Ft0 > F_M:
        F_M = Ft0
        t_M = t0
    # maxima inside (0, t0]
    for which in range(2):
        fn = _DF if which == 0 else _V
        d0 = dF_0 if which == 0 else v_0
        d1 = dF_prev if which == 0 else v_prev
        if d0 > 0.0 and d1 <= 0.0:
            tt, tl, fl, dfl = _polish(fn, 0.0, t0, d0, d1, H, X, B, L, K)
            val = _at_root(fn - 1, tt, tl, fl, dfl, H, X, B, L, K)
            if which == 0:
                if val > F_M:
                    F_M = val
                    t_M = tt
            elif val > x_m:
                x_m = val
                t_m = tt
    t_prev = t0
    v_tc = _NAN
    pm = False
    npts = 0
    status = OK
    while True:
        hcap = _fmin(_osc_step(tg, t_prev, H, X, L, K),
                     _osc_step(_X, t_prev, H, X, L, K))
        T[0] = t_prev
        Y[0] = y_prev
        DY[0] = dy_prev
        V[0] = v_prev
        DF[0] = dF_prev
        # the round-off level of the target, needed only where it is negative
        # (Y < -TOL); inf elsewhere (never below)
        TOL[0] = _tol(tg, t_prev, H, X, L, K) if y_prev < 0.0 else _INF
        first_down = _CHUNK + 1
        ncol = _CHUNK
        tcur = t_prev
        # where the step is the cap, the basis is carried from the previous
        # point by a rotation (_advance: no exp, cos, sin per point), except
        # where the target is within 1e-11 of its terms' size (near a crossing
        # or a touch): there it is evaluated, as it is at the chunk's start
        rot = rot_fits                  # 0: factors not computed, 1: ready, -1: not usable
        for j in range(1, _CHUNK + 1):
            step = _fmin(_GROWTH * tcur, hcap)
            tcur = tcur + step
            T[j] = tcur
            direct = True
            if j > 1 and step == hcap and prev_cap and rot >= 0:
                if rot == 0:
                    rot = 1 if _rot(hcap, X, R, L, K) else -1
                if rot == 1:
                    _advance(X, R, B, L, K)
                    Y[j] = _comb(tg, tcur, H, B, L, K)
                    direct = not abs(Y[j]) > 1e-11 * _size(tg, tcur, H, B, L, K)
            if direct:
                _basis(tcur, X, B, L, K)
                Y[j] = _comb(tg, tcur, H, B, L, K)
            prev_cap = step == hcap
            DY[j] = _comb(tg + 1, tcur, H, B, L, K)
            V[j] = _comb(_V, tcur, H, B, L, K)
            DF[j] = DY[j] if tg == _F else _comb(_DF, tcur, H, B, L, K)
            TOL[j] = _tol(tg, tcur, H, X, L, K) if Y[j] < 0.0 else _INF
            if not pm and (Y[j] < -TOL[j]) and not (Y[j - 1] < -TOL[j - 1]):
                first_down = j - 1
                ncol = j
                break
        # the numpy path checks the end of the whole chunk
        tend = T[ncol]
        for j in range(ncol, _CHUNK):
            tend = tend + _fmin(_GROWTH * tend, hcap)
        if not math.isfinite(tend):
            return NONFINITE
        has = first_down <= _CHUNK
        cross_col = first_down
        ta = _NAN
        tb = _NAN
        ya = _NAN
        yb = _NAN
        if has:
            lc = first_down - (1 if Y[first_down] <= 0.0 else 0)
            lc = lc if lc > 0 else 0
            ta = T[lc]
            ya = Y[lc]
            tb = T[first_down + 1]
            yb = Y[first_down + 1]
        if not pm:
            # local minima of the target before the first plain crossing
            for c in range(min(first_down, _CHUNK)):
                if DY[c] < 0.0 and DY[c + 1] >= 0.0 and Y[c] > 0.0 and Y[c + 1] > 0.0:
                    tmin = _polish(tg + 1, T[c], T[c + 1], DY[c], DY[c + 1], H, X, B, L, K)[0]
                    ymin = _eval(tg, tmin, H, X, B, L, K)
                    if ymin < -_tol(tg, T[c], H, X, L, K):
                        cross_col = c
                        ta = T[c]
                        ya = Y[c]
                        tb = tmin
                        yb = ymin
                        has = True
                        break
        tc = _INF
        if has:
            tc = _polish(tg, ta, tb, ya, yb, H, X, B, L, K)[0]
        # maxima candidates before (and at) the crossing
        limit_col = cross_col if has else _CHUNK + 1
        v_tc = _NAN
        dF_tc = _NAN
        if has and limit_col < _CHUNK:
            _basis(tc, X, B, L, K)
            v_tc = _comb(_V, tc, H, B, L, K)
            dF_tc = _comb(_DF, tc, H, B, L, K)
        for which in range(2):
            fn = _V if which == 0 else _DF
            D = V if which == 0 else DF
            best_v = -_INF
            best_t = 0.0
            found = False
            nan = False
            for c in range(min(limit_col + 1, _CHUNK)):
                if c == limit_col:
                    t_right = tc
                    dd_right = v_tc if which == 0 else dF_tc
                else:
                    t_right = T[c + 1]
                    dd_right = D[c + 1]
                if D[c] > 0.0 and dd_right <= 0.0:
                    tt, tl, fl, dfl = _polish(fn, T[c], t_right, D[c], dd_right, H, X, B, L, K)
                    val = _at_root(fn - 1, tt, tl, fl, dfl, H, X, B, L, K)
                    if val != val:
                        nan = True      # numpy sorts NaN last: no update
                    elif not found or val >= best_v:
                        best_v = val
                        best_t = tt
                        found = True
            if found and not nan:
                if which == 0:
                    if best_v > x_m:
                        x_m = best_v
                        t_m = best_t
                elif best_v > F_M:
                    F_M = best_v
                    t_M = best_t
        if not has and not pm and Y[_CHUNK] == 0.0 and DY[_CHUNK] == 0.0:
            return LOST
        if has:
            t_c = tc
            break
        t_prev = T[_CHUNK]
        y_prev = Y[_CHUNK]
        dy_prev = DY[_CHUNK]
        v_prev = V[_CHUNK]
        dF_prev = DF[_CHUNK]
        npts += _CHUNK
        if not pm and _never(tg, t_prev, H, X, L, K):
            t_c = _INF
            pm = True
        if pm:
            done = True
            for which in range(2):
                h = _X if which == 0 else _F
                best = x_m if which == 0 else F_M
                creep = H[h, 1] > 0.0
                lim = H[h, 0]
                bnd = _tbound(h, t_prev, H, X, L, K, -1, -1)
                top = _fmax(best, lim)
                ok = (lim + bnd <= top * (1 + 1e-14)) or (bnd <= 1e-14 * abs(lim)) or creep
                done = done and ok
                if ok and ((lim > best - 8 * _EPS * abs(lim)) or creep):
                    nb = _INF if creep else lim
                    if which == 0:
                        x_m = nb
                        t_m = _INF
                    else:
                        F_M = nb
                        t_M = _INF
            if done:
                break
        if npts > _MAX_POINTS:
            return TOO_LONG
    out[0] = t_c
    out[1] = x_m
    out[2] = t_m
    out[3] = F_M
    out[4] = t_M
    if out.shape[0] > 5:
        out[5] = v_tc            # v at t_c where evaluated (for the restitution), else NaN
    return status


@njit(error_model="numpy")
def events_kernel(sep_force, mu, beta, w2, xc0, xc1, xa, xP, xQ, Fc0, Fc1, Fa, FP, FQ, res,
                  status):
    """Events of ``N`` cases from the ExpSums of ``x`` and ``F`` (common
    exponents ``mu``, ``beta``, ``w2``).  ``res`` (N, 5): t_c, x_m, t_m, F_M,
    t_M; ``status`` (N,) int: 0 done, otherwise handed back."""
    N, L = mu.shape
    K = beta.shape[1]
    H = np.empty((6, 2 + L + 2 * K))
    X = np.empty(L + 4 * K)
    B = np.empty(L + 2 * K)
    W = np.empty((7, _CHUNK + 1))
    out = np.empty(5)
    for i in range(N):
        load_case(i, mu, beta, w2, xc0, xc1, xa, xP, xQ, Fc0, Fc1, Fa, FP, FQ, H, X, L, K)
        st = events_one(sep_force, H, X, B, L, K, W, out)
        status[i] = st
        for q in range(5):
            res[i, q] = out[q] if st == OK else _NAN


@njit(error_model="numpy", _nrt=False)
def load_case(i, mu, beta, w2, xc0, xc1, xa, xP, xQ, Fc0, Fc1, Fa, FP, FQ, H, X, L, K):
    """Pack case ``i`` of the ExpSums of x and F into ``H`` and ``X``."""
    for j in range(L):
        X[j] = mu[i, j]
    for k in range(K):
        X[L + k] = beta[i, k]
        X[L + K + k] = w2[i, k]
    H[_X, 0] = xc0[i]
    H[_X, 1] = xc1[i]
    H[_F, 0] = Fc0[i]
    H[_F, 1] = Fc1[i]
    for j in range(L):
        H[_X, 2 + j] = xa[i, j]
        H[_F, 2 + j] = Fa[i, j]
    for k in range(K):
        H[_X, 2 + L + k] = xP[i, k]
        H[_X, 2 + L + K + k] = xQ[i, k]
        H[_F, 2 + L + k] = FP[i, k]
        H[_F, 2 + L + K + k] = FQ[i, k]
    _derivs(H, X, L, K, _X)
    _derivs(H, X, L, K, _F)
    _rates(X, L, K)
