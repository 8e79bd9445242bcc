r"""Event-driven ODE solution of the impacts on non-linear layers.

The models of :mod:`viscoimpact.models.nonlinear` give their force law; here
each case becomes an ODE system in the state :math:`(x, \dot x, \dots)`
(:class:`PointSystem` for the point-wise laws :math:`F = K x^n + C x^p\dot x`,
:class:`QLVSystem` for quasi-linear viscoelasticity, with the elastic responses
:class:`PowerEl`, :class:`ExpEl`, :class:`CustomEl`), and :func:`integrate`
solves it.  A system provides ``rhs``, ``jac``, ``force``, ``dforce``, the
series start ``series``, the events ``separation_events`` and
``settle_events`` (the no-rebound test), ``limits``, ``describe`` and the
scales ``m``, ``v0``, ``t0``, ``nstate``, ``scale``, ``horizon``,
``horizon_factor``.

How each impact is solved
-------------------------
Event-driven integration (``scipy.integrate.solve_ivp``, DOP853,
``rtol = 1e-12``, absolute tolerances :math:`10^{-15}` times the natural scale
of each state), one case at a time:

* where the law is not smooth at :math:`x = 0` (non-integer exponents), the
  integration starts at a small :math:`t_0 > 0` from the first-order series
  solution, :math:`t_0` chosen so that the relative velocity change on
  :math:`[0, t_0]` is :math:`10^{-7}` (the neglected second-order terms are
  :math:`\sim 10^{-14}`); this also removes the trivial root :math:`F(0) = 0`;
* the end of contact is a terminal event: :math:`x = 0` (``"overlap"``) or
  :math:`F = 0` (``"force"``; for the point-wise laws the sign of
  :math:`F / x^{\min(n,p)}` is used so that the crossing is a true sign change);
* :math:`\dot x = 0` and :math:`\dot F = 0` (non-terminal) locate the maxima;
* *no rebound*: with gravity the motion may decay onto the static equilibrium
  :math:`x_s` (:math:`F(x_s) = mg`) without separating.  For the point-wise
  laws the mechanical energy :math:`E = \tfrac12 m\dot x^2 - mgx + \int_0^x Kx^n`
  never increases (:math:`\dot E = -C x^p \dot x^2`), so once :math:`E` is
  below its least value on the separation set (the line :math:`x = 0`, and for
  ``"force"`` the curve :math:`F = 0`) the impactor can never leave: this is
  a proof, not a time-out.  The integration stops when in addition :math:`E`
  is so close to its minimum that no later extremum can exceed the current
  ones by more than :math:`10^{-7}` relative.  For QLV (which has no such
  energy) the same criterion is applied to the free energy of the
  linearisation about the static equilibrium, i.e. the state must have
  converged to the (asymptotically stable) equilibrium within :math:`10^{-7}`.
  Once the state is deep in the well (energy below half its minimum; for QLV
  a tenth of the way to separation) the decay is integrated on, with the
  separation events still active, by DOP853 or, where the linearised modes at
  the equilibrium are stiff (decay rates more than :math:`10^3` apart: strong
  overdamping), by Radau with ``rtol = 1e-10`` and the exact Jacobian.
  ``duration = inf``, ``restitution = 0``; a supremum that is only approached
  as :math:`t\to\infty` (monotone creep onto :math:`x_s`, or :math:`F \to mg`)
  is reported with time ``inf``.
* Cases that neither separate nor provably settle (the impactor creeping
  asymptotically towards the separation point, e.g. ``"overlap"`` without
  gravity and a damping that dominates the spring near :math:`x = 0`; a QLV
  layer with :math:`g_\infty = 0`) raise :class:`RuntimeError`: after
  :math:`10^4` times the slowest time scale of the problem (:math:`10^2` for
  QLV with :math:`g_\infty = 0` under gravity), or when a "separation" is
  reached with a rebound velocity below :math:`10^{-9} v_0` (not resolved by
  the integration).  Solver failures raise :class:`RuntimeError` with the
  solver's message.
"""

from __future__ import annotations

import math
import time

import numpy as np
from scipy.integrate import quad, solve_ivp
from scipy.optimize import brentq, minimize_scalar

from ._powers import (_damper_time, _energy_scale, _excess, _is_int, _monomial,  # noqa: F401
                      _power_term, _series_terms, _spow, _spow_arr, _spring_time)

__all__ = ["PointSystem", "QLVSystem", "PowerEl", "ExpEl", "CustomEl", "integrate",
           "NonlinearImpactSolution"]

#: relative tolerance of every integration
RTOL = 1e-12
#: absolute tolerance, relative to the natural scale of each state
ATOL_SCALE = 1e-15
#: relative tolerance of the (stiff, Radau) integration of the decay onto the
#: static equilibrium of a non-rebounding impact
RTOL_SETTLE = 1e-10
#: ratio of the fastest to the slowest decay rate at the equilibrium above
#: which the settling is integrated with Radau
STIFF_RATIO = 1e3
#: relative velocity change allowed on the series start interval [0, t0]
SERIES_EPS = 1e-7
#: relative accuracy to which the maxima of a non-rebounding impact are final
SETTLE_TOL = 1e-7
#: the safety horizon (an error, never a verdict) in slowest time scales
HORIZON = 1e4
#: work bound of one integration (typical impacts need 1e3 ... 1e4, the most in
#: the test suite 1.7e4): beyond it the case is reported as outside the domain
#: (RuntimeError), never a hang
MAX_RHS_EVALS = 100_000
#: the same for a QLV layer without equilibrium modulus under gravity
HORIZON_FLUID = 1e2
#: smallest restitution a separation must have to count as resolved
E_RESOLVE = 1e-9

#: stand-in for x = 0 where a singular derivative x**(n-1) is evaluated
_TINY = 1e-300


def _series_start(m, v0, g, spring, damper=None, times=()):
    """Start time t0 [s] of the integration after the series solution on
    [0, t0]: the relative velocity change is ``SERIES_EPS`` for the first of
    the spring term ``spring = (K, n)`` (K x^n), the damping term ``damper =
    (C, p)`` (C x^p v), gravity ``g`` and the relaxation ``times`` [s]."""
    eps = SERIES_EPS
    K, n = spring
    a = 1.0 / (n + 1.0)
    cand = [_monomial(lambda: (eps * m / (K * v0 ** (n - 1.0))) ** a,
                      (eps, a), (m, a), (K, -a), (v0, -(n - 1.0) * a))]
    if damper is not None:
        C, p = damper
        b = 1.0 / (p + 1.0)
        cand.append(_monomial(lambda: (eps * m / (C * v0 ** p)) ** b,
                              (eps, b), (m, b), (C, -b), (v0, -p * b)))
    cand += [eps * t for t in times]
    if g > 0:
        cand.append(eps * v0 / g)
    return min(cand)


# ---------------------------------------------------------------------------
# the equations of one case
# ---------------------------------------------------------------------------
class PointSystem:
    """One case of :math:`m\\ddot x = mg - Kx^n - Cx^p\\dot x`."""

    def __init__(self, K, C, n, p, m, v0, g):
        self.K, self.C, self.n, self.p = K, C, n, p
        self.m, self.v0, self.g = m, v0, g
        self.nstate = 2
        self.X = _energy_scale(K, n, m, v0)
        self.T = self.X / v0
        self.tK = _spring_time(K, n, m, v0)
        self.tC = _damper_time(C, p, m, v0) if C > 0 else math.inf
        self.scale = np.array([self.X, v0])
        smooth = _is_int(n) and (C == 0.0 or _is_int(p))
        if smooth:
            self.t0 = 0.0
        else:
            self.t0 = _series_start(m, v0, g, (K, n), (C, p) if C > 0 else None)
        # static equilibrium (used by the no-rebound proof) and time scales
        if g > 0:
            self.xs = _monomial(lambda: (m * g / K) ** (1.0 / n), (m, 1.0 / n), (g, 1.0 / n),
                                (K, -1.0 / n))
        times = [self.T]
        if g > 0:
            times.append(math.sqrt(self.xs / g))
            if C > 0:
                cs, ks = C * self.xs ** p, n * K * self.xs ** (n - 1.0)
                times += [m / cs, cs / ks]     # damping time, overdamped creep time
        self.horizon_factor = HORIZON
        self.horizon = HORIZON * max(times)

    def describe(self):
        return (f"K={self.K:.6g}, C={self.C:.6g}, n={self.n:.6g}, p={self.p:.6g}, "
                f"m={self.m:.6g}, v0={self.v0:.6g}, g={self.g:.6g}")

    # -- law -------------------------------------------------------------------
    def rhs(self, t, y):
        x, v = y[0], y[1]
        F = self.K * _spow(x, self.n)
        if self.C:
            F += self.C * _spow(x, self.p) * v
        return [v, self.g - F / self.m]

    def jac(self, t, y):
        x, v = y[0], y[1]
        xe = max(abs(x), _TINY)
        n, p, K, C, m = self.n, self.p, self.K, self.C, self.m
        fx = n * K * xe ** (n - 1.0)
        fv = 0.0
        if C:
            fv = C * _spow(x, p)
            if p:
                fx += p * C * xe ** (p - 1.0) * v
        return np.array([[0.0, 1.0], [-fx / m, -fv / m]])

    def force(self, Y):
        x, v = Y[0], Y[1]
        F = self.K * _spow_arr(x, self.n)
        if self.C:
            F = F + self.C * _spow_arr(x, self.p) * v
        return F

    def dforce(self, t, y):
        x, v = y[0], y[1]
        xe = max(x, _TINY)
        n, p, K, C = self.n, self.p, self.K, self.C
        F = K * xe ** n + C * xe ** p * v
        a = self.g - F / self.m
        fx = n * K * xe ** (n - 1.0)
        if C and p:
            fx += p * C * xe ** (p - 1.0) * v
        return fx * v + C * xe ** p * a

    def series(self, t):
        """First-order series on [0, t0] (columns of states)."""
        t = np.asarray(t, float)
        K, C, n, p, m, v0, g = self.K, self.C, self.n, self.p, self.m, self.v0, self.g
        sv, sx = _series_terms(t, lambda: (K * v0 ** n * t ** (n + 1) / (m * (n + 1)),
                                           K * v0 ** n * t ** (n + 2) / (m * (n + 1) * (n + 2))),
                               n + 1.0, v0, self.tK)
        dv = g * t - sv
        dx = 0.5 * g * t * t - sx
        if C:
            cv, cx = _series_terms(
                t, lambda: (C * v0 ** (p + 1) * t ** (p + 1) / (m * (p + 1)),
                            C * v0 ** (p + 1) * t ** (p + 2) / (m * (p + 1) * (p + 2))),
                p + 1.0, v0, self.tC)
            dv = dv - cv
            dx = dx - cx
        return np.array([v0 * t + dx, v0 + dv])

    # -- events ----------------------------------------------------------------
    def separation_events(self, separation):
        def gap(t, y):
            return y[0]
        evs = [gap]
        if separation == "force" and self.C > 0:
            n, p, K, C = self.n, self.p, self.K, self.C
            q = min(n, p)

            def reduced_force(t, y):
                # F / x^q: changes sign exactly where F does for x > 0
                xe = max(y[0], 0.0)
                a = K * xe ** (n - q) if n > q else K
                b = C * xe ** (p - q) if p > q else C
                return a + b * y[1]
            evs.append(reduced_force)
        return evs

    def settle_events(self, separation, E0):
        """``(switch, settled)`` functions of the state, or None.

        ``switch(y) <= 0``: the energy is below half its minimum (so far below
        that of the line x = 0); the motion is now a decay into the well and
        the integrator switches to Radau (overdamped decays are stiff); the
        separation events stay active.  ``settled(y) <= 0`` proves that the
        impactor never separates (the energy is below its least value on the
        separation set, with a margin of half the gap) and that no later
        extremum of x or F exceeds the limit by more than ``SETTLE_TOL``
        relative.  Only for g > 0 and C > 0.
        """
        if not (self.g > 0 and self.C > 0):
            return None
        K, C, n, p, m, g = self.K, self.C, self.n, self.p, self.m, self.g
        xs = self.xs
        Emin = -m * g * xs * n / (n + 1.0)
        # least energy on the separation set: x = 0 (E = m v^2/2 >= 0) and, for
        # "force", the curve K x^n + C x^p v = 0, where E = phi(x)
        Ecrit = 0.0
        if separation == "force":
            x0 = ((n + 1.0) * m * g / K) ** (1.0 / n)     # phi >= 0 beyond x0

            def phi(x):
                return 0.5 * m * (K / C) ** 2 * x ** (2 * (n - p)) - m * g * x \
                    + K * x ** (n + 1) / (n + 1)
            grid = x0 * np.concatenate([np.geomspace(1e-12, 1e-2, 400),
                                        np.linspace(1e-2, 1.0, 2000)])
            # a case beyond the double range overflows here (x0 = 1e200 m):
            # no warning may escape; the non-finite energy leaves the proof
            # unavailable below, and the range check of the case names it
            with np.errstate(all="ignore"):
                vals = phi(grid)
                j = int(np.nanargmin(vals)) if np.isfinite(vals).any() else 0
                lo, hi = grid[max(j - 1, 0)], grid[min(j + 1, grid.size - 1)]
                res = minimize_scalar(phi, bounds=(lo, hi), method="bounded",
                                      options={"xatol": 1e-14 * x0})
            Ecrit = min(0.0, float(vals[j]), float(res.fun))
            if not math.isfinite(Ecrit):
                return None                # no proof available
        gap = Ecrit - Emin
        if gap <= 1e-9 * (abs(E0) + abs(Emin)):
            return None                    # degenerate: no proof available
        ks = n * K * xs ** (n - 1.0)
        cs = C * xs ** p
        tol = SETTLE_TOL
        eps = min(0.5 * gap, 0.5 * ks * (tol * xs) ** 2,
                  (tol * m * g) ** 2 / (2.0 * (math.sqrt(ks) + cs / math.sqrt(m)) ** 2))
        Ks = K * xs ** (n + 1.0) / (n + 1.0)

        def excess_energy(y):              # E - E_min, without cancellation
            u = y[0] / xs - 1.0
            return 0.5 * m * y[1] ** 2 + Ks * _excess(u, n + 1.0)
        self.tail = np.array([xs, 0.0])
        return (lambda t, y: excess_energy(y) - 0.5 * abs(Emin),
                lambda t, y: excess_energy(y) - eps)

    def limits(self):
        return self.xs, self.m * self.g


class PowerEl:
    def __init__(self, A, n):
        self.A, self.n = A, n
        self.smooth = _is_int(n)

    def f(self, x):
        return self.A * _spow(x, self.n)

    def f_arr(self, x):
        return self.A * _spow_arr(x, self.n)

    def df(self, x):
        return self.n * self.A * max(x, _TINY) ** (self.n - 1.0)

    def inverse(self, F):
        a = 1.0 / self.n
        return _monomial(lambda: (F / self.A) ** a, (F, a), (self.A, -a))

    def energy_scale(self, m, v0):
        return _energy_scale(self.A, self.n, m, v0)

    def describe(self):
        return f"A={self.A:.6g}, n={self.n:.6g}"


class ExpEl:
    def __init__(self, A, B):
        self.A, self.B = A, B
        self.smooth = True

    def f(self, x):
        return self.A * math.expm1(self.B * x)

    def f_arr(self, x):
        return self.A * np.expm1(self.B * x)

    def df(self, x):
        return self.A * self.B * math.exp(self.B * x)

    def inverse(self, F):
        return math.log1p(F / self.A) / self.B

    def energy_scale(self, m, v0):
        # (A/B)(e^y - 1 - y) = m v0^2 / 2 with y = B X
        r = m * v0 * v0 * self.B / (2.0 * self.A)
        hi = min(math.sqrt(2.0 * r), 2.0 * math.log1p(r) + 2.0)
        y = brentq(lambda y: math.expm1(y) - y - r, 0.0, hi, xtol=1e-300, rtol=1e-13)
        return y / self.B

    def describe(self):
        return f"A={self.A:.6g}, B={self.B:.6g}"


class QLVSystem:
    """One case of the QLV impact in the state (x, v, z_1..z_n)."""

    def __init__(self, el, ginf, gi, ti, m, v0, g):
        self.el, self.ginf = el, ginf
        self.gi, self.ti = list(gi), list(ti)
        self.m, self.v0, self.g = m, v0, g
        nb = len(gi)
        self.nstate = 2 + nb
        self.X = el.energy_scale(m, v0)
        self.T = self.X / v0
        Fs = el.f(self.X)
        self.scale = np.array([self.X, v0] + [Fs] * nb)
        if el.smooth:
            self.t0 = 0.0
        else:
            self.t0 = _series_start(m, v0, g, (el.A, el.n), times=ti)
        times = [self.T] + list(ti)
        self.xs = None
        factor = HORIZON
        if g > 0 and ginf > 0:
            self.xs = el.inverse(m * g / ginf)
            times.append(math.sqrt(self.xs / g))
        elif g > 0:
            # no equilibrium: the layer flows under the weight and the (stiffening)
            # creep is expensive to follow; give up much earlier
            factor = HORIZON_FLUID
        self.horizon_factor = factor
        self.horizon = factor * max(times)

    def describe(self):
        return (f"{self.el.describe()}, g_inf={self.ginf:.6g}, g={self.gi}, tau={self.ti}, "
                f"m={self.m:.6g}, v0={self.v0:.6g}, g={self.g:.6g}")

    def rhs(self, t, y):
        x, v = y[0], y[1]
        fe = self.el.f(x)
        F = self.ginf * fe
        out = [v, 0.0]
        for j, (gj, tj) in enumerate(zip(self.gi, self.ti)):
            z = y[2 + j]
            F += gj * (fe - z)
            out.append((fe - z) / tj)
        out[1] = self.g - F / self.m
        return out

    def jac(self, t, y):
        x = y[0]
        d = self.el.df(abs(x))
        nb = len(self.gi)
        J = np.zeros((2 + nb, 2 + nb))
        J[0, 1] = 1.0
        J[1, 0] = -(self.ginf + sum(self.gi)) * d / self.m
        for j, (gj, tj) in enumerate(zip(self.gi, self.ti)):
            J[1, 2 + j] = gj / self.m
            J[2 + j, 0] = d / tj
            J[2 + j, 2 + j] = -1.0 / tj
        return J

    def force(self, Y):
        fe = self.el.f_arr(Y[0])
        F = self.ginf * fe
        for j, gj in enumerate(self.gi):
            F = F + gj * (fe - Y[2 + j])
        return F

    def dforce(self, t, y):
        x, v = y[0], y[1]
        fe = self.el.f(x)
        G0 = self.ginf + sum(self.gi)
        out = G0 * self.el.df(x) * v
        for j, (gj, tj) in enumerate(zip(self.gi, self.ti)):
            out -= gj * (fe - y[2 + j]) / tj
        return out

    def series(self, t):
        t = np.asarray(t, float)
        el, m, v0, g = self.el, self.m, self.v0, self.g
        n, A = el.n, el.A
        # I1 = int_0^t F_e(v0 s) ds = A v0^n t^(n+1)/(n+1), I2 = int_0^t I1; as
        # the velocity and penetration they take (I1/m, I2/m), scaled where the
        # products over- or underflow
        dv, dx = _series_terms(t, lambda: (A * v0 ** n * t ** (n + 1) / (n + 1) / m,
                                           A * v0 ** n * t ** (n + 2) / ((n + 1) * (n + 2)) / m),
                               n + 1.0, v0, _spring_time(A, n, m, v0))
        rows = [v0 * t + 0.5 * g * t * t - dx, v0 + g * t - dv]
        with np.errstate(all="ignore"):
            I1 = A * v0 ** n * t ** (n + 1) / (n + 1)
            if not np.all(np.isfinite(I1)):
                I1 = m * dv
            rows += [I1 / tj for tj in self.ti]
        return np.array(rows)

    def separation_events(self, separation):
        def gap(t, y):
            return y[0]
        if separation == "overlap":
            return [gap]

        def force_zero(t, y):
            return self.force(np.asarray(y, float).reshape(-1, 1))[0]
        return [force_zero]

    def settle_events(self, separation, E0):
        """``(trap, settled)`` from the free energy of the linearisation about
        the static equilibrium (g > 0, g_inf > 0), or None.

        ``switch``: the deviation is a tenth of the distance to separation
        (there the integrator switches to Radau; it is not a verdict, the
        separation events stay active).  ``settled``: converged to the
        asymptotically stable equilibrium within ``SETTLE_TOL``.
        """
        if self.xs is None:
            return None
        m, g, xs = self.m, self.g, self.xs
        fs = self.el.f(xs)
        ke = self.el.df(xs)
        tol = SETTLE_TOL
        eps = min(0.5 * ke * self.ginf * (tol * xs) ** 2, (tol * m * g) ** 2 / (2.0 * ke))
        Lsep = min((m * g) ** 2 / (2.0 * ke), 0.5 * ke * self.ginf * xs * xs)
        ginf, gi = self.ginf, self.gi

        def lyapunov(y):
            dx = y[0] - xs
            L = 0.5 * m * y[1] ** 2 + 0.5 * ke * ginf * dx * dx
            for j, gj in enumerate(gi):
                h = ke * dx - (y[2 + j] - fs)
                L += 0.5 * gj * h * h / ke
            return L
        self.tail = np.array([xs, 0.0] + [fs] * len(gi))
        return (lambda t, y: lyapunov(y) - 0.01 * Lsep,
                lambda t, y: lyapunov(y) - eps)

    def limits(self):
        return self.xs, self.m * self.g


class CustomEl:
    """A user's elastic response (:class:`~viscoimpact.models.nonlinear.CustomElastic`)
    under its time budget: the clock starts with the case, and every call of
    ``f``/``df`` first checks it (a RuntimeError past the budget)."""
    smooth = True

    def __init__(self, el):
        self.el = el
        self.budget = float(getattr(el, "time_budget", 60.0))
        self.start = time.monotonic()
        self.calls = 0

    def _tick(self):
        self.calls += 1
        spent = time.monotonic() - self.start
        if spent > self.budget:
            raise RuntimeError(
                f"CustomElastic {self.el.name!r}: stopped after {spent:.3g} s, its time "
                f"budget (time_budget={self.budget:g} s): {self.calls - 1} calls of f, "
                f"{spent / max(self.calls - 1, 1) * 1e3:.3g} ms a call, where one impact "
                f"needs 1e3 to 1e5 calls; make f faster (vectorised numpy) or give a "
                f"larger time_budget")

    def f(self, x):
        self._tick()
        return float(self.el(np.array([max(x, 0.0)]))[0])

    def f_arr(self, x):
        self._tick()
        return self.el(np.maximum(np.asarray(x, float), 0.0))

    def df(self, x):
        if self.el._df is not None:
            self._tick()
            return float(np.asarray(self.el._df(np.array([x])), float)[0])
        h = 1e-4 * max(abs(x), 1e-6 * self.el.x_max)
        xs = max(x, 2 * h)
        v = self.f_arr(np.array([xs - 2 * h, xs - h, xs + h, xs + 2 * h]))
        return float((v[0] - 8 * v[1] + 8 * v[2] - v[3]) / (12 * h))

    def inverse(self, F):
        hi = self.el.x_max
        while self.f(hi) < F:
            hi *= 2.0
            if hi > 1e6 * self.el.x_max:
                raise ValueError(f"the elastic response never reaches {F:.6g} N")
        return brentq(lambda x: self.f(x) - F, 0.0, hi, xtol=1e-300, rtol=1e-14)

    def energy_scale(self, m, v0):
        E = 0.5 * m * v0 * v0

        def work(X):
            return quad(self.f, 0.0, X, epsabs=0.0, epsrel=1e-12, limit=200)[0] - E
        hi = self.el.x_max
        while work(hi) < 0:
            hi *= 2.0
            if hi > 1e6 * self.el.x_max:
                raise ValueError("the elastic response cannot absorb the impact energy")
        return brentq(work, 0.0, hi, xtol=1e-300, rtol=1e-12)

    def describe(self):
        return self.el.name


# ---------------------------------------------------------------------------
# the integration
# ---------------------------------------------------------------------------
def _event(fun, terminal, direction):
    fun.terminal = terminal
    fun.direction = direction
    return fun


class _Case:
    """Contact-phase history of one case."""

    def __init__(self, system, t0, y0, segments, t_end, tail):
        self.system, self.t0, self.y0 = system, t0, y0
        self.segments, self.t_end, self.tail = segments, t_end, tail

    def ode(self, t):
        """Integrated state at times ``t`` (1-D, within ``[t0, t_end]``)."""
        t = np.asarray(t, float)
        out = np.empty((self.system.nstate, t.size))
        for k, (ta, tb, sol) in enumerate(self.segments):
            sel = (t <= tb) if k == 0 else (t > ta)
            if sel.any():
                out[:, sel] = sol(t[sel])
        return out

    def state(self, t):
        t = np.asarray(t, float)
        out = np.empty((self.system.nstate, t.size))
        lo = t < self.t0
        hi = t > self.t_end
        mid = ~lo & ~hi
        if lo.any():
            out[:, lo] = self.system.series(t[lo])
        if mid.any():
            out[:, mid] = self.ode(t[mid])
        if hi.any():
            out[:, hi] = (self.tail if self.tail is not None
                          else self.ode(np.array([self.t_end]))[:, 0])[:, None]
        return out

    def history(self, t, which):
        Y = self.state(t)
        if which == "x":
            return Y[0]
        if which == "v":
            return Y[1]
        if which == "F":
            return self.system.force(Y)
        raise ValueError(f"which must be 'x', 'v' or 'F', got {which!r}")


class NonlinearImpactSolution:
    """Dense contact-phase histories of numerically solved impacts.

    ``history(t, which)``: ``t`` of shape (N, M), ``which`` in
    ``{"x", "v", "F"}``; returns (N, M).  Before the integration start
    :math:`t_0` the series solution is used; after a separation the value at
    :math:`t_c` (the caller adds free flight); after a proven no-rebound
    settling the static equilibrium (reached to ``SETTLE_TOL``).
    """

    def __init__(self, cases):
        self.cases = cases

    @property
    def N(self):
        return len(self.cases)

    def history(self, t, which):
        t = np.asarray(t, float)
        t = np.broadcast_to(t, (self.N, t.shape[-1]))
        return np.stack([c.history(t[i], which) for i, c in enumerate(self.cases)])


class _WorkExceeded(Exception):
    pass


class _InSeconds:
    """A dense output in the scaled time s = t / unit, called with t [s]."""

    def __init__(self, sol, unit):
        self.sol, self.unit = sol, unit

    def __call__(self, t):
        return self.sol(np.asarray(t, float) / self.unit)


def _scaled_event(fun, unit):
    def event(s, y):
        return fun(unit * s, y)
    event.terminal = getattr(fun, "terminal", False)
    event.direction = getattr(fun, "direction", 0)
    return event


def _run(system, method, t_span, y0, events, rtol=RTOL):
    """solve_ivp in the time unit ``system.T`` (t = T s): its event location
    has an absolute tolerance of 4 eps in the time variable, which in seconds
    was a relative error of 5e-5 in the duration of a contact of 1e-20 s
    (Hertz K = 1e50 N/m^1.5); in units of T it is relative at every scale.
    The result is returned in seconds."""
    unit = float(system.T)
    calls = [0]

    def rhs(s, y):
        calls[0] += 1
        if calls[0] > MAX_RHS_EVALS:
            raise _WorkExceeded
        return unit * np.asarray(system.rhs(unit * s, y), float)
    kw = {} if method == "DOP853" else {"jac": lambda s, y: unit * system.jac(unit * s, y)}
    try:
        # a state that leaves the double range overflows in the force law and in
        # scipy's steps (warnings that escaped before the RuntimeError below); it
        # is an error, raised after the integration, never a warning
        with np.errstate(all="ignore"):
            sol = solve_ivp(rhs, (t_span[0] / unit, t_span[1] / unit), y0, method=method,
                            rtol=rtol, atol=ATOL_SCALE * system.scale * (rtol / RTOL),
                            dense_output=True, events=[_scaled_event(e, unit) for e in events],
                            **kw)
    except _WorkExceeded:
        raise RuntimeError(
            f"the contact neither ended nor settled within {MAX_RHS_EVALS} evaluations of "
            f"the equations of motion ({method}); the time scales of this case are too far "
            f"apart (e.g. a nearly vanishing stiffness under a large damping), outside the "
            f"supported domain") from None
    if sol.status == -1:
        raise RuntimeError(f"solve_ivp ({method}) failed: {sol.message}")
    if not np.all(np.isfinite(sol.y)):
        raise RuntimeError(
            f"the state of the impact left the floating-point range during the integration "
            f"({method}); the time scales of this case are outside the supported domain")
    sol.t = sol.t * unit                        # back in seconds
    sol.t_events = [te * unit for te in sol.t_events]
    sol.sol = _InSeconds(sol.sol, unit)
    return sol


def out_of_range(what):
    """The ValueError of a case whose scales leave the double-precision range."""
    return ValueError(
        f"outside the supported range of the numerical solver: {what}. It integrates in "
        f"SI units and needs the penetration scale X (where the spring has absorbed the "
        f"impact energy), the time scale T = X/v0, the start state and the forces finite "
        f"and non-zero in double precision (|x| <= 1.8e308); rescale the inputs, e.g. "
        f"use other units")


def check_scales(system, y0):
    """Raise :func:`out_of_range` unless the scales of ``system`` and its start
    state ``y0`` are usable (finite, the scales > 0): ``Hertz(K=1e-300)`` gave
    scipy's "All components of the initial state `y0` must be finite"."""
    bad = [f"{name} = {val:.3g}" for name, val in
           (("X", system.X), ("T", system.T), ("the horizon", system.horizon),
            ("the series start t0", system.t0 if system.t0 > 0 else 1.0))
           if not (math.isfinite(val) and val > 0)]
    scale = np.asarray(system.scale, float)
    if not bad and not (np.all(np.isfinite(scale)) and np.all(scale > 0)):
        bad.append(f"the state scales {scale.tolist()}")
    if not bad:
        with np.errstate(all="ignore"):
            f0 = np.asarray(system.rhs(system.t0, y0), float)
        if not np.all(np.isfinite(y0)):
            bad.append(f"the start state {np.asarray(y0).tolist()} at t0 = {system.t0:.3g} s")
        elif not np.all(np.isfinite(f0)):
            bad.append(f"the equations of motion at the start ({f0.tolist()})")
    if bad:
        raise out_of_range(", ".join(bad))


def integrate(system, separation):
    """Integrate one case; returns (characteristics, _Case).

    DOP853 until separation or, with gravity, until the state has fallen deep
    into the well of the static equilibrium; from there (where overdamped
    decays are stiff) Radau until the state has settled, which proves that it
    never separates (or until it separates after all).
    """
    m, v0 = system.m, system.v0
    t0 = system.t0
    with np.errstate(all="ignore"):
        y0 = system.series(np.array([t0]))[:, 0] if t0 > 0 else \
            np.array([0.0, v0] + [0.0] * (system.nstate - 2))
    check_scales(system, y0)
    E0 = 0.5 * m * v0 * v0
    sep = [_event(f, True, -1) for f in system.separation_events(separation)]
    vmax = _event(lambda t, y: y[1], False, -1)
    fmax = _event(lambda t, y: system.dforce(t, y), False, -1)
    nsep = len(sep)
    system.tail = None
    st = system.settle_events(separation, E0)
    t_bound = t0 + system.horizon
    events = sep + [vmax, fmax]
    if st is not None:
        events.append(_event(st[0], True, -1))
    sol = _run(system, "DOP853", (t0, t_bound), y0, events)
    segments = [sol]
    results = [sol]
    trapped = st is not None and sol.status == 1 and sol.t_events[-1].size > 0 \
        and sol.t_events[-1][-1] == sol.t[-1]
    if trapped:
        events = sep + [vmax, fmax, _event(st[1], True, -1)]
        # the decay onto equilibrium: stiff when the linearised modes there
        # have widely different rates (strong overdamping)
        lam = np.linalg.eigvals(system.jac(0.0, system.tail))
        stiff = np.max(np.abs(lam)) > STIFF_RATIO * np.min(np.abs(lam.real))
        method, rtol = ("Radau", RTOL_SETTLE) if stiff else ("DOP853", RTOL)
        sol2 = _run(system, method, (float(sol.t[-1]), t_bound), sol.y[:, -1], events,
                    rtol=rtol)
        segments.append(sol2)
        results.append(sol2)
    last = results[-1]
    if last.status == 0:
        raise RuntimeError(
            f"could not decide whether the impactor separates: no separation and no "
            f"settling onto a static equilibrium by t = {t_bound:.6g} s "
            f"({system.horizon_factor:g} times the slowest time scale of the problem). "
            f"This happens when the motion creeps asymptotically towards the "
            f"separation point (e.g. separation='overlap' without gravity and a "
            f"damping coefficient that vanishes at x = 0) or when the layer has no "
            f"equilibrium stiffness (QLV with g_inf = 0)")
    t_end = float(last.t[-1])
    y_end = last.y[:, -1]
    rebound = any(te.size and te[-1] == t_end for te in last.t_events[:nsep])
    if not rebound and not trapped:   # pragma: no cover - defensive
        raise RuntimeError(f"integration stopped without a separation event: {last.message}")
    F = system.force
    # candidates for the maxima: (value, time)
    y_at0 = np.array([0.0, v0] + [0.0] * (system.nstate - 2))
    xc = [(0.0, 0.0)]
    Fc = [(float(F(y_at0[:, None])[0]), 0.0), (float(F(y0[:, None])[0]), t0)]
    for r in results:
        te, ye = r.t_events[nsep], r.y_events[nsep]
        xc += [(float(y[0]), float(t)) for t, y in zip(te, ye) if t < t_end]
        te, ye = r.t_events[nsep + 1], r.y_events[nsep + 1]
        Fc += [(float(F(y[:, None])[0]), float(t)) for t, y in zip(te, ye) if t < t_end]
    if rebound:
        tc = t_end
        e = -float(y_end[1]) / v0
        if not e > E_RESOLVE:
            raise RuntimeError(
                f"the impactor reaches the separation point at t = {tc:.6g} s with a "
                f"rebound velocity of {e:.3g} v0, below the resolution of the "
                f"integration ({E_RESOLVE:g} v0): it approaches the separation point "
                f"asymptotically (e.g. separation='overlap' without gravity and a "
                f"damping that dominates the spring near x = 0) and whether it "
                f"separates is not decided")
        xc.append((float(y_end[0]), tc))
        Fc.append((float(F(y_end[:, None])[0]), tc))
        tail = None
    else:
        tc, e = math.inf, 0.0
        xs, Fs = system.limits()
        xc.append((xs, math.inf))
        Fc.append((Fs, math.inf))
        tail = system.tail
    xm, tm = max(xc, key=lambda c: (c[0], -c[1]))
    FM, tM = max(Fc, key=lambda c: (c[0], -c[1]))
    ch = dict(duration=tc, restitution=e, max_displacement=xm,
              time_of_max_displacement=tm, max_force=FM, time_of_max_force=tM)
    return ch, _Case(system, t0, y0, [(float(r.t[0]), float(r.t[-1]), r.sol)
                                      for r in segments], t_end, tail)
