r"""Exact solution of the impact of a rigid mass on any linear (Prony) layer.

Equations of motion during contact (penetration :math:`x`, positive in
compression; gravity :math:`g` pushes the impactor into the layer):

.. math::

   m\ddot x = m g - F,\qquad F = k_\infty x + b\dot x + \sum_{i=1}^n F_i,\qquad
   \dot F_i = k_i\dot x - F_i/\tau_i,

with :math:`x(0)=0`, :math:`\dot x(0)=v_0`, :math:`F_i(0)=0`.  In the
state :math:`y = (x, \dot x, F_1, \dots, F_n)` this is the linear system
:math:`\dot y = A y + c`.  Its Laplace transform gives

.. math::

   X(s) = \frac{(v_0 s + g)\prod_i (s + 1/\tau_i)}{s\,\det(sI - A)} ,

a rational function.  The roots of :math:`\det(sI-A)` (the eigenvalues of
:math:`A`) are grouped into real quadratic factors (complex-conjugate pairs,
and neighbouring real roots) and single real roots; the partial-fraction
numerators are computed by exact arithmetic in the quotient rings
:math:`\mathbb R[s]/(q(s))`, never by dividing by a difference of roots.  The
result is an :class:`~viscoimpact.solvers.expsum.ExpSum` that stays accurate when roots
merge (critical damping, the standard solid's :math:`D = 0`).

For one- and two-pole systems (Kelvin--Voigt, Maxwell) the quadratic factor is
formed from the coefficients directly, which is the closed form of Sections 2,
3, 7 and 8 of [1]_.
"""

from __future__ import annotations

import math

import numpy as np

from .. import _accel
from ._kernel_linear import compiled_x
from .branches import _NEGLIGIBLE, fast_relaxation, merge_branches, needs_numpy  # noqa: F401
from .expsum import ExpSum

__all__ = ["LinearImpactSolution", "solve_linear", "linear_solution", "merge_branches",
           "needs_numpy", "fast_relaxation"]


# ---------------------------------------------------------------------------
# quotient-ring arithmetic
# ---------------------------------------------------------------------------
def _qmul(a, b, p, r):
    a1, a0 = a
    b1, b0 = b
    c = a1 * b1
    return (a1 * b0 + a0 * b1 - c * p, a0 * b0 - c * r)


def _qinv(a, p, r):
    a1, a0 = a
    norm = a0 * a0 - a0 * a1 * p + a1 * a1 * r
    return (-a1 / norm, (a0 - a1 * p) / norm)


class _Groups:
    """Factorisation of the non-zero part of the characteristic polynomial.

    ``quad``: list of (p, r, w2) arrays, factor :math:`s^2 + ps + r`;
    ``lin``: list of mu arrays, factor :math:`s - \\mu`.
    """

    def __init__(self, quad, lin):
        self.quad = quad
        self.lin = lin


def _group_roots(roots):
    """Group the (N, d) roots of real polynomials; all cases must share the
    same number of complex roots.  Returns a :class:`_Groups`."""
    N, d = roots.shape
    im = roots.imag
    cplx = im > 0
    nc = int(cplx[0].sum()) if N else 0
    quad, lin = [], []
    if nc:
        order = np.argsort(~cplx, axis=1, kind="stable")[:, :nc]
        z = np.take_along_axis(roots, order, axis=1)
        for j in range(nc):
            re, ii = z[:, j].real, z[:, j].imag
            r_ = re * re + ii * ii
            w2 = np.where(ii * ii <= 8 * np.finfo(float).eps * r_, 0.0, ii * ii)
            quad.append((-2.0 * re, r_, w2))
    nr = d - 2 * nc
    if nr:
        realmask = im == 0
        order = np.argsort(~realmask, axis=1, kind="stable")[:, :nr]
        rr = np.sort(np.take_along_axis(roots.real, order, axis=1), axis=1)
        if nr % 2 == 0:
            cols = list(range(nr))
        else:
            # leave out the most isolated root (an even position keeps
            # neighbours paired); choose by smallest worst relative gap
            cands = list(range(0, nr, 2))
            metric = []
            for s in cands:
                rest = [c for c in range(nr) if c != s]
                worst = np.zeros(N)
                for i in range(0, len(rest), 2):
                    x1, x2 = rr[:, rest[i]], rr[:, rest[i + 1]]
                    gap = np.abs(x1 - x2) / np.maximum(np.abs(x1), np.abs(x2))
                    worst = np.maximum(worst, gap)
                metric.append(worst)
            pick = np.argmin(np.stack(metric, axis=1), axis=1)
            # build per-case column orders
            orders = np.array([[s] + [c for c in range(nr) if c != s] for s in cands])
            colmat = orders[pick]  # (N, nr): first entry is the single root
            rr = np.take_along_axis(rr, colmat, axis=1)
            lin.append(rr[:, 0])
            cols = list(range(1, nr))
        for i in range(0, len(cols), 2):
            x1, x2 = rr[:, cols[i]], rr[:, cols[i + 1]]
            half = 0.5 * (x1 - x2)
            r_ = x1 * x2
            w2 = np.where(half * half <= 8 * np.finfo(float).eps * np.abs(r_), 0.0, -half * half)
            quad.append((-(x1 + x2), r_, w2))
    return _Groups(quad, lin)


_TWO_PI_3 = 2.0943951023931957


def _cubic_factor(a, b, c, newton=2):
    """Factor s^3 + a s^2 + b s + c = (s - mu)(s^2 + p s + r), all real, with
    mu the most isolated real root (a merging pair stays in the quadratic).

    Cardano (cancellation-free branch) for one real root, the trigonometric
    form for three; two Newton steps polish mu; the quadratic follows by exact
    deflation.  Measured against mpmath on near-double roots (benchmarks/,
    docs/performance.md): coefficient errors <= 7e-13, faster than LAPACK.
    """
    # nondimensionalise s = sig s', sig a power of two of the size of the roots:
    # exact, and (P/3)^3, (Q/2)^2 can no longer overflow or underflow (rates
    # ~1e52 gave Q^2 = inf and a restitution 3 % off)
    with np.errstate(invalid="ignore", over="ignore"):
        size = np.maximum(np.maximum(np.abs(a), np.sqrt(np.abs(b))), np.cbrt(np.abs(c)))
    e = np.frexp(np.where(np.isfinite(size) & (size > 0), size, 1.0))[1]
    a, b, c = np.ldexp(a, -e), np.ldexp(b, -2 * e), np.ldexp(c, -3 * e)
    mu, p, r = _cubic_factor_scaled(a, b, c, newton)
    return np.ldexp(mu, e), np.ldexp(p, e), np.ldexp(r, 2 * e)


def _cubic_factor_scaled(a, b, c, newton):
    """:func:`_cubic_factor` for coefficients of roots of size ~1."""
    a3 = a / 3.0
    P = b - a * a3
    Q = (2.0 * a3 * a3 - b) * a3 + c
    disc = (0.5 * Q) ** 2 + (P / 3.0) ** 3
    with np.errstate(invalid="ignore", divide="ignore"):
        u = np.cbrt(-0.5 * Q - np.copysign(np.sqrt(np.maximum(disc, 0.0)), Q))
        y1 = np.where(u != 0, u - P / (3.0 * u), 0.0)
        rr = np.sqrt(np.maximum(-P / 3.0, 0.0))
        cphi = np.clip(-0.5 * Q / np.where(rr > 0, rr ** 3, 1.0), -1.0, 1.0)
        phi = np.arccos(cphi) / 3.0
        top = 2.0 * rr * np.cos(phi)
        mid = 2.0 * rr * np.cos(phi - _TWO_PI_3)
        bot = 2.0 * rr * np.cos(phi + _TWO_PI_3)
        y3 = np.where(top - mid > mid - bot, top, bot)
    mu = np.where(disc > 0, y1, y3) - a3
    for _ in range(newton):
        f = ((mu + a) * mu + b) * mu + c
        df = (3.0 * mu + 2.0 * a) * mu + b
        with np.errstate(invalid="ignore", divide="ignore"):
            mu = np.where(df != 0, mu - f / df, mu)
    with np.errstate(invalid="ignore", divide="ignore"):
        r = -c / mu
        # p = a + mu cancels when the pair is far slower than mu (a lightly
        # damped standard solid with tau << 1/omega0: the pair's damping, ~1e-10
        # of its frequency, came out 0); Vieta's b = r - mu p has no cancellation
        # there: take the form with the smaller rounding error
        far = mu * mu > np.abs(r) + np.abs(b)
        p = np.where(far & (mu != 0), (r - b) / np.where(mu != 0, mu, 1.0), a + mu)
    return mu, p, r


def _pmul(a, b):
    """Product of polynomials with coefficient arrays (N, da), (N, db), highest first."""
    N, da = a.shape
    db = b.shape[1]
    out = np.zeros((N, da + db - 1))
    for i in range(da):
        out[:, i:i + db] += a[:, i:i + 1] * b
    return out


def _padd(a, b):
    """Sum of polynomials (highest first), right-aligned."""
    d = max(a.shape[1], b.shape[1])
    out = np.zeros((a.shape[0], d))
    out[:, d - a.shape[1]:] += a
    out[:, d - b.shape[1]:] += b
    return out


def _pdeflate(a, root):
    """Exact quotient of ``a`` by ``(s - root)`` (synthetic division, remainder dropped)."""
    N, d = a.shape
    q = np.zeros((N, d - 1))
    acc = np.zeros(N)
    for j in range(d - 1):
        acc = acc * root + a[:, j]
        q[:, j] = acc
    return q


def _qscale(a, L, sig):
    """Normalise the ring element ``exp(L) (a1 s + a0)``: the products of many
    factors of a stiff series (r ~ 1e16 each) would overflow otherwise."""
    m = np.maximum(np.abs(a[0]) * sig, np.abs(a[1]))
    m = np.where((m > 0) & np.isfinite(m), m, 1.0)
    return (a[0] / m, a[1] / m), L + np.log(m)


def _lscale(v, L):
    m = np.abs(v)
    m = np.where((m > 0) & np.isfinite(m), m, 1.0)
    return v / m, L + np.log(m)


class _Numerator:
    """A numerator polynomial, as a product of linear factors or as coefficients.

    Its residues are returned as ``(value, log_scale)``: the value times
    ``exp(log_scale)``, so that no intermediate product over- or underflows.
    """

    def __init__(self, factors=None, poly=None, lead=1.0):
        self.factors = factors
        self.poly = poly
        self.lead = lead

    def mod_quad(self, p, r, N, sig):
        zero, one = np.zeros(N), np.ones(N)
        L = np.zeros(N)
        if self.poly is not None:
            acc = (zero, zero)
            for j in range(self.poly.shape[1]):
                a1, a0 = acc
                with np.errstate(under="ignore"):
                    c = self.poly[:, j] * np.exp(-L)
                acc, L = _qscale((a0 - a1 * p, -a1 * r + c), L, sig)
            return acc, L
        acc = (zero, self.lead * one)
        for (al, ga) in self.factors:
            acc, L = _qscale(_qmul(acc, (al * one, ga * one), p, r), L, sig)
        return acc, L

    def at(self, mu, N):
        L = np.zeros(N)
        if self.poly is not None:
            acc = np.zeros(N)
            for j in range(self.poly.shape[1]):
                with np.errstate(under="ignore"):
                    c = self.poly[:, j] * np.exp(-L)
                acc, L = _lscale(acc * mu + c, L)
            return acc, L
        acc = self.lead * np.ones(N)
        for (al, ga) in self.factors:
            acc, L = _lscale(acc * (al * mu + ga), L)
        return acc, L


#: real roots further apart than this ratio are kept as separate linear
#: factors: paired in one quadratic, the slow root's contribution would be the
#: difference of two large numbers (lost for ratios beyond ~1e8)
_SPLIT_RATIO = 0.25


def _split_far_real_pairs(idx, groups):
    """Split quadratic factors with two well-separated real roots into linear
    factors, per case; returns a list of (idx, groups) with uniform structure."""
    if not groups.quad:
        return [(idx, groups)]
    flags = []
    roots = []
    for (p, r, w2) in groups.quad:
        w = np.sqrt(np.maximum(-w2, 0.0))
        big = -0.5 * p - np.copysign(w, p)          # larger-magnitude root
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            small = np.where(big != 0, r / big, 0.0)  # product formula: no cancellation
            ratio = np.abs(small) / np.abs(big)
        flags.append((w2 < 0) & (ratio < _SPLIT_RATIO) & (r != 0))
        roots.append((big, small))
    F = np.stack(flags, axis=1)
    if not F.any():
        return [(idx, groups)]
    out = []
    patterns, inv = np.unique(F, axis=0, return_inverse=True)
    for j, pat in enumerate(patterns):
        sel = np.nonzero(inv.reshape(-1) == j)[0]
        quad, lin = [], [mu[sel] for mu in groups.lin]
        for q, (p, r, w2), (big, small) in zip(pat, groups.quad, roots):
            if q:
                lin += [big[sel], small[sel]]
            else:
                quad.append((p[sel], r[sel], w2[sel]))
        out.append((idx[sel], _Groups(quad, lin)))
    return out


def _partial_fractions(groups, z, num, N):
    r"""ExpSum of :math:`Y(s) = \mathrm{num}(s) / (s^z \prod_G q_G(s))`, ``z`` in 0, 1, 2.

    All products are carried as normalised values with a separate log-scale.
    """
    one = np.ones(N)
    zero = np.zeros(N)
    betas, w2s, Ps, Qs = [], [], [], []
    for gi, (p, r, w2) in enumerate(groups.quad):
        sig = np.sqrt(np.abs(r)) + np.abs(p)
        sig = np.where(sig > 0, sig, 1.0)
        nm, Ln = num.mod_quad(p, r, N, sig)
        den, Ld = (zero, one), np.zeros(N)
        for hj, (ph, rh, _) in enumerate(groups.quad):
            if hj != gi:
                den, Ld = _qscale(_qmul(den, (ph - p, rh - r), p, r), Ld, sig)
        for mu in groups.lin:
            den, Ld = _qscale(_qmul(den, (one, -mu), p, r), Ld, sig)
        for _ in range(z):
            den, Ld = _qscale(_qmul(den, (one, zero), p, r), Ld, sig)
        A, B = _qmul(nm, _qinv(den, p, r), p, r)
        with np.errstate(over="ignore", under="ignore"):
            f = np.exp(Ln - Ld)
        A, B = A * f, B * f
        beta = 0.5 * p
        betas.append(beta)
        w2s.append(w2)
        Ps.append(A)
        Qs.append(B - A * beta)
    mus, avals = [], []
    for li, mu in enumerate(groups.lin):
        den, Ld = one.copy(), np.zeros(N)
        for (ph, rh, _) in groups.quad:
            den, Ld = _lscale(den * (mu * mu + ph * mu + rh), Ld)
        for lj, mu2 in enumerate(groups.lin):
            if lj != li:
                den, Ld = _lscale(den * (mu - mu2), Ld)
        for _ in range(z):
            den, Ld = _lscale(den * mu, Ld)
        nv, Ln = num.at(mu, N)
        with np.errstate(over="ignore", under="ignore"):
            avals.append(nv / den * np.exp(Ln - Ld))
        mus.append(mu)
    if z == 0:
        c0, c1 = zero, zero
    elif z == 1:
        den, Ld = one.copy(), np.zeros(N)
        for (ph, rh, _) in groups.quad:
            den, Ld = _lscale(den * rh, Ld)
        for mu in groups.lin:
            den, Ld = _lscale(den * (-mu), Ld)
        nv, Ln = num.at(zero, N)
        with np.errstate(over="ignore", under="ignore"):
            c0, c1 = nv / den * np.exp(Ln - Ld), zero
    else:  # ring modulo s^2 (p = r = 0)
        nm, Ln = num.mod_quad(zero, zero, N, one)
        den, Ld = (zero, one), np.zeros(N)
        for (ph, rh, _) in groups.quad:
            den, Ld = _qscale(_qmul(den, (ph, rh), 0.0, 0.0), Ld, one)
        for mu in groups.lin:
            den, Ld = _qscale(_qmul(den, (one, -mu), 0.0, 0.0), Ld, one)
        c0, c1 = _qmul(nm, _qinv(den, 0.0, 0.0), 0.0, 0.0)
        with np.errstate(over="ignore", under="ignore"):
            f = np.exp(Ln - Ld)
        c0, c1 = c0 * f, c1 * f

    def stack(lst):
        return np.stack(lst, axis=1) if lst else np.zeros((N, 0))

    return ExpSum(c0, c1, stack(mus), stack(avals), stack(betas), stack(w2s),
                  stack(Ps), stack(Qs))


def _pad_concat(parts, idxs, N):
    """Concatenate ExpSums of different term counts into one of N cases."""
    L = max(p.mu.shape[1] for p in parts)
    K = max(p.beta.shape[1] for p in parts)
    out = ExpSum(np.zeros(N), np.zeros(N), np.full((N, L), -1.0), np.zeros((N, L)),
                 np.ones((N, K)), np.zeros((N, K)), np.zeros((N, K)), np.zeros((N, K)))
    for p, idx in zip(parts, idxs):
        out.c0[idx] = p.c0
        out.c1[idx] = p.c1
        nl, nk = p.mu.shape[1], p.beta.shape[1]
        out.mu[idx, :nl] = p.mu
        out.a[idx, :nl] = p.a
        out.beta[idx, :nk] = p.beta
        out.w2[idx, :nk] = p.w2
        out.P[idx, :nk] = p.P
        out.Q[idx, :nk] = p.Q
    return out


def _add(a, b):
    """Sum of two ExpSums with the same exponents."""
    return ExpSum(a.c0 + b.c0, a.c1 + b.c1, a.mu, a.a + b.a, a.beta, a.w2, a.P + b.P,
                  a.Q + b.Q)


class LinearImpactSolution:
    """Exact contact-phase solution of ``N`` linear impacts (flattened).

    Parameters
    ----------
    kinf, b, m, v0, g : ndarray (N,)
    k, tau : ndarray (N, n)
    x0 : ndarray (N,), optional
        Penetration at the start of contact (default 0) [m].
    F0 : ndarray (N, n), optional
        Branch forces at the start of contact (default 0) [N].  With ``x0``
        they describe a layer that has not recovered from an earlier contact.

    Attributes
    ----------
    x : ExpSum
        Penetration :math:`x(t)` [m].
    """

    def __init__(self, kinf, b, k, tau, m, v0, g, x0=None, F0=None):
        self.kinf, self.b, self.k, self.tau = kinf, b, k, tau
        self.m, self.v0, self.g = m, v0, g
        N, n = k.shape
        self.N, self.n = N, n
        self.x0 = np.zeros(N) if x0 is None else np.asarray(x0, dtype=float)
        self.F0 = np.zeros((N, n)) if F0 is None else np.asarray(F0, dtype=float)
        self._classes = self._make_classes()  # (idx, z, groups)
        self._branch = {}
        self._force = None
        if x0 is None and F0 is None:
            self.x = self._expsum(lambda sl: _Numerator(
                [(self.v0[sl], self.g[sl])] +
                [(np.ones(len(sl)), 1.0 / self.tau[sl, i]) for i in range(n)]))
        else:
            self.x = self._expsum(lambda sl: _Numerator(poly=self._x_numerator(sl)))

    def _make_classes(self):
        out = []
        positive = self.kinf > 0
        for cls_mask, z in ((positive, 1), (~positive, 2)):
            idx = np.nonzero(cls_mask)[0]
            if idx.size == 0:
                continue
            for sub_idx, groups in self._factorise(idx, z):
                for sidx, sgroups in _split_far_real_pairs(sub_idx, groups):
                    out.append((sidx, z, sgroups))
        return out

    # -- polynomials of the Laplace transform -------------------------------
    def _relax_polys(self, sl):
        N = len(sl)
        lin = [np.stack([np.ones(N), 1.0 / self.tau[sl, i]], axis=1) for i in range(self.n)]
        return lin

    def _prod(self, polys, N):
        out = np.ones((N, 1))
        for q in polys:
            out = _pmul(out, q)
        return out

    def _add_branch_terms(self, acc, coef, lin, N):
        r""":math:`acc(s) + \sum_i c_i\,s\prod_{j\ne i} l_j(s)` with the
        coefficients ``coef`` (N, n) and the relaxation factors ``lin``."""
        for i in range(self.n):
            rest = self._prod([q for j, q in enumerate(lin) if j != i], N)
            acc = _padd(acc, _pmul(np.stack([coef[:, i], np.zeros(N)], axis=1), rest))
        return acc

    def _char_poly(self, sl):
        r"""Monic :math:`\hat D(s) = \det(sI - A)`."""
        N = len(sl)
        m = self.m[sl]
        lin = self._relax_polys(sl)
        quad = np.stack([np.ones(N), self.b[sl] / m, self.kinf[sl] / m], axis=1)
        D = _pmul(quad, self._prod(lin, N))
        return self._add_branch_terms(D, self.k[sl] / m[:, None], lin, N)

    def _x_numerator(self, sl):
        r"""Numerator of :math:`X(s) = N_x(s) / (s \hat D(s))`."""
        N = len(sl)
        m = self.m[sl]
        x0 = self.x0[sl]
        lin = self._relax_polys(sl)
        Pi = self._prod(lin, N)
        first = _pmul(np.stack([x0, self.v0[sl] + self.b[sl] * x0 / m, np.zeros(N)], axis=1), Pi)
        num = _padd(first, self.g[sl][:, None] * Pi)
        c = (self.k[sl] * x0[:, None] - self.F0[sl]) / m[:, None]
        return self._add_branch_terms(num, c, lin, N)

    # -- characteristic roots ------------------------------------------------
    def _matrix(self, idx, z):
        m = self.m[idx]
        k, tau = self.k[idx], self.tau[idx]
        n = self.n
        off = 1 if z == 1 else 0  # include the x row/column when kinf > 0
        d = n + 1 + off
        A = np.zeros((len(idx), d, d))
        iv = off
        if off:
            A[:, 0, 1] = 1.0
            A[:, 1, 0] = -self.kinf[idx] / m
        A[:, iv, iv] = -self.b[idx] / m
        # branch forces per unit mass (F_i/m): the same eigenvalues, and every
        # entry a rate or a squared rate (-1/m and k_i overflowed the products
        # of the cubic's coefficients for m = 1e-300 kg)
        for i in range(n):
            A[:, iv, iv + 1 + i] = -1.0
            A[:, iv + 1 + i, iv] = k[:, i] / m
            A[:, iv + 1 + i, iv + 1 + i] = -1.0 / tau[:, i]
        return A

    def _factorise(self, idx, z):
        A = self._matrix(idx, z)
        # in the time unit 1/sigma, sigma = 2^e ~ sqrt(k0/m), and the state
        # (x, v/sigma, F_i/(m sigma^2)) every entry is O(1) and the roots are
        # those of A over sigma, exactly (powers of two): the products of
        # entries in the cubic's coefficients cannot overflow (m = 1e-300 kg)
        with np.errstate(all="ignore"):
            lw = 0.5 * (np.log2(self.kinf[idx] + self.k[idx].sum(axis=1)) - np.log2(self.m[idx]))
        e = np.where(np.isfinite(lw), np.round(lw), 0.0).astype(int)
        off = 1 if z == 1 else 0
        lev = np.array([0] * off + [1] + [2] * self.n)
        shift = (lev[None, :] - lev[:, None] - 1)[None, :, :] * e[:, None, None]
        A = np.ldexp(A, shift)
        out = []
        for pos, g in self._factorise_unit(A, lambda roots: self._check_roots(idx, z, e, roots)):
            ep = e[pos]
            quad = [(np.ldexp(p, ep), np.ldexp(r, 2 * ep), np.ldexp(w2, 2 * ep))
                     for p, r, w2 in g.quad]
            out.append((idx[pos], _Groups(quad, [np.ldexp(mu, ep) for mu in g.lin])))
        return out

    def _check_roots(self, idx, z, e, roots):
        r"""The eigenvalues (in the time unit 1/sigma, sigma = 2^e), their
        lightly damped pairs refined (:meth:`_refine_light_pairs`), must be
        roots of the characteristic function in partial-fraction form,
        :math:`f(s) = s^2 + \beta s + \kappa_\infty + s\sum_i \kappa_i/(s + \lambda_i)`
        (unit mass; without the x row, :math:`f(s)/s`), to a relative residual
        of 1e-6 of its terms.  An eigenvalue solver is backward stable for the
        matrix, not for the parameters: with time scales ~1e30 apart the slow
        roots are lost (NaN histories); that is an error naming the rates.
        Returns the roots."""
        sig = np.ldexp(1.0, e)[:, None]
        m = self.m[idx][:, None]
        beta = self.b[idx][:, None] / m / sig
        kap = self.kinf[idx][:, None] / m / sig ** 2
        ki = self.k[idx][:, None, :] / m[:, :, None] / (sig ** 2)[:, :, None]
        li = 1.0 / self.tau[idx][:, None, :] / sig[:, :, None]
        roots = self._refine_light_pairs(roots, z, beta, kap, ki, li)
        s_ = roots
        with np.errstate(all="ignore"):
            br = ki / (s_[:, :, None] + li)
            if z == 1:
                terms = [s_ * s_, beta * s_, kap + 0 * s_, s_ * br.sum(axis=2)]
                size = np.abs(s_) ** 2 + np.abs(beta * s_) + kap + np.abs(s_) * np.abs(br).sum(axis=2)
            else:
                terms = [s_, beta + 0 * s_, br.sum(axis=2)]
                size = np.abs(s_) + beta + np.abs(br).sum(axis=2)
            res = np.abs(sum(terms)) / size
            # roots next to a pole -lambda_i (nearly equal relaxation times) carry
            # residues of that size: their position within the gap is not vetted
            near_pole = (np.abs(s_[:, :, None] + li) <= 1e-6 * li).any(axis=2)
        bad = ~(res <= 1e-6) & ~near_pole
        if bad.any():
            i = int(np.nonzero(bad.any(axis=1))[0][0])
            lam = np.abs(roots[i]) * float(sig[i, 0])
            raise ValueError(
                f"the time scales of the impact are too far apart for double precision: its "
                f"rates span {lam.min():.3g} .. {lam.max():.3g} 1/s (kinf={self.kinf[idx][i]:.6g}, "
                f"b={self.b[idx][i]:.6g}, k={self.k[idx][i].tolist()}, "
                f"tau={self.tau[idx][i].tolist()}, m={self.m[idx][i]:.6g})")
        return roots

    @staticmethod
    def _refine_light_pairs(roots, z, beta, kap, ki, li):
        r"""Lightly damped pairs :math:`s = -a \pm i\omega`, :math:`a \le
        10^{-4}\omega`, again by two Newton steps on :math:`f` from
        :math:`i\omega`.  The eigenvalue solver places every root to about
        :math:`\epsilon` times the largest, so the decay rate :math:`a` of a
        pair next to branches relaxing 1e9 times faster came out with the
        wrong sign (a growing oscillation; ``fuzz_library.py`` seed 150, input
        9175).  At :math:`s = i\omega` the imaginary part of :math:`f`,
        :math:`\beta\omega + \sum_i \kappa_i\omega\lambda_i/(\omega^2 +
        \lambda_i^2)`, is a sum of positive terms, so the first step gives
        :math:`a` to round-off of itself (first-order perturbation); the
        second removes its :math:`O(a/\omega)` error."""
        cpx = (roots.imag > 0) & (np.abs(roots.real) <= 1e-4 * np.abs(roots.imag))
        if not cpx.any():
            return roots
        rows, cols = np.nonzero(cpx)
        s = 1j * roots.imag[rows, cols]
        b, k0, kb, lb = beta[rows, 0], kap[rows, 0], ki[rows, 0, :], li[rows, 0, :]
        with np.errstate(all="ignore"):
            for _ in range(2):
                q = s[:, None] + lb
                br = kb / q
                if z == 1:
                    f = s * s + b * s + k0 + s * br.sum(axis=1)
                    fp = 2.0 * s + b + (kb * lb / (q * q)).sum(axis=1)
                else:
                    f = s + b + br.sum(axis=1)
                    fp = 1.0 - (kb / (q * q)).sum(axis=1)
                s = s - f / fp
        good = np.isfinite(s) & (s.imag > 0)
        out = roots.copy()
        r, c = rows[good], cols[good]
        out[r, c] = s[good]
        # the conjugate partner: the root nearest the conjugate of the old root
        part = np.argmin(np.abs(roots[r] - np.conj(roots[r, c])[:, None]), axis=1)
        out[r, part] = np.conj(s[good])
        return out

    @staticmethod
    def _factorise_unit(A, check=None):
        """Root groups of the matrices A (cases on axis 0): a list of
        (positions, groups); ``check(roots)`` vets (and refines) eigenvalues."""
        N = A.shape[0]
        idx = np.arange(N)
        d = A.shape[1]
        if d == 2:
            p = -(A[:, 0, 0] + A[:, 1, 1])
            r = A[:, 0, 0] * A[:, 1, 1] - A[:, 0, 1] * A[:, 1, 0]
            w2 = r - 0.25 * p * p
            # omega^2 within round-off of r: the pair is critical (merged roots)
            w2 = np.where(np.abs(w2) <= 8 * np.finfo(float).eps * np.abs(r), 0.0, w2)
            return [(idx, _Groups([(p, r, w2)], []))]
        if d == 1:
            return [(idx, _Groups([], [A[:, 0, 0]]))]
        if d == 3:
            # standard solid (and two-branch fluids): closed-form cubic
            tr = A[:, 0, 0] + A[:, 1, 1] + A[:, 2, 2]
            m2 = (A[:, 0, 0] * A[:, 1, 1] - A[:, 0, 1] * A[:, 1, 0]
                  + A[:, 0, 0] * A[:, 2, 2] - A[:, 0, 2] * A[:, 2, 0]
                  + A[:, 1, 1] * A[:, 2, 2] - A[:, 1, 2] * A[:, 2, 1])
            det = (A[:, 0, 0] * (A[:, 1, 1] * A[:, 2, 2] - A[:, 1, 2] * A[:, 2, 1])
                   - A[:, 0, 1] * (A[:, 1, 0] * A[:, 2, 2] - A[:, 1, 2] * A[:, 2, 0])
                   + A[:, 0, 2] * (A[:, 1, 0] * A[:, 2, 1] - A[:, 1, 1] * A[:, 2, 0]))
            mu, p, r = _cubic_factor(-tr, m2, -det)
            ok = np.isfinite(mu) & np.isfinite(p) & np.isfinite(r) & (mu != 0)
            if ok.all():
                w2 = r - 0.25 * p * p
                w2 = np.where(np.abs(w2) <= 8 * np.finfo(float).eps * np.abs(r), 0.0, w2)
                return [(idx, _Groups([(p, r, w2)], [mu]))]
        roots = np.linalg.eigvals(A)
        if check is not None:
            roots = check(roots)
        ncplx = (roots.imag > 0).sum(axis=1)
        out = []
        for c in np.unique(ncplx):
            sel = ncplx == c
            out.append((idx[sel], _group_roots(roots[sel])))
        return out

    def _expsum(self, num_of, dz=0):
        parts, idxs = [], []
        for idx, z, groups in self._classes:
            parts.append(_partial_fractions(groups, z - dz, num_of(idx), len(idx)))
            idxs.append(idx)
        return _pad_concat(parts, idxs, self.N)

    # -- derived histories ----------------------------------------------------
    def force(self):
        r"""Contact force :math:`F = k_\infty x + b\dot x + \sum_i F_i` [N] as
        an ExpSum (the same exponents as ``x``; equal to :math:`m(g - \ddot x)`).

        From a layer at rest (``x0``, ``F0`` zero) each branch force has the
        numerator :math:`k_i (v_0 s + g)\prod_{j\ne i}(s + 1/\tau_j)`, a product
        of linear factors, so its residue at a root near :math:`-1/\tau_i` is
        accurate to round-off.  :math:`m(g - \ddot x)` multiplies the
        round-off of that residue in ``x`` by the squared rate: relaxation
        rates 1e10 times the contact's left the force garbage of 1e-5 of its
        size during the fast transient, 1e89 times garbage of 1e75 (and its
        second derivative overflowed)."""
        if self._force is None:
            F2 = self.x.derivative(2).scale(-self.m, self.m * self.g)
            if self.n and not (np.any(self.x0) or np.any(self.F0)):
                F = self.x.derivative().scale(self.b, 0.0)
                F = _add(F, self.x.scale(self.kinf))
                for i in range(self.n):
                    F = _add(F, self._rest_branch_force(i))
                # terms slower than sqrt(k0/m) from m(g - x''): there the sum of the
                # branch forces cancels (a creep of the force of 1e-13 N under m g =
                # 8e12 N came out 0.01 N), and x'' multiplies round-off by less
                with np.errstate(all="ignore"):
                    w0 = np.sqrt((self.kinf + self.k.sum(axis=1)) / self.m)[:, None]
                    fast_l = np.abs(F.mu) > w0
                    fast_q = np.sqrt(np.abs(F.beta * F.beta + F.w2)) > w0
                F2 = ExpSum(F2.c0, F2.c1, F2.mu, np.where(fast_l, F.a, F2.a), F2.beta, F2.w2,
                            np.where(fast_q, F.P, F2.P), np.where(fast_q, F.Q, F2.Q))
            self._force = F2
        return self._force

    def _rest_branch_force(self, i):
        """:meth:`branch_force` from rest, from its factored numerator."""
        n = self.n

        def num(sl):
            one = np.ones(len(sl))
            fac = [(self.v0[sl], self.g[sl])] + [(one, 1.0 / self.tau[sl, j])
                                                 for j in range(n) if j != i]
            return _Numerator(fac, lead=self.k[sl, i])
        return self._expsum(num, dz=1)

    def branch_force(self, i):
        r"""Force :math:`F_i(t)` [N] in Maxwell branch ``i`` as an ExpSum.

        :math:`F_i(s) = [k_i(N_x - x_0\hat D) + F_{i0}\hat D] / ((s + 1/\tau_i)\hat D)`;
        the numerator vanishes at :math:`s = -1/\tau_i` and is deflated exactly.
        """
        if i not in self._branch:
            def num(sl):
                Nx = self._x_numerator(sl)
                D = self._char_poly(sl)
                top = _padd(self.k[sl, i][:, None] * Nx,
                            (self.F0[sl, i] - self.k[sl, i] * self.x0[sl])[:, None] * D)
                return _Numerator(poly=_pdeflate(top, -1.0 / self.tau[sl, i]))
            self._branch[i] = self._expsum(num, dz=1)
        return self._branch[i]

    def state(self, t):
        """Full state ``(x, v, F_1..F_n)`` at times ``t`` (N,) as an (N, n+2) array."""
        t = np.asarray(t, dtype=float)
        cols = [self.x(t), self.x.derivative()(t)]
        cols += [self.branch_force(i)(t) for i in range(self.n)]
        return np.stack(cols, axis=1)


def flat_cases(prony, m, v0, g, shape=None):
    """The cases of a Prony model with ``m`` [kg], ``v0`` [m/s], ``g`` [m/s^2],
    broadcast (to ``shape``, by default their broadcast shape) and flattened.

    Returns ``(shape, (kinf, b, k, tau, m, v0, g))``: the arguments of
    :class:`LinearImpactSolution`, ``k`` and ``tau`` of shape (N, n), the
    others (N,).
    """
    n = prony.n_branches
    if shape is None:
        shape = np.broadcast_shapes(prony.kinf.shape, np.shape(m), np.shape(v0), np.shape(g))
    N = int(np.prod(shape))
    kinf = np.broadcast_to(prony.kinf, shape).reshape(N)
    b = np.broadcast_to(prony.b, shape).reshape(N)
    k = np.broadcast_to(prony.k, shape + (n,)).reshape(N, n)
    tau = np.broadcast_to(prony.tau, shape + (n,)).reshape(N, n)
    mm = np.broadcast_to(m, shape).reshape(N)
    vv = np.broadcast_to(v0, shape).reshape(N)
    gg = np.broadcast_to(g, shape).reshape(N)
    return shape, (kinf, b, k, tau, mm, vv, gg)


def solve_linear(prony, m, v0, g):
    """Flatten and broadcast a Prony model with ``m``, ``v0``, ``g``.

    Returns ``(shape, LinearImpactSolution)``.
    """
    shape, cases = flat_cases(prony, m, v0, g)
    return shape, linear_solution(*cases)


class MergedImpactSolution:
    """The exact solution of cases some of which have equal or nearly equal
    relaxation times (see :func:`merge_branches`): each group of merged
    branches is a :class:`LinearImpactSolution`; ``x`` and ``force()`` cover
    every case, and :meth:`energy_balance` sums the energy terms over the
    merged branches (their stored and dissipated energies are the same
    quadrature of smooth functions of the rate as the displacement)."""

    def __init__(self, kinf, b, k, tau, m, v0, g, groups):
        self.kinf, self.b, self.k, self.tau = kinf, b, k, tau
        self.m, self.v0, self.g = m, v0, g
        self.N, self.n = k.shape
        self.parts = [(idx, _solution(kinf[idx], b[idx], kk, tt, m[idx], v0[idx], g[idx]))
                      for idx, kk, tt in groups]
        self.x = _pad_concat([p.x for _, p in self.parts], [i for i, _ in self.parts], self.N)

    def force(self):
        r"""Contact force [N] as an ExpSum: that of each group's solution
        (:meth:`LinearImpactSolution.force`), in the layout of ``x``."""
        return _pad_concat([p.force() for _, p in self.parts], [i for i, _ in self.parts],
                           self.N)

    def energy_balance(self, tc):
        from ..energy import EnergyBalance, energy_balance
        out = {f: np.empty(self.N) for f in EnergyBalance.__dataclass_fields__}
        for idx, part in self.parts:
            eb = energy_balance(part, np.asarray(tc, dtype=float)[idx])
            for f in out:
                out[f][idx] = getattr(eb, f)
        return EnergyBalance(**out)


class _CompiledSolution(LinearImpactSolution):
    """A :class:`LinearImpactSolution` whose ``x`` comes from the compiled
    kernel (:mod:`._kernel_linear`); the root classes that the branch forces
    need are made by the numpy path on first use."""

    def __init__(self, kinf, b, k, tau, m, v0, g, x):
        self.kinf, self.b, self.k, self.tau = kinf, b, k, tau
        self.m, self.v0, self.g = m, v0, g
        self.N, self.n = k.shape
        self.x0, self.F0 = np.zeros(self.N), np.zeros((self.N, self.n))
        self._branch, self._cls, self.x = {}, None, x

    @property
    def _classes(self):
        if self._cls is None:
            self._cls = self._make_classes()
        return self._cls

    def force(self):
        r"""Contact force :math:`F = m(g - \ddot x)` [N] as an ExpSum (the
        exponents of the compiled ``x``, which those of the numpy path's
        branch forces need not match to the last bit)."""
        return self.x.derivative(2).scale(-self.m, self.m * self.g)


def _solution(kinf, b, k, tau, m, v0, g):
    """The exact solution of cases without (nearly) equal relaxation times:
    ``x`` from the compiled kernel where numba is active (the cases it hands
    back by the numpy path; every case by the numpy path where
    :func:`fast_relaxation`)."""
    N = k.shape[0]
    if N and _accel.enabled(N) and not fast_relaxation(kinf, k, tau, m):
        x, back = compiled_x(kinf, b, k, tau, m, v0, g)
        if back.size:
            ok = np.setdiff1d(np.arange(N), back)
            xb = LinearImpactSolution(kinf[back], b[back], k[back], tau[back], m[back],
                                      v0[back], g[back]).x
            x = _pad_concat([x.take(ok), xb], [ok, back], N)
        return _CompiledSolution(kinf, b, k, tau, m, v0, g, x)
    return LinearImpactSolution(kinf, b, k, tau, m, v0, g)


def linear_solution(kinf, b, k, tau, m, v0, g):
    """:class:`LinearImpactSolution` of ``N`` impacts, or a
    :class:`MergedImpactSolution` where relaxation times are (nearly) equal.

    With numba (:mod:`viscoimpact._accel`) ``x`` is made by the compiled
    kernel :mod:`._kernel_linear` (any Prony series; the same to round-off
    as the numpy path); ``VISCOIMPACT_NO_NUMBA=1`` forces numpy."""
    groups = merge_branches(k, tau, kinf)
    if groups is None:
        return _solution(kinf, b, k, tau, m, v0, g)
    return MergedImpactSolution(kinf, b, k, tau, m, v0, g, groups)
