"""Powers and time scales of the non-linear laws, safe at the edges of the
double range (the helpers of :mod:`viscoimpact.solvers.ode`: products of
powers summed in logarithms where they over- or underflow, odd powers, the
first-order series terms and the laws' own time and length scales)."""

from __future__ import annotations

import math

import numpy as np


def _monomial(direct, *pairs):
    """``direct()`` -- a product of powers of positive numbers as the formula is
    written -- or, where that over- or underflows on the way (``K = 1e-300``
    gives ``m/K = 1e299`` and ``t**3.5 = 1e409`` although the result is
    moderate), the same product ``prod(b ** e for b, e in pairs)`` summed in
    logarithms (``inf`` or 0 only if the result itself is out of range)."""
    try:
        with np.errstate(all="raise"):
            r = float(direct())
        if math.isfinite(r) and r > 0.0:
            return r
    except (OverflowError, ZeroDivisionError, FloatingPointError, ValueError):
        pass
    try:
        s = math.fsum(e * math.log(b) for b, e in pairs)
    except (ValueError, OverflowError):          # a base <= 0 or not finite
        return math.nan
    return math.exp(s) if s < 709.78 else math.inf


def _power_term(t, tau, a):
    """``(t / tau) ** a`` for an array ``t``, without intermediate overflow."""
    with np.errstate(all="ignore"):
        return (np.asarray(t, float) / tau) ** a


def _spow(x, a):
    """Odd extension of ``x**a`` for a scalar, with ``x**0 == 1``."""
    if a == 0.0:
        return 1.0
    r = abs(x) ** a
    return r if x >= 0.0 else -r


def _spow_arr(x, a):
    if a == 0.0:
        return np.ones_like(x)
    return np.sign(x) * np.abs(x) ** a


def _is_int(a):
    return float(a).is_integer()


def _excess(u, a):
    r""":math:`(1+u)^a - 1 - a u`, accurate for small ``u``."""
    if abs(u) < 1e-2:
        s, term = 0.0, a * (a - 1.0) / 2.0 * u * u
        k = 2
        while k < 12:
            s += term
            term *= (a - k) / (k + 1) * u
            k += 1
        return s
    return max(1.0 + u, 0.0) ** a - 1.0 - a * u


def _spring_time(K, n, m, v0):
    """(m / (K v0^(n-1)))^(1/(n+1)) [s]: the time over which K x^n with x = v0 t
    changes the velocity by v0 (the series start is a small fraction of it)."""
    a = 1.0 / (n + 1.0)
    return _monomial(lambda: (m / (K * v0 ** (n - 1.0))) ** a, (m, a), (K, -a),
                     (v0, -(n - 1.0) * a))


def _damper_time(C, p, m, v0):
    """(m / (C v0^p))^(1/(p+1)) [s], the same for the damping term C x^p v."""
    a = 1.0 / (p + 1.0)
    return _monomial(lambda: (m / (C * v0 ** p)) ** a, (m, a), (C, -a), (v0, -p * a))


def _energy_scale(K, n, m, v0):
    """((n+1) m v0^2 / (2K))^(1/(n+1)) [m]: the penetration at which K x^n has
    absorbed the impact energy."""
    a = 1.0 / (n + 1.0)
    return _monomial(lambda: ((n + 1.0) * m * v0 * v0 / (2.0 * K)) ** a,
                     ((n + 1.0) / 2.0, a), (m, a), (v0, 2.0 * a), (K, -a))


def _series_terms(t, direct, a, v0, tau):
    """The velocity and penetration a term ``c x^(a-1)`` (x = v0 t) takes on
    [0, t] at first order: ``direct()`` (the products as written), or where
    they over- or underflow ``v0 (t/tau)^a / a`` and ``v0 t (t/tau)^a /
    (a (a+1))``, with ``tau`` the term's own time scale
    (:func:`_spring_time`, :func:`_damper_time`)."""
    with np.errstate(all="ignore"):
        dv, dx = direct()
    if not (np.all(np.isfinite(dv)) and np.all(np.isfinite(dx))) or \
            np.any((dv == 0) & (t > 0)):
        u = _power_term(t, tau, a)
        with np.errstate(all="ignore"):
            dv = v0 * u / a
            dx = v0 * t * u / (a * (a + 1.0))
    return dv, dx
