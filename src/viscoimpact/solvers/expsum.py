r"""Exponential sums: the exact time-domain form of every linear impact.

A linear viscoelastic impact (any Prony model, with or without gravity) has a
rational Laplace transform, so each of its histories is

.. math::

   y(t) = c_0 + c_1 t + \sum_j a_j e^{\mu_j t}
          + \sum_k e^{-\beta_k t}\bigl[P_k\,\tilde C_k(t) + Q_k\,\tilde S_k(t)\bigr],

with real coefficients.  The *pair* terms belong to real quadratic factors
:math:`s^2 + 2\beta_k s + \beta_k^2 + \omega_k^2` of the characteristic
polynomial and use the basis

.. math::

   \tilde C(t) = \cos(\omega t),\quad \tilde S(t) = \frac{\sin \omega t}{\omega}
   \quad(\omega^2 \ge 0),\qquad
   \tilde C(t) = \cosh(w t),\quad \tilde S(t) = \frac{\sinh w t}{w}
   \quad(\omega^2 = -w^2 < 0).

Both are entire functions of :math:`\omega^2`, so the representation stays
accurate through critical damping, where a pair of roots merges (the
Kelvin--Voigt :math:`\eta = 1`, the Maxwell :math:`\zeta = 1`, the standard
solid's :math:`D = 0`).  A naive modal sum over the individual roots loses all
accuracy there.

Every array has a leading axis of cases (length ``N``); times have shape
``(N, M)`` (or ``(N,)``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["ExpSum"]

#: relative depth of a dip below zero that is round-off (a touch), as in
#: :mod:`viscoimpact.solvers.events` (64 eps)
_TOUCH = 64 * np.finfo(float).eps


def _pair_basis(beta, w2, t):
    """Return ``exp(-beta t) * C~(t)`` and ``exp(-beta t) * S~(t)``, stably."""
    under = w2 >= 0.0
    all_under = bool(under.all())
    all_over = not all_under and not bool(under.any())
    if not all_over:
        om = np.sqrt(np.maximum(w2, 0.0))
        e = np.exp(-beta * t)
        wt = om * t
        c_u = e * np.cos(wt)
        # t * sinc: sin(wt)/w, with the limit t at w = 0
        with np.errstate(invalid="ignore", divide="ignore"):
            s_u = np.where(wt != 0, e * np.sin(wt) / np.where(om != 0, om, 1.0), e * t)
        if all_under:
            return c_u, s_u
    om = np.sqrt(np.maximum(-w2, 0.0))
    u = om * t
    small = u < 1.0
    g = np.exp((om - beta) * t)
    em = np.exp(-2.0 * u)
    c_o = g * 0.5 * (1.0 + em)
    s_o = g * 0.5 * (1.0 - em) / np.where(om > 0, om, 1.0)   # used where u >= 1 only
    if small.any():
        e2 = np.exp(-beta * t)
        um = np.minimum(u, 1.0)
        with np.errstate(invalid="ignore", divide="ignore"):
            shc = np.where(um > 0, np.sinh(um) / np.where(um > 0, um, 1.0), 1.0)
        c_o = np.where(small, e2 * np.cosh(um), c_o)
        s_o = np.where(small, e2 * t * shc, s_o)
    if all_over:
        return c_o, s_o
    return np.where(under, c_u, c_o), np.where(under, s_u, s_o)


@dataclass
class ExpSum:
    r"""Exact exponential-sum history of ``N`` impacts (see module docstring).

    Attributes
    ----------
    c0, c1 : ndarray, shape (N,)
        Constant and linear (creep) part.
    mu, a : ndarray, shape (N, L)
        Real exponents and their coefficients.
    beta, w2, P, Q : ndarray, shape (N, K)
        Pair terms: decay rate, :math:`\omega^2` (negative when overdamped)
        and coefficients.
    """

    c0: np.ndarray
    c1: np.ndarray
    mu: np.ndarray
    a: np.ndarray
    beta: np.ndarray
    w2: np.ndarray
    P: np.ndarray
    Q: np.ndarray

    @property
    def n(self):
        return self.c0.shape[0]

    def basis(self, t):
        """The time functions of every term at times ``t`` (N, M): shared by all
        ExpSums with the same exponents (a history and its derivatives)."""
        t = np.asarray(t, dtype=float)
        tt = t[:, None, :]
        E = np.exp(self.mu[:, :, None] * tt) if self.mu.shape[1] else None
        CS = (_pair_basis(self.beta[:, :, None], self.w2[:, :, None], tt)
              if self.beta.shape[1] else None)
        return t, E, CS

    def combine(self, basis):
        """Evaluate from a :meth:`basis` computed for the same exponents."""
        t, E, CS = basis
        out = self.c0[:, None] + self.c1[:, None] * t
        if E is not None:
            out = out + np.einsum("nl,nlm->nm", self.a, E)
        if CS is not None:
            out = out + np.einsum("nk,nkm->nm", self.P, CS[0]) + \
                np.einsum("nk,nkm->nm", self.Q, CS[1])
        return out

    def __call__(self, t):
        """Evaluate at times ``t`` of shape ``(N,)`` or ``(N, M)``."""
        t = np.asarray(t, dtype=float)
        squeeze = t.ndim == 1
        if squeeze:
            t = t[:, None]
        out = self.combine(self.basis(t))
        return out[:, 0] if squeeze else out

    def derivative(self, order=1):
        """The exact derivative of the given order, as another :class:`ExpSum`."""
        s = self
        for _ in range(order):
            s = ExpSum(s.c1, np.zeros_like(s.c1), s.mu, s.a * s.mu, s.beta, s.w2,
                       -s.beta * s.P + s.Q, -s.w2 * s.P - s.beta * s.Q)
        return s

    def scale(self, factor, offset=0.0):
        """Return ``factor * y + offset`` (``factor``, ``offset`` of shape (N,))."""
        f = np.asarray(factor, dtype=float) * np.ones(self.n)
        fc = f[:, None]
        return ExpSum(f * self.c0 + offset, f * self.c1, self.mu, self.a * fc,
                      self.beta, self.w2, self.P * fc, self.Q * fc)

    def rescaled(self, et, ey):
        r"""The history :math:`2^{e_y}\,y(t/2^{e_t})` (integer exponents of shape
        (N,)): an ExpSum in time units :math:`2^{e_t}` and amplitude units
        :math:`2^{e_y}` converted exactly (powers of two); a coefficient beyond
        the double range becomes ``inf``."""
        et = np.asarray(et) * np.ones(self.n, dtype=int)
        ey = np.asarray(ey) * np.ones(self.n, dtype=int)
        t1, y1 = et[:, None], ey[:, None]
        with np.errstate(over="ignore", under="ignore"):
            return ExpSum(np.ldexp(self.c0, ey), np.ldexp(self.c1, ey - et),
                          np.ldexp(self.mu, -t1), np.ldexp(self.a, y1),
                          np.ldexp(self.beta, -t1), np.ldexp(self.w2, -2 * t1),
                          np.ldexp(self.P, y1), np.ldexp(self.Q, y1 - t1))

    def shifted(self, gamma):
        r"""``exp(gamma t) * y(t)`` for a purely transient ``y`` (c0 = c1 = 0):
        the same zeros, without the underflow of a slowly decaying envelope."""
        g = np.asarray(gamma, dtype=float) * np.ones(self.n)
        # only the terms that are there: a term of zero weight (the padding of a
        # case with fewer exponents than others in the batch) keeps its exponent,
        # or exp(gamma t) would overflow it to inf * 0 = nan (two fluid Prony
        # layers without rebound, solved together, raised what each alone did not)
        mu = np.where(self.a != 0, self.mu + g[:, None], self.mu)
        osc = (self.P != 0) | (self.Q != 0)
        beta = np.where(osc, self.beta - g[:, None], self.beta)
        return ExpSum(self.c0, self.c1, mu, self.a, beta, self.w2, self.P, self.Q)

    def take(self, idx):
        """Sub-selection of cases."""
        return ExpSum(*(getattr(self, f)[idx] for f in
                        ("c0", "c1", "mu", "a", "beta", "w2", "P", "Q")))

    # -- bounds -----------------------------------------------------------
    def _rates(self):
        om = np.sqrt(np.abs(self.w2))
        gam = np.where(self.w2 < 0, self.beta - om, self.beta)
        om_safe = np.where(om > 0, om, 1.0)
        smax = np.where(om > 0, np.where(self.w2 < 0, 0.5, 1.0) / om_safe, np.inf)
        return gam, smax

    def transient_bound(self, t):
        r"""A bound, valid for every :math:`t' \ge t`, of
        :math:`|y(t') - c_0 - c_1 t'|` (``t`` of shape (N,))."""
        with np.errstate(over="ignore", under="ignore", invalid="ignore"):
            return self._transient_bound(np.asarray(t, dtype=float))

    def _transient_bound(self, t):
        # t of shape (N,) or (N, M): terms on axis 1, times on the last axis
        two = t.ndim == 2
        tt = t[:, None, :] if two else t[:, None]
        ex = (lambda a: a[:, :, None]) if two else (lambda a: a)
        out = np.zeros(t.shape)
        if self.mu.shape[1]:
            out = out + np.sum(ex(np.abs(self.a)) * np.exp(ex(self.mu) * tt), axis=1)
        if self.beta.shape[1]:
            gam, smax = self._rates()
            gam, smax = ex(gam), ex(smax)
            env = np.exp(-gam * tt)
            # max over t' >= t of t' exp(-gam t'): unbounded for an undamped pair
            gam_safe = np.where(gam > 0, gam, 1.0)
            te = np.where(gam * tt >= 1.0, tt * env,
                          np.where(gam > 0, 1.0 / (np.e * gam_safe), np.inf))
            with np.errstate(invalid="ignore"):
                sb = np.where(np.isfinite(smax), np.minimum(smax * env, te), te)
            each = ex(np.abs(self.P)) * env + ex(np.abs(self.Q)) * sb
            # an oscillating pair P cos(wt) + (Q/w) sin(wt) never exceeds its
            # amplitude sqrt(P^2 + Q^2/w^2): the sum above overestimates it by up
            # to sqrt(2), which for a lightly damped layer costs ~1/eta periods
            # before a bound can settle a search
            w2 = ex(self.w2)
            osc = w2 > 0
            amp = np.sqrt(ex(self.P) ** 2 + ex(self.Q) ** 2 / np.where(osc, w2, 1.0))
            out = out + np.sum(np.where(osc, np.minimum(each, amp * env), each), axis=1)
        return out

    def slowest_rate(self):
        """Smallest envelope decay rate over all transient terms, shape (N,)."""
        rates = []
        if self.mu.shape[1]:
            rates.append(np.where(self.a != 0, -self.mu, np.inf))
        if self.beta.shape[1]:
            rates.append(np.where((self.P != 0) | (self.Q != 0), self._rates()[0], np.inf))
        if not rates:
            return np.full(self.n, np.inf)
        return np.min(np.concatenate(rates, axis=1), axis=1)

    def fastest_rate(self):
        """Largest root modulus over all transient terms, shape (N,)."""
        rates = [np.zeros((self.n, 1))]
        if self.mu.shape[1]:
            rates.append(np.where(self.a != 0, np.abs(self.mu), 0.0))
        if self.beta.shape[1]:
            rates.append(np.where((self.P != 0) | (self.Q != 0),
                                  np.abs(self.beta) + np.sqrt(np.abs(self.w2)), 0.0))
        return np.max(np.concatenate(rates, axis=1), axis=1)

    def oscillation_step(self, t, fraction=0.1):
        r"""Largest grid step that resolves every oscillatory term still alive
        at time ``t``: ``fraction`` of its half-period :math:`\pi/\omega`."""
        t = np.asarray(t, dtype=float)
        if not self.beta.shape[1]:
            return np.full(self.n, np.inf)
        om = np.sqrt(np.maximum(self.w2, 0.0))
        alive = (om > 0) & (self.beta * t[:, None] < 40.0) & ((self.P != 0) | (self.Q != 0))
        if alive.any():
            # a term below round-off of the whole history cannot make a sign
            # change or a maximum that is not round-off (the event search treats
            # those as touches): it need not be resolved
            with np.errstate(over="ignore", under="ignore", invalid="ignore"):
                amp = np.sqrt(self.P ** 2 + self.Q ** 2 / np.where(om > 0, om * om, 1.0)) * \
                    np.exp(-self.beta * t[:, None])
                size = np.abs(self.c0) + np.abs(self.c1) * t + self.transient_bound(t)
            alive &= ~(amp <= _TOUCH * size[:, None])
        h = np.where(alive, fraction * np.pi / np.where(om > 0, om, 1.0), np.inf)
        return np.min(h, axis=1)

    def below_limit_time(self, t):
        r"""``True`` where, from ``t`` on, ``y`` provably stays below its limit
        :math:`c_0` (``c1 = 0``): the slowest transient term is a single real
        exponential :math:`a_s e^{-r_s t}` with :math:`a_s < 0`, strictly slower
        than the rest, and a bound of the rest in its frame,
        :math:`\sup_{t' \ge t} e^{r_s t'}|\mathrm{rest}(t')|` (the transient
        bound of the rest shifted by :math:`r_s`), is below :math:`|a_s|`.

        Used to settle a supremum that is the limit, approached from below (a
        layer creeping to its static deflection under gravity), without
        waiting for the creep to decay below round-off."""
        with np.errstate(over="ignore", under="ignore", invalid="ignore"):
            return self._below_limit_time(np.asarray(t, dtype=float))

    def _below_limit_time(self, t):
        if not self.mu.shape[1]:
            return np.zeros(self.n, dtype=bool)
        rates_lin = np.where(self.a != 0, -self.mu, np.inf)
        j = np.argmin(rates_lin, axis=1)
        rows = np.arange(self.n)
        r_s = rates_lin[rows, j]
        a_s = self.a[rows, j]
        drop = np.arange(self.mu.shape[1])[None, :] == j[:, None]
        # the slow term itself: a zero coefficient at the same exponent (its
        # shifted exponent is 0, not -inf times t)
        others = ExpSum(np.zeros(self.n), np.zeros(self.n), self.mu,
                        np.where(drop, 0.0, self.a), self.beta, self.w2, self.P, self.Q)
        slower = (r_s > 0) & np.isfinite(r_s) & (r_s < others.slowest_rate() * (1 - 1e-9))
        r_safe = np.where(slower, r_s, 0.0)
        bound = others.shifted(r_safe).transient_bound(t)
        return (self.c1 == 0) & (a_s < 0) & slower & (bound < -a_s)

    def asymptote_sign_time(self, t):
        """``True`` where, from ``t`` on, ``y`` provably keeps the sign it tends to.

        Used to stop searching for a zero of ``y`` that never comes: either the
        limit ``c0 + c1 t`` is positive and dominates the transient bound, or the
        slowest transient term is a single real exponential with a positive
        coefficient that dominates all the others.
        """
        with np.errstate(over="ignore", under="ignore", invalid="ignore"):
            return self._asymptote_sign_time(np.asarray(t, dtype=float))

    def _asymptote_sign_time(self, t):
        lim = self.c0 + self.c1 * t
        # y(t') >= lim - bound(t') >= -64 eps (|c0| + bound(t')) for every t' >= t
        # (the bound does not grow): below zero by round-off at most, which the
        # event search treats as a touch, never as a crossing -- the same
        # tolerance as its crossing test, so an undamped pair (its damping below
        # round-off) whose dip is a touch there is settled here (with 64 eps of
        # lim only, a dip of 100 eps of c0, the round-off of a standard solid
        # whose rates are 1e89 apart, walked 400000 grid points)
        bnd = self.transient_bound(t)
        ok = (self.c1 >= 0) & (lim > 0) & (bnd * (1 - _TOUCH) < lim + _TOUCH * np.abs(self.c0))
        # slowest term real and positive, strictly slower than the rest
        if self.mu.shape[1]:
            # padded terms (zero coefficient) never count as the slowest
            rates_lin = np.where(self.a != 0, -self.mu, np.inf)
            j = np.argmin(rates_lin, axis=1)
            rows = np.arange(self.n)
            r_s = rates_lin[rows, j]
            a_s = self.a[rows, j]
            others = ExpSum(np.zeros(self.n), np.zeros(self.n),
                            np.where(np.arange(self.mu.shape[1])[None, :] == j[:, None],
                                     -np.inf, self.mu),
                            np.where(np.arange(self.mu.shape[1])[None, :] == j[:, None],
                                     0.0, self.a),
                            self.beta, self.w2, self.P, self.Q)
            slower_than_rest = r_s < others.slowest_rate() * (1 - 1e-9)
            dom = a_s * np.exp(-r_s * t)
            ok2 = ((self.c0 == 0) & (self.c1 == 0) & (a_s > 0) & slower_than_rest
                   & (others.transient_bound(t) < dom))
            ok = ok | ok2
        if self.beta.shape[1]:
            # slowest is an overdamped pair: split it into its two exponentials
            gam, _ = self._rates()
            gam = np.where((self.P != 0) | (self.Q != 0), gam, np.inf)
            k = np.argmin(gam, axis=1)
            rows = np.arange(self.n)
            w2k = self.w2[rows, k]
            om = np.sqrt(np.abs(w2k))
            betak = self.beta[rows, k]
            Pk, Qk = self.P[rows, k], self.Q[rows, k]
            om_s = np.where(om > 0, om, 1.0)
            A_slow = 0.5 * (Pk + Qk / om_s)
            A_fast = 0.5 * np.abs(Pk - Qk / om_s)
            rest = ExpSum(np.zeros(self.n), np.zeros(self.n), self.mu, self.a,
                          self.beta, self.w2,
                          np.where(np.arange(self.beta.shape[1])[None, :] == k[:, None],
                                   0.0, self.P),
                          np.where(np.arange(self.beta.shape[1])[None, :] == k[:, None],
                                   0.0, self.Q))
            g_slow = betak - om
            rest_rate = np.minimum(rest.slowest_rate(), betak + om)
            rest_b = rest.transient_bound(t)
            dom = A_slow * np.exp(-g_slow * t)
            ok3 = ((w2k < 0) & (self.c0 == 0) & (self.c1 == 0) & (A_slow > 0)
                   & (g_slow < rest_rate * (1 - 1e-9))
                   & (rest_b + A_fast * np.exp(-(betak + om) * t) < dom))
            # critical or nearly critical pair: cosh(wt) >= 1 and
            # sinh(wt)/w >= t/(1+wt) give the lower bound
            # exp(-beta t) (P + Q t/(1 + w t)) while Q >= 0
            lb = np.exp(-betak * t) * (Pk + Qk * t / (1.0 + om * t))
            lb = np.where(w2k <= 0, lb, -np.inf)
            ok4 = ((self.c0 == 0) & (self.c1 == 0) & (Qk >= 0) & (lb > 0)
                   & (rest.slowest_rate() > betak * (1 + 1e-9)) & (rest_b < lb))
            ok = ok | ok3 | ok4
        return ok
