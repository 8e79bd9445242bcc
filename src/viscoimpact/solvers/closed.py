r"""Fused closed-form characteristics of Kelvin--Voigt and Maxwell impacts.

The fast path of :func:`viscoimpact.impact` (no gravity, force separation):
the same formulas as :mod:`viscoimpact.exact` ((1.10)--(1.22), (2.8)--(2.13)
in [1]_, continued to every damping ratio), rearranged for throughput and
evaluated in blocks with preallocated buffers:

* one :math:`\theta = \operatorname{atan2}(s, \eta)`, :math:`s = \sqrt{|1-\eta^2|}`,
  gives :math:`A = \theta/s` (time to maximum penetration, Eq. (1.15)) and,
  for Kelvin--Voigt, :math:`\omega_0 t_M = \max(3\theta - \pi, 0)/s`, which is
  Eq. (1.20) (:math:`3\theta-\pi = \operatorname{atan2}(s(1-4\eta^2), \eta(3-4\eta^2))`);
  for Maxwell :math:`\pi/2 + \arcsin\zeta = \pi - \theta` in Eq. (2.10);
* overdamped: :math:`\operatorname{artanh}(s/\eta) = \log(\eta + s)`, evaluated as
  ``log1p((eta - 1) + s)``;
* :math:`F_M/(m v_0\omega_0) = \max(e^{-\eta\omega_0 t_M}, 2\eta)` (interior maximum or
  the force at :math:`t = 0`), Eq. (1.21)--(1.22);
* :math:`1 - \eta^2` as :math:`(1-\eta)(1+\eta)`, accurate near :math:`\eta = 1`.

:func:`kelvin_voigt_scalar` and :func:`maxwell_scalar` are the same
operations, in the same order, on one case of Python floats (the scalar call
of :func:`viscoimpact.impact`, without numpy's per-call cost); the square
roots are correctly rounded in both, and ``math.atan2``/``exp``/``log1p``
are the C library's, which numpy's loops use on this machine's numpy build
(``tests/solvers/test_closed_fast.py`` holds the two to 1e-14 relative,
identical where the libraries agree).

Checked against :mod:`viscoimpact.exact` and the exact exponential-sum
solution in the tests (``tests/solvers/test_closed_fast.py``); designed and measured
in ``benchmarks/`` (``docs/performance.md``).
"""

import math
from math import atan2, exp, log1p, sqrt

import numpy as np

from .. import _accel
from .._accel import njit

PI = np.pi
_INF = float("inf")
_FMAX = 1.7976931348623157e308


def _A_block(eta, s, w, A, tmp, theta, msk):
    """theta = atan2(s, eta); A = damped_arctan_ratio(eta) (w = 1 - eta^2, s = sqrt|w|)."""
    np.arctan2(s, eta, out=theta)
    # s == 0 (eta == 1 exactly, the critical case): no division (0/0); A = 1 there
    nz = s != 0.0
    if w.min() >= 0.0:                     # all under-damped / critical
        np.divide(theta, s, out=A, where=nz)
    else:
        np.subtract(eta, 1.0, out=tmp)     # exact for eta in [0.5, 2]
        tmp += s
        np.log1p(tmp, out=tmp)             # artanh(s/eta) = log(eta + s)
        if w.max() <= 0.0:                 # all over-damped
            np.divide(tmp, s, out=A, where=nz)
        else:                              # mixed: exact branch-free select
            np.greater_equal(w, 0.0, out=msk)       # 1.0 / 0.0
            np.multiply(theta, msk, out=A)          # theta * f
            np.subtract(1.0, msk, out=msk)
            np.multiply(tmp, msk, out=msk)          # over * (1 - f)
            A += msk                                # x + 0 is exact
            np.divide(A, s, out=A, where=nz)
    if s.min() == 0.0:                     # eta == 1 exactly: A = 1
        A[s == 0.0] = 1.0


QUANTITIES = ("duration", "restitution", "max_displacement", "time_of_max_displacement",
              "max_force", "time_of_max_force")


def _outputs(n, out):
    """The six output arrays: new ones, or those of ``out`` (1-D float64 of
    length ``n``, contiguous: written in place)."""
    if out is None:
        return {q: np.empty(n) for q in QUANTITIES}
    return {q: out[q] for q in QUANTITIES}


def kelvin_voigt_characteristics(k, b, m, v0, chunk=16384, out=None):
    """The six characteristics of Kelvin-Voigt impacts: ``k`` and ``b`` 1-D
    arrays of one length, ``m`` and ``v0`` arrays of that length or floats;
    written into ``out`` (name -> array) if given."""
    n = k.size
    out = _outputs(n, out)
    if _accel.enabled(np.size(k), per_case=1e-7, per_call=1e-5):
        fused_into("kelvin_voigt", k, b, m, v0, out)
        return out
    C = min(chunk, n)
    sq, w0, eta, w, s, A, tmp, th, mk = (np.empty(C) for _ in range(9))
    v0s = np.ndim(v0) == 0
    # an amplitude beyond the double range becomes inf, which impact() reports
    # as a ValueError naming the inputs; no warning escapes
    with np.errstate(over="ignore"):
        _kelvin_voigt_blocks(k, b, m, v0, n, C, out, v0s, sq, w0, eta, w, s, A, tmp, th, mk)
    return out


def _kelvin_voigt_blocks(k, b, m, v0, n, C, out, v0s, sq, w0, eta, w, s, A, tmp, th, mk):
    ms = np.ndim(m) == 0
    for lo in range(0, n, C):
        hi = min(n, lo + C); L = hi - lo
        if L != C:
            sq, w0, eta, w, s, A, tmp, th, mk = (x[:L] for x in (sq, w0, eta, w, s, A, tmp, th, mk))
        kk, bb = k[lo:hi], b[lo:hi]
        mm = m if ms else m[lo:hi]
        vv = v0 if v0s else v0[lo:hi]
        tc, e, xm, tm, FM, tM = (out[q][lo:hi] for q in out)
        np.multiply(kk, mm, out=sq); np.sqrt(sq, out=sq)          # sqrt(k m) = m w0
        np.divide(kk, mm, out=w0); np.sqrt(w0, out=w0)
        np.divide(bb, sq, out=eta); eta *= 0.5
        np.subtract(1.0, eta, out=w); np.add(1.0, eta, out=tmp); w *= tmp   # (1-eta)(1+eta): accurate near 1
        np.abs(w, out=s); np.sqrt(s, out=s)
        _A_block(eta, s, w, A, tmp, th, mk)
        np.divide(A, w0, out=tm)                                  # t_m
        np.multiply(tm, 2.0, out=tc)                              # t_c = 2 t_m
        np.multiply(eta, A, out=tmp); np.negative(tmp, out=tmp); np.exp(tmp, out=tmp)   # exp(-eta A)
        np.multiply(tmp, tmp, out=e)                              # e = exp(-2 eta A)
        _times_v0_over_w0(tmp, vv, w0, xm)                        # x_m
        # t_M: (3 theta - pi)/s for eta < 1/2, else 0
        np.multiply(th, 3.0, out=tmp); tmp -= PI; np.maximum(tmp, 0.0, out=tmp)
        np.divide(tmp, s, out=tmp, where=s != 0.0)
        if s.min() == 0.0:
            tmp[s == 0.0] = 0.0
        np.divide(tmp, w0, out=tM)
        # F_M = m v0 w0 max(exp(-eta w0 t_M), 2 eta)
        np.multiply(eta, tmp, out=tmp); np.negative(tmp, out=tmp); np.exp(tmp, out=tmp)
        np.multiply(eta, 2.0, out=A); np.maximum(tmp, A, out=tmp)
        np.multiply(tmp, sq, out=FM); FM *= vv


def maxwell_characteristics(k, b, m, v0, chunk=16384, out=None):
    """The six characteristics of Maxwell impacts (arguments as
    :func:`kelvin_voigt_characteristics`)."""
    n = k.size
    out = _outputs(n, out)
    if _accel.enabled(np.size(k), per_case=1e-7, per_call=1e-5):
        fused_into("maxwell", k, b, m, v0, out)
        return out
    C = min(chunk, n)
    sq, w0, z, w, s, A, tmp, th, sp, mk = (np.empty(C) for _ in range(10))
    v0s, ms = np.ndim(v0) == 0, np.ndim(m) == 0
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        for lo in range(0, n, C):
            hi = min(n, lo + C); L = hi - lo
            if L != C:
                sq, w0, z, w, s, A, tmp, th, sp, mk = (x[:L] for x in (sq, w0, z, w, s, A, tmp, th, sp, mk))
            kk, bb = k[lo:hi], b[lo:hi]
            mm = m if ms else m[lo:hi]
            vv = v0 if v0s else v0[lo:hi]
            tc, e, xm, tm, FM, tM = (out[q][lo:hi] for q in out)
            np.multiply(kk, mm, out=sq); np.sqrt(sq, out=sq)
            np.divide(kk, mm, out=w0); np.sqrt(w0, out=w0)
            np.divide(sq, bb, out=z); z *= 0.5                     # zeta
            np.subtract(1.0, z, out=w); np.add(1.0, z, out=tmp); w *= tmp
            np.abs(w, out=s); np.sqrt(s, out=s)
            _A_block(z, s, w, A, tmp, th, mk)
            # rebound only for zeta < 1: sp = sqrt(max(w, 0)); x/0 = inf
            np.maximum(w, 0.0, out=sp); np.sqrt(sp, out=sp)
            np.divide(PI, sp, out=tmp)                             # w0 t_c (inf if no rebound)
            np.divide(tmp, w0, out=tc)
            np.multiply(tmp, z, out=tmp); np.negative(tmp, out=tmp); np.exp(tmp, out=e)
            np.subtract(PI, th, out=tmp); np.divide(tmp, sp, out=tmp)   # w0 t_m = (pi - theta)/sp
            np.divide(tmp, w0, out=tm)
            np.multiply(tmp, z, out=tmp); np.negative(tmp, out=tmp); np.exp(tmp, out=tmp)
            np.multiply(z, 2.0, out=sp); sp += tmp; _times_v0_over_w0(sp, vv, w0, xm)
            np.divide(A, w0, out=tM)                               # t_M = A/w0
            np.multiply(z, A, out=tmp); np.negative(tmp, out=tmp); np.exp(tmp, out=tmp)
            np.multiply(tmp, sq, out=FM); FM *= vv
    return out


# ---------------------------------------------------------------------------
# one case of Python floats
# ---------------------------------------------------------------------------
def _A_scalar(eta, s, w, theta):
    """:func:`_A_block` for one case."""
    if s == 0.0:
        return 1.0
    if w >= 0.0:
        return theta / s
    return log1p((eta - 1.0) + s) / s


def _xv(x, v0, w0):
    """``x v0 / w0`` without the precision loss of a subnormal ``x v0`` (v0 =
    5e-324 m/s times x = 0.94 is 5e-324 again: x_m came out 6 % off, or 0):
    ``x (v0/w0)`` for v0 < 1 (where v0/w0 < 1e100 cannot overflow)."""
    return x * (v0 / w0) if v0 < 1.0 else x * v0 / w0


def _times_v0_over_w0(x, v0, w0, out):
    """:func:`_xv` of arrays (``v0`` an array or a float) into ``out``."""
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        np.copyto(out, np.where(np.asarray(v0) < 1.0, x * (v0 / w0), x * v0 / w0))


def kelvin_voigt_scalar(k, b, m, v0):
    """The six characteristics of one Kelvin-Voigt impact (floats), in the
    order of ``CHARACTERISTICS``: the operations of
    :func:`kelvin_voigt_characteristics` on Python floats.  An amplitude beyond
    the double range is ``inf`` (no exception); a division by zero (only for
    inputs that the rate checks of ``impact`` refuse) raises
    ``ZeroDivisionError``."""
    sq = sqrt(k * m)
    w0 = sqrt(k / m)
    eta = b / sq * 0.5
    w = (1.0 - eta) * (1.0 + eta)
    s = sqrt(abs(w))
    th = atan2(s, eta)
    A = _A_scalar(eta, s, w, th)
    tm = A / w0
    x = exp(-(eta * A))
    t = th * 3.0 - PI
    t = t / s if t > 0.0 and s != 0.0 else 0.0        # omega0 t_M
    y = exp(-(eta * t))
    e2 = eta * 2.0
    return (tm * 2.0, x * x, _xv(x, v0, w0), tm, (y if y >= e2 else e2) * sq * v0, t / w0)


def maxwell_scalar(k, b, m, v0):
    """The six characteristics of one Maxwell impact (floats): the
    operations of :func:`maxwell_characteristics` on Python floats (``inf``
    for the times of an impact without rebound, zeta >= 1)."""
    sq = sqrt(k * m)
    w0 = sqrt(k / m)
    z = sq / b * 0.5
    w = (1.0 - z) * (1.0 + z)
    s = sqrt(abs(w))
    th = atan2(s, z)
    A = _A_scalar(z, s, w, th)
    sp = sqrt(w) if w > 0.0 else 0.0
    if sp != 0.0:
        t = PI / sp                                       # omega0 t_c
        e = exp(-(t * z))
        t2 = (PI - th) / sp                               # omega0 t_m
        y = exp(-(t2 * z))
        tc, tm = t / w0, t2 / w0
    else:                                                 # no rebound (x/0 = inf)
        tc = tm = _INF
        e = y = 0.0
    return (tc, e, _xv(z * 2.0 + y, v0, w0), tm, exp(-(z * A)) * sq * v0, A / w0)


# ---------------------------------------------------------------------------
# compiled (numba, the optional extra ``fast``): one loop over the cases
# ---------------------------------------------------------------------------
@njit(error_model="numpy", inline="always")
def _ratio(eta):
    """w = 1 - eta^2 (factored), s = sqrt|w|, theta = atan2(s, eta) and the
    damped arctan ratio A (theta/s; log1p form where over-damped; 1 at eta = 1)."""
    w = (1.0 - eta) * (1.0 + eta)
    s = math.sqrt(abs(w))
    th = math.atan2(s, eta)
    if s == 0.0:
        A = 1.0
    elif w >= 0.0:
        A = th / s
    else:
        A = math.log1p((eta - 1.0) + s) / s
    return w, s, th, A


@njit(error_model="numpy", inline="always")
def _store(i, c, r, d, t_m, F, u, tc, e, xm, tm, FM, tM, rb, wr):
    """Case ``i``'s six values (and rebound flag if ``wr``) into the outputs;
    True if they pass the check of ``impact``."""
    tc[i] = c
    e[i] = r
    xm[i] = d
    tm[i] = t_m
    FM[i] = F
    tM[i] = u
    if wr:
        rb[i] = c < math.inf
    return (abs(r) <= _FMAX and abs(d) <= _FMAX and abs(F) <= _FMAX
            and c == c and t_m == t_m and u == u)


@njit(error_model="numpy")
def _kv_loop(k, b, m, sm, v0, sv, tc, e, xm, tm, FM, tM, rb, wr):
    """:func:`kelvin_voigt_scalar` case by case (the same operations; IEEE
    arithmetic, numba's default without fastmath, and the C library's atan2,
    exp, log1p).  ``m[i * sm]``, ``v0[i * sv]``; ``rb[i]`` = rebound if
    ``wr``.  Returns True if every value passes the check of ``impact`` (no
    NaN; restitution, x_m, F_M finite)."""
    ok = True
    for i in range(k.size):
        kk = k[i]
        mm = m[i * sm]
        vv = v0[i * sv]
        sq = math.sqrt(kk * mm)
        w0 = math.sqrt(kk / mm)
        eta = b[i] / sq * 0.5
        w, s, th, A = _ratio(eta)
        t_m = A / w0
        x = math.exp(-(eta * A))
        t = th * 3.0 - PI
        if t > 0.0 and s != 0.0:
            t = t / s
            y = math.exp(-(eta * t))
        else:
            t = 0.0
            y = 1.0                         # exp(-0.0), exactly
        e2 = eta * 2.0
        f = y if y >= e2 else e2
        c = t_m * 2.0
        r = x * x
        d = x * (vv / w0) if vv < 1.0 else x * vv / w0
        F = f * sq * vv
        u = t / w0
        if not _store(i, c, r, d, t_m, F, u, tc, e, xm, tm, FM, tM, rb, wr):
            ok = False
    return ok


@njit(error_model="numpy")
def _mx_loop(k, b, m, sm, v0, sv, tc, e, xm, tm, FM, tM, rb, wr):
    """:func:`maxwell_scalar` case by case (see :func:`_kv_loop`)."""
    ok = True
    for i in range(k.size):
        kk = k[i]
        mm = m[i * sm]
        vv = v0[i * sv]
        sq = math.sqrt(kk * mm)
        w0 = math.sqrt(kk / mm)
        z = sq / b[i] * 0.5
        w, s, th, A = _ratio(z)
        sp = math.sqrt(w) if w > 0.0 else 0.0
        if sp != 0.0:
            t = PI / sp
            r = math.exp(-(t * z))
            t2 = (PI - th) / sp
            y = math.exp(-(t2 * z))
            c = t / w0
            t_m = t2 / w0
        else:
            c = math.inf
            t_m = math.inf
            r = 0.0
            y = 0.0
        d = (z * 2.0 + y) * (vv / w0) if vv < 1.0 else (z * 2.0 + y) * vv / w0
        F = math.exp(-(z * A)) * sq * vv
        u = A / w0
        if not _store(i, c, r, d, t_m, F, u, tc, e, xm, tm, FM, tM, rb, wr):
            ok = False
    return ok


_NO_REBOUND = np.zeros(0, dtype=np.bool_)


def fused_into(kind, k, b, m, v0, out, rebound=None):
    """The fused closed form of ``kind`` (``"kelvin_voigt"`` or ``"maxwell"``)
    written into ``out`` (name -> contiguous float64 arrays of ``k.size``),
    and, with ``rebound`` (a bool array of that size), the rebound flags; by
    the compiled loop when the accelerator is on, else by the numpy blocks.
    ``m`` and ``v0``: arrays of ``k.size`` or floats.  Returns True if the
    values are proved to pass the result check of ``impact`` (the compiled
    loop checks each as it goes), False if that is not known (the caller
    checks them; ``rebound`` is then not written either)."""
    if not _accel.enabled(np.size(k), per_case=1e-7, per_call=1e-5):
        fn = kelvin_voigt_characteristics if kind == "kelvin_voigt" else maxwell_characteristics
        fn(k, b, m, v0, out=out)
        return False
    loop = _kv_loop if kind == "kelvin_voigt" else _mx_loop
    mm = np.ascontiguousarray(m, dtype=np.float64).reshape(-1)
    vv = np.ascontiguousarray(v0, dtype=np.float64).reshape(-1)
    wr = rebound is not None
    rb = rebound if wr else _NO_REBOUND
    return bool(loop(np.ascontiguousarray(k, dtype=np.float64),
                     np.ascontiguousarray(b, dtype=np.float64),
                     mm, int(mm.size > 1), vv, int(vv.size > 1),
                     *(out[q] for q in QUANTITIES), rb, wr))
