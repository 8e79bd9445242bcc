"""Compiled per-case exact solution of linear impacts (issue 17).

A case-by-case port of the numpy path of :mod:`viscoimpact.solvers.linear`
(the reference) for characteristic polynomials of degree <= 3 -- Kelvin--Voigt
and Maxwell (with gravity), the standard solid, two-branch fluids
(``kinf = 0``): the same scaled matrix entries, the closed-form cubic of
``_cubic_factor`` (Cardano / trigonometric, two Newton steps, the deflation
with the smaller rounding error), the same splitting of far-apart real pairs
and the same quotient-ring partial fractions with log scales.  Output: the
coefficients of the :class:`~viscoimpact.solvers.expsum.ExpSum` of ``x(t)``.

:func:`characteristics_kernel` fuses it with the event search of
:mod:`._kernel_events` and the restitution: the six characteristics of ``N``
cases in one compiled loop, no intermediate arrays.

A case whose status is non-zero is handed back to the numpy path: degree
> 3 (Prony series of two or more branches with ``kinf > 0``, three or more
without: LAPACK eigenvalues there), a cubic factor that is not finite (the
numpy path then takes the eigenvalues), and the event statuses of
:mod:`._kernel_events`.
"""

from __future__ import annotations

import math

import numpy as np

from .._accel import njit
from .expsum import ExpSum
from ._kernel_events import _CHUNK, _F, _V, _X, _basis, _comb, _derivs, _rates, events_one

_EPS = 2.220446049250313e-16
_TWO_PI_3 = 2.0943951023931957
_SPLIT_RATIO = 0.25
#: status: a cubic that is not finite; Prony roots not found or not vetted,
#: nearly repeated, too far apart (see :func:`prony_roots`)
CUBIC, ROOTS, NEAR, SPAN = 11, 12, 13, 14
#: one complex pair at most (the other roots of a Prony series are real)
KMAX = 1


def lmax_of(n):
    """Real terms room for ``n`` branches: the n + 2 roots, all real at most."""
    return max(3, n + 2)


def width_of(n):
    """Width of a row of :func:`expsum_kernel`'s output for ``n`` branches."""
    return 4 + 2 * lmax_of(n) + 4 * KMAX


@njit(error_model="numpy", _nrt=False)
def _cubic(a, b, c, out):
    """:func:`linear._cubic_factor` of one cubic: out = (mu, p, r)."""
    size = max(max(abs(a), math.sqrt(abs(b))), np.cbrt(abs(c)))
    if math.isfinite(size) and size > 0.0:
        e = math.frexp(size)[1]
    else:
        e = math.frexp(1.0)[1]
    a = math.ldexp(a, -e)
    b = math.ldexp(b, -2 * e)
    c = math.ldexp(c, -3 * e)
    a3 = a / 3.0
    P = b - a * a3
    Q = (2.0 * a3 * a3 - b) * a3 + c
    disc = (0.5 * Q) ** 2 + (P / 3.0) ** 3
    if disc > 0.0:
        u = np.cbrt(-0.5 * Q - math.copysign(math.sqrt(max(disc, 0.0)), Q))
        y = u - P / (3.0 * u) if u != 0.0 else 0.0
    else:
        rr = math.sqrt(max(-P / 3.0, 0.0))
        cphi = -0.5 * Q / (rr ** 3 if rr > 0.0 else 1.0)
        cphi = min(max(cphi, -1.0), 1.0)
        phi = math.acos(cphi) / 3.0
        top = 2.0 * rr * math.cos(phi)
        mid = 2.0 * rr * math.cos(phi - _TWO_PI_3)
        bot = 2.0 * rr * math.cos(phi + _TWO_PI_3)
        y = top if top - mid > mid - bot else bot
    mu = y - a3
    for _ in range(2):
        f = ((mu + a) * mu + b) * mu + c
        df = (3.0 * mu + 2.0 * a) * mu + b
        if df != 0.0:
            mu = mu - f / df
    r = -c / mu
    far = mu * mu > abs(r) + abs(b)
    if far and mu != 0.0:
        p = (r - b) / mu
    else:
        p = a + mu
    out[0] = math.ldexp(mu, e)
    out[1] = math.ldexp(p, e)
    out[2] = math.ldexp(r, 2 * e)


@njit(error_model="numpy", _nrt=False)
def _qmul(a1, a0, b1, b0, p, r):
    c = a1 * b1
    return a1 * b0 + a0 * b1 - c * p, a0 * b0 - c * r


@njit(error_model="numpy", _nrt=False)
def _qscale(a1, a0, L, sig):
    m = max(abs(a1) * sig, abs(a0))
    if not (m > 0.0 and math.isfinite(m)):
        m = 1.0
    return a1 / m, a0 / m, L + math.log(m)


@njit(error_model="numpy", _nrt=False)
def _lscale(v, L):
    m = abs(v)
    if not (m > 0.0 and math.isfinite(m)):
        m = 1.0
    return v / m, L + math.log(m)


@njit(error_model="numpy", _nrt=False)
def _qmulscale(a1, a0, b1, b0, p, r, L, sig):
    """:func:`_qscale` of :func:`_qmul` (linear._qscale(_qmul(...)))."""
    c1, c0 = _qmul(a1, a0, b1, b0, p, r)
    return _qscale(c1, c0, L, sig)


@njit(error_model="numpy", _nrt=False)
def _num_mod(p, r, sig, v0, g, lam, n):
    """``(v0 s + g) prod (s + lam_i)`` modulo ``s^2 + p s + r``, log-scaled."""
    a1, a0, L = _qmulscale(0.0, 1.0, v0, g, p, r, 0.0, sig)
    for i in range(n):
        a1, a0, L = _qmulscale(a1, a0, 1.0, lam[i], p, r, L, sig)
    return a1, a0, L


@njit(error_model="numpy", _nrt=False)
def _num_at(mu, v0, g, lam, n):
    v, L = _lscale(1.0 * (v0 * mu + g), 0.0)
    for i in range(n):
        v, L = _lscale(v * (1.0 * mu + lam[i]), L)
    return v, L


# ---------------------------------------------------------------------------
# degree > 3: the roots of Prony series (any number of branches)
# ---------------------------------------------------------------------------
#: relative gap below which two roots of different factors count as repeated
#: (their residues would cancel): the case goes to the numpy path
_GAP = 1e-2
#: largest ratio of the root magnitudes solved here (the numpy path decides
#: beyond: its eigenvalue check may reject the case)
_SPAN = 1e8


@njit(error_model="numpy", _nrt=False)
def _hval(u, sg, a, c, kc, lam, kap, n, beta, kinf):
    r"""``h(u) = (s + a) g(s)`` and ``dh/du`` at ``s = -a + sg u``, with
    ``g(s) = s + beta + kinf/s + sum_i kap_i/(s + lam_i)`` and the anchor
    ``a = lam_c`` (``c >= 0``) or ``a = 0`` (``c = -1``, ``kc = kinf``):
    the anchored pole is removed, ``h(0) = kc``."""
    s = -a + sg * u
    R = s + beta
    dR = 1.0
    if c >= 0 and kinf != 0.0:
        R += kinf / s
        dR -= kinf / (s * s)
    for i in range(n):
        if i == c:
            continue
        d = (lam[i] - a) + sg * u
        t = kap[i] / d
        R += t
        dR -= t / d
    return sg * u * R + kc, sg * R + u * dR


@njit(error_model="numpy", _nrt=False)
def _interval_root(lo, hi, ilo, ihi, lam, kap, n, beta, kinf):
    """A root of ``g`` in ``(-hi, -lo)`` (``g(-hi+) = +inf``, ``g(-lo-) =
    -inf``; ``ilo = -1``: ``lo = 0``, the pole of ``kinf/s``).  Bracketed
    Newton on ``h`` in the coordinate from the nearer end.  Returns
    ``(root, hi + root, ok)``, ``hi + root`` without cancellation."""
    Lw = hi - lo
    U = 0.5 * Lw
    hm, _ = _hval(U, 1.0, hi, ihi, kap[ihi], lam, kap, n, beta, kinf)
    if hm <= 0.0:                       # root in (-hi, -hi + U]: from the pole -hi
        sg, a, c, kc = 1.0, hi, ihi, kap[ihi]
    else:                               # root in (-lo - U, -lo): from -lo
        sg, a, c = -1.0, lo, ilo
        kc = kap[ilo] if ilo >= 0 else kinf
    if hm == 0.0:
        u = U
    else:
        a0 = 0.0                         # bracket: h(a0) > 0 > h(b0)
        b0 = U
        h0, d0 = _hval(0.0, sg, a, c, kc, lam, kap, n, beta, kinf)
        u = -h0 / d0 if d0 < 0.0 else 0.5 * U
        if not (0.0 < u < U):
            u = 0.5 * U
        ok = False
        prev = math.inf                  # the last Newton step (inf after a bisection)
        for _ in range(200):
            h, dh = _hval(u, sg, a, c, kc, lam, kap, n, beta, kinf)
            if h == 0.0:
                ok = True
                break
            if h > 0.0:
                a0 = u
            else:
                b0 = u
            un = u - h / dh if dh != 0.0 else math.nan
            newton = a0 < un < b0
            if not newton:
                un = 0.5 * (a0 + b0)
            step = abs(un - u)
            # converged, or shown quadratic by two Newton steps with the next
            # error (step^3 / prev^2) below a quarter of the tolerance
            if (step <= 2.0 * _EPS * u or b0 - a0 <= 2.0 * _EPS * b0
                    or (newton and prev < math.inf and step ** 3 <= 0.5 * _EPS * u * prev * prev)):
                u = un
                ok = True
                break
            prev = step if newton else math.inf
            u = un
        if not ok:
            return math.nan, math.nan, False
    root = -a + sg * u
    off = u if sg > 0.0 else Lw - u
    return root, off, True


@njit(error_model="numpy", _nrt=False)
def _residual(z, lam, kap, n, beta, kinf):
    """Relative residual of ``z`` in ``g`` (its terms' magnitudes as scale)."""
    val = z + beta
    size = abs(z) + abs(beta)
    if kinf != 0.0:
        t = kinf / z
        val += t
        size += abs(t)
    for i in range(n):
        t = kap[i] / (z + lam[i])
        val += t
        size += abs(t)
    return abs(val) / size


@njit(error_model="numpy", _nrt=False)
def prony_roots(kinf, beta, kap0, lam0, n, srt, lin, quad):
    """Roots of the characteristic polynomial of a Prony series (unit mass,
    the scaled units of :func:`expsum_one`): ``kinf``, ``beta`` = b/m,
    ``kap0`` = k_i/m, ``lam0`` = 1/tau_i.  The real roots interlace the poles
    ``-lam_i`` of ``g(s) = s + beta + kinf/s + sum kap_i/(s + lam_i)`` (and 0
    when ``kinf > 0``): one is bracketed in each gap and found by Newton; the
    two left are the quadratic ``s^2 + p s + r`` whose coefficients follow from
    Vieta's formulas as sums and products of positive terms (no cancellation).
    Real roots into ``lin``, the pair into ``quad[0]``; returns ``(status,
    nl)``: status non-zero where the case is handed back (a branch without
    stiffness, equal rates, no convergence, roots that nearly repeat across
    factors, magnitudes more than ``_SPAN`` apart, a residual above 1e-10)."""
    lam = srt[0]
    kap = srt[1]
    for i in range(n):                  # insertion sort by rate
        li, ki = lam0[i], kap0[i]
        j = i
        while j > 0 and lam[j - 1] > li:
            lam[j] = lam[j - 1]
            kap[j] = kap[j - 1]
            j -= 1
        lam[j] = li
        kap[j] = ki
    for i in range(n):
        if not (kap[i] > 0.0 and math.isfinite(kap[i]) and lam[i] > 0.0
                and math.isfinite(lam[i])) or (i > 0 and not lam[i] > lam[i - 1]):
            return ROOTS, 0
    if not (beta >= 0.0 and math.isfinite(beta) and kinf >= 0.0 and math.isfinite(kinf)):
        return ROOTS, 0
    nl = 0
    psum = beta
    if kinf > 0.0:
        q = kinf
        root, off, ok = _interval_root(0.0, lam[0], -1, 0, lam, kap, n, beta, kinf)
        if not ok:
            return ROOTS, 0
        lin[nl] = root
        nl += 1
        psum += off
        q *= lam[0] / abs(root)
    else:
        q = beta
        for i in range(n):
            q += kap[i] / lam[i]
        q *= lam[0]
        psum += lam[0]
    for j in range(n - 1):
        root, off, ok = _interval_root(lam[j], lam[j + 1], j, j + 1, lam, kap, n, beta, kinf)
        if not ok:
            return ROOTS, 0
        lin[nl] = root
        nl += 1
        psum += off
        q *= lam[j + 1] / abs(root)
    p, r = psum, q
    if not (math.isfinite(p) and math.isfinite(r) and r > 0.0):
        return ROOTS, 0
    w2 = r - 0.25 * p * p
    if abs(w2) <= 8 * _EPS * abs(r):
        w2 = 0.0
    quad[0, 0], quad[0, 1], quad[0, 2] = p, r, w2
    # guards: magnitudes, repeated roots across factors, the pair's residual
    big = max(math.sqrt(r), abs(p))
    small = math.sqrt(r)
    if w2 < 0.0:
        w = math.sqrt(-w2)
        r1 = -0.5 * p - math.copysign(w, p)
        r2 = r / r1
        small = min(abs(r1), abs(r2))
    else:
        r1 = r2 = math.nan
    for j in range(nl):
        x = abs(lin[j])
        big = max(big, x)
        small = min(small, x)
        for i in range(j):
            if abs(lin[j] - lin[i]) < _GAP * max(x, abs(lin[i])):
                return NEAR, 0
        if w2 >= 0.0:
            d2 = (lin[j] + 0.5 * p) ** 2 + w2
            if d2 < (_GAP * max(x, math.sqrt(r))) ** 2:
                return NEAR, 0
        elif (abs(lin[j] - r1) < _GAP * max(x, abs(r1))
              or abs(lin[j] - r2) < _GAP * max(x, abs(r2))):
            return NEAR, 0
    if not (big <= _SPAN * small):
        return SPAN, 0
    if w2 >= 0.0:
        res = _residual(complex(-0.5 * p, math.sqrt(w2)), lam, kap, n, beta, kinf)
    else:
        res = max(_residual(complex(r1, 0.0), lam, kap, n, beta, kinf),
                  _residual(complex(r2, 0.0), lam, kap, n, beta, kinf))
    if not res <= 1e-10:
        return ROOTS, 0
    return 0, nl


@njit(error_model="numpy", _nrt=False)
def expsum_one(kinf, b, k, tau, m, v0, g, lam, quad, lin, srt, xo):
    """ExpSum of ``x`` of one case into ``xo``: [c0, c1, L, K, mu (lmax),
    a (lmax), beta, w2, P, Q (KMAX each)], lmax from the length of ``xo``;
    returns the status.  ``lam`` (n,), ``quad`` (3, 3), ``lin`` (n + 4,),
    ``srt`` (4, n) are scratch."""
    n = k.shape[0]
    LMAX = (xo.shape[0] - 4 - 4 * KMAX) // 2
    z = 1 if kinf > 0.0 else 2
    d = n + 2 if z == 1 else n + 1
    ks = 0.0
    for i in range(n):
        ks += k[i]
    k0 = kinf + ks
    lw = 0.5 * (math.log2(k0) - math.log2(m))
    e = int(np.rint(lw)) if math.isfinite(lw) else 0
    nq = 0
    nl = 0
    bm = math.ldexp(-b / m, -e)
    if d > 3:
        for i in range(n):
            srt[2, i] = math.ldexp(k[i] / m, -2 * e)
            srt[3, i] = math.ldexp(1.0 / tau[i], -e)
        st, nl = prony_roots(math.ldexp(kinf / m, -2 * e) if z == 1 else 0.0, -bm, srt[2],
                             srt[3], n, srt, lin, quad)
        if st:
            return st
        nq = 1
    elif d == 1:
        lin[0] = bm
        nl = 1
    elif d == 2:
        if z == 1:
            A00, A01, A10, A11 = 0.0, 1.0, math.ldexp(-kinf / m, -2 * e), bm
        else:
            A00, A01 = bm, -1.0
            A10, A11 = math.ldexp(k[0] / m, -2 * e), math.ldexp(-1.0 / tau[0], -e)
        p = -(A00 + A11)
        r = A00 * A11 - A01 * A10
        w2 = r - 0.25 * p * p
        if abs(w2) <= 8 * _EPS * abs(r):
            w2 = 0.0
        quad[0, 0], quad[0, 1], quad[0, 2] = p, r, w2
        nq = 1
    else:                               # d == 3
        M = quad                        # scratch (quad is written after the cubic)
        for i in range(3):
            for j in range(3):
                M[i, j] = 0.0
        if z == 1:
            M[0, 1] = 1.0
            M[1, 0] = math.ldexp(-kinf / m, -2 * e)
            M[1, 1] = bm
            M[1, 2] = -1.0
            M[2, 1] = math.ldexp(k[0] / m, -2 * e)
            M[2, 2] = math.ldexp(-1.0 / tau[0], -e)
        else:
            M[0, 0] = bm
            for i in range(2):
                M[0, 1 + i] = -1.0
                M[1 + i, 0] = math.ldexp(k[i] / m, -2 * e)
                M[1 + i, 1 + i] = math.ldexp(-1.0 / tau[i], -e)
        tr = M[0, 0] + M[1, 1] + M[2, 2]
        m2 = (M[0, 0] * M[1, 1] - M[0, 1] * M[1, 0]
              + M[0, 0] * M[2, 2] - M[0, 2] * M[2, 0]
              + M[1, 1] * M[2, 2] - M[1, 2] * M[2, 1])
        det = (M[0, 0] * (M[1, 1] * M[2, 2] - M[1, 2] * M[2, 1])
               - M[0, 1] * (M[1, 0] * M[2, 2] - M[1, 2] * M[2, 0])
               + M[0, 2] * (M[1, 0] * M[2, 1] - M[1, 1] * M[2, 0]))
        cf = lin                        # scratch (lin[0] is written after)
        _cubic(-tr, m2, -det, cf)
        mu, p, r = cf[0], cf[1], cf[2]
        if not (math.isfinite(mu) and math.isfinite(p) and math.isfinite(r) and mu != 0.0):
            return CUBIC
        w2 = r - 0.25 * p * p
        if abs(w2) <= 8 * _EPS * abs(r):
            w2 = 0.0
        quad[0, 0], quad[0, 1], quad[0, 2] = p, r, w2
        nq = 1
        lin[0] = mu
        nl = 1
    # back to SI (exact), then split far-apart real pairs
    for j in range(nl):
        lin[j] = math.ldexp(lin[j], e)
    q = 0
    while q < nq:
        p = math.ldexp(quad[q, 0], e)
        r = math.ldexp(quad[q, 1], 2 * e)
        w2 = math.ldexp(quad[q, 2], 2 * e)
        quad[q, 0], quad[q, 1], quad[q, 2] = p, r, w2
        if w2 < 0.0 and r != 0.0:
            w = math.sqrt(max(-w2, 0.0))
            big = -0.5 * p - math.copysign(w, p)
            small = r / big if big != 0.0 else 0.0
            if abs(small) / abs(big) < _SPLIT_RATIO:
                lin[nl] = big
                lin[nl + 1] = small
                nl += 2
                for qq in range(q, nq - 1):
                    quad[qq, 0], quad[qq, 1], quad[qq, 2] = (quad[qq + 1, 0], quad[qq + 1, 1],
                                                             quad[qq + 1, 2])
                nq -= 1
                continue
        q += 1
    for i in range(n):
        lam[i] = 1.0 / tau[i]
    # partial fractions (linear._partial_fractions)
    xo[2] = nl
    xo[3] = nq
    for gi in range(nq):
        p, r, w2 = quad[gi, 0], quad[gi, 1], quad[gi, 2]
        sig = math.sqrt(abs(r)) + abs(p)
        if not sig > 0.0:
            sig = 1.0
        n1, n0, Ln = _num_mod(p, r, sig, v0, g, lam, n)
        d1, d0, Ld = 0.0, 1.0, 0.0
        for hj in range(nq):
            if hj != gi:
                d1, d0, Ld = _qmulscale(d1, d0, quad[hj, 0] - p, quad[hj, 1] - r, p, r, Ld, sig)
        for j in range(nl):
            d1, d0, Ld = _qmulscale(d1, d0, 1.0, -lin[j], p, r, Ld, sig)
        for _ in range(z):
            d1, d0, Ld = _qmulscale(d1, d0, 1.0, 0.0, p, r, Ld, sig)
        norm = d0 * d0 - d0 * d1 * p + d1 * d1 * r
        A, B = _qmul(n1, n0, -d1 / norm, (d0 - d1 * p) / norm, p, r)
        f = math.exp(Ln - Ld)
        A, B = A * f, B * f
        beta = 0.5 * p
        xo[4 + 2 * LMAX + gi] = beta
        xo[4 + 2 * LMAX + KMAX + gi] = w2
        xo[4 + 2 * LMAX + 2 * KMAX + gi] = A
        xo[4 + 2 * LMAX + 3 * KMAX + gi] = B - A * beta
    for li in range(nl):
        mu = lin[li]
        den, Ld = 1.0, 0.0
        for hj in range(nq):
            den, Ld = _lscale(den * (mu * mu + quad[hj, 0] * mu + quad[hj, 1]), Ld)
        for lj in range(nl):
            if lj != li:
                den, Ld = _lscale(den * (mu - lin[lj]), Ld)
        for _ in range(z):
            den, Ld = _lscale(den * mu, Ld)
        nv, Ln = _num_at(mu, v0, g, lam, n)
        xo[4 + li] = mu
        xo[4 + LMAX + li] = nv / den * math.exp(Ln - Ld)
    if z == 1:
        den, Ld = 1.0, 0.0
        for hj in range(nq):
            den, Ld = _lscale(den * quad[hj, 1], Ld)
        for j in range(nl):
            den, Ld = _lscale(den * (-lin[j]), Ld)
        nv, Ln = _num_at(0.0, v0, g, lam, n)
        xo[0] = nv / den * math.exp(Ln - Ld)
        xo[1] = 0.0
    else:
        n1, n0, Ln = _num_mod(0.0, 0.0, 1.0, v0, g, lam, n)
        d1, d0, Ld = 0.0, 1.0, 0.0
        for hj in range(nq):
            d1, d0, Ld = _qmulscale(d1, d0, quad[hj, 0], quad[hj, 1], 0.0, 0.0, Ld, 1.0)
        for j in range(nl):
            d1, d0, Ld = _qmulscale(d1, d0, 1.0, -lin[j], 0.0, 0.0, Ld, 1.0)
        norm = d0 * d0 - d0 * d1 * 0.0 + d1 * d1 * 0.0
        c0, c1 = _qmul(n1, n0, -d1 / norm, (d0 - d1 * 0.0) / norm, 0.0, 0.0)
        f = math.exp(Ln - Ld)
        xo[0] = c0 * f
        xo[1] = c1 * f
    return 0


@njit(error_model="numpy")
def expsum_kernel(kinf, b, k, tau, m, v0, g, xo, status):
    """:func:`expsum_one` of ``N`` cases: ``xo`` (N, width_of(n)), ``status`` (N,)."""
    N, n = k.shape
    lam = np.empty(max(n, 1))
    quad = np.empty((3, 3))
    lin = np.empty(n + 4)
    srt = np.empty((4, max(n, 1)))
    for i in range(N):
        for j in range(xo.shape[1]):
            xo[i, j] = 0.0
        status[i] = expsum_one(kinf[i], b[i], k[i], tau[i], m[i], v0[i], g[i], lam, quad, lin,
                               srt, xo[i])


@njit(error_model="numpy", _nrt=False)
def _load_xo(xo, m, g, H, X):
    """Pack the ExpSum ``xo`` of x and that of F = m (g - x'') (the
    coefficients of numpy's ``x.derivative(2).scale(-m, m g)``) into ``H``,
    ``X`` (layout of :mod:`._kernel_events`); returns (L, K)."""
    LMAX = (xo.shape[0] - 4 - 4 * KMAX) // 2
    L = int(xo[2])
    K = int(xo[3])
    o = 4 + 2 * LMAX
    for j in range(L):
        X[j] = xo[4 + j]
    for kk in range(K):
        X[L + kk] = xo[o + kk]
        X[L + K + kk] = xo[o + KMAX + kk]
    H[_X, 0] = xo[0]
    H[_X, 1] = xo[1]
    H[_F, 0] = (-m) * 0.0 + m * g
    H[_F, 1] = (-m) * 0.0
    for j in range(L):
        a = xo[4 + LMAX + j]
        mu = xo[4 + j]
        H[_X, 2 + j] = a
        H[_F, 2 + j] = a * mu * mu * (-m)
    for kk in range(K):
        bb = xo[o + kk]
        ww = xo[o + KMAX + kk]
        P = xo[o + 2 * KMAX + kk]
        Q = xo[o + 3 * KMAX + kk]
        H[_X, 2 + L + kk] = P
        H[_X, 2 + L + K + kk] = Q
        P1 = -bb * P + Q
        Q1 = -ww * P - bb * Q
        H[_F, 2 + L + kk] = (-bb * P1 + Q1) * (-m)
        H[_F, 2 + L + K + kk] = (-ww * P1 - bb * Q1) * (-m)
    _derivs(H, X, L, K, _X)
    _derivs(H, X, L, K, _F)
    _rates(X, L, K)
    return L, K


@njit(error_model="numpy")
def characteristics_kernel(sep_force, kinf, b, k, tau, m, v0, g, res, status):
    """The six characteristics of ``N`` cases (``res`` (N, 6): duration,
    restitution, max_displacement, time_of_max_displacement, max_force,
    time_of_max_force); ``status`` non-zero where the case is handed back."""
    N, n = k.shape
    LMAX = max(3, n + 2)
    lam = np.empty(max(n, 1))
    quad = np.empty((3, 3))
    lin = np.empty(n + 4)
    srt = np.empty((4, max(n, 1)))
    xo = np.empty(4 + 2 * LMAX + 4 * KMAX)
    W = np.empty((7, _CHUNK + 1))
    out = np.empty(6)
    H = np.empty((6, 2 + LMAX + 2 * KMAX))
    X = np.empty(LMAX + 4 * KMAX)
    B = np.empty(LMAX + 2 * KMAX)
    for i in range(N):
        for j in range(xo.shape[0]):
            xo[j] = 0.0
        st = expsum_one(kinf[i], b[i], k[i], tau[i], m[i], v0[i], g[i], lam, quad, lin, srt, xo)
        if st == 0:
            L, K = _load_xo(xo, m[i], g[i], H, X)
            st = events_one(sep_force, H, X, B, L, K, W, out)
        status[i] = st
        if st != 0:
            for q in range(6):
                res[i, q] = math.nan
            continue
        tc = out[0]
        e = 0.0
        if math.isfinite(tc):
            v_tc = out[5]           # v(t_c) from the search where it has it: the same value
            if v_tc != v_tc:
                _basis(tc, X, B, L, K)
                v_tc = _comb(_V, tc, H, B, L, K)
            e = -v_tc / v0[i] + 0.0
        res[i, 0] = tc
        res[i, 1] = e
        res[i, 2] = out[1]
        res[i, 3] = out[2]
        res[i, 4] = out[3]
        res[i, 5] = out[4]


def compiled_x(kinf, b, k, tau, m, v0, g):
    """The ExpSum of ``x`` of ``N`` cases from :func:`expsum_kernel`, padded
    as ``linear._pad_concat`` pads, and the indices of the cases handed back
    (their rows are placeholders)."""
    N, n = k.shape
    LMAX = lmax_of(n)
    xo = np.empty((N, width_of(n)))
    status = np.zeros(N, dtype=np.int64)
    f = np.ascontiguousarray
    expsum_kernel(f(kinf, float), f(b, float), f(k, float), f(tau, float), f(m, float),
                  f(v0, float), f(g, float), xo, status)
    back = np.nonzero(status)[0]
    ok = status == 0
    Ls = np.where(ok, xo[:, 2], 0).astype(int)
    Ks = np.where(ok, xo[:, 3], 0).astype(int)
    L = int(Ls.max()) if N else 0
    K = int(Ks.max()) if N else 0
    o = 4 + 2 * LMAX
    jl = np.arange(L)[None, :] < Ls[:, None]
    jk = np.arange(K)[None, :] < Ks[:, None]
    mu = np.where(jl, xo[:, 4:4 + L], -1.0)
    a = np.where(jl, xo[:, 4 + LMAX:4 + LMAX + L], 0.0)
    beta = np.where(jk, xo[:, o:o + K], 1.0)
    w2 = np.where(jk, xo[:, o + KMAX:o + KMAX + K], 0.0)
    P = np.where(jk, xo[:, o + 2 * KMAX:o + 2 * KMAX + K], 0.0)
    Q = np.where(jk, xo[:, o + 3 * KMAX:o + 3 * KMAX + K], 0.0)
    return ExpSum(xo[:, 0].copy(), xo[:, 1].copy(), mu, a, beta, w2, P, Q), back
