"""The least-squares engine of :func:`~viscoimpact.identify.fit` and
:func:`~viscoimpact.identify.fit_summary`.

Parameters live on bounded, transformed scales: the logarithm for positive
scale parameters, the logit for fractions, linear otherwise
(:class:`FitParam` declares them).  ``_specs_for`` turns a family's
parameters, starting values, fixed values and bounds into specs;
``_Engine`` runs ``scipy.optimize.least_squares`` (trust region reflective)
on the internal coordinates of the varied ones, with a batched
finite-difference Jacobian, a timeout and the best point so far;
``_covariance`` is the covariance from the Jacobian; ``_impacts`` evaluates
a family's model impacts for rows of parameter values.  ``_div`` and
``_pow`` are the overflow-safe arithmetic of derived and starting values.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from .._validate import as_param
from ..impact import impact

__all__ = ["FitParam"]


_TRANSFORMS = ("log", "logit", "lin")


@dataclass(frozen=True)
class FitParam:
    """One fitted parameter of a model family.

    Attributes
    ----------
    name : str
        Keyword of the parameter.
    unit : str
        SI unit (for reports).
    transform : {"log", "logit", "lin"}
        Internal scale of the optimiser: ``log`` for positive scale
        parameters, ``logit`` for fractions in (0, 1), ``lin`` otherwise.
    bounds : tuple or None
        Default bounds (natural units); ``None`` means ``start/1e3`` to
        ``start*1e3`` for ``log`` parameters.
    description : str
        Meaning, for reports.
    """

    name: str
    unit: str
    transform: str = "log"
    bounds: tuple | None = None
    description: str = ""


def _div(a, b):
    """a / b, with +-inf (or 0 for 0/0) where b is 0 or the quotient
    overflows: derived values of extreme fits (m = 1e-300) are results."""
    with np.errstate(all="ignore"):
        q = np.float64(a) / np.float64(b)
    return 0.0 if math.isnan(q) else float(q)


def _pow(x, p):
    """x ** p, with inf or 0 where it over- or underflows (Python's float
    power raises OverflowError instead)."""
    with np.errstate(all="ignore"):
        return float(np.float64(x) ** p)


def _fwd(tr, u):
    if tr == "log":
        return np.exp(u)
    if tr == "logit":
        return 1.0 / (1.0 + np.exp(-u))
    return u


def _inv(tr, p, name):
    p = float(p)
    if tr == "log":
        if not p > 0:
            raise ValueError(f"{name} must be > 0 (it is fitted on a log scale), got {p!r}")
        return math.log(p)
    if tr == "logit":
        if not 0 < p < 1:
            raise ValueError(f"{name} must be in (0, 1), got {p!r}")
        return math.log(p / (1.0 - p))
    return p


def _dfwd(tr, u):
    """d natural / d internal."""
    if tr == "log":
        return math.exp(u)
    if tr == "logit":
        s = 1.0 / (1.0 + math.exp(-u))
        return s * (1.0 - s)
    return 1.0


def _inv_bound(tr, b, upper):
    b = float(b)
    if tr == "log":
        if b <= 0:
            return -np.inf
        return math.inf if math.isinf(b) else math.log(b)
    if tr == "logit":
        if b <= 0:
            return -np.inf
        if b >= 1:
            return np.inf
        return math.log(b / (1.0 - b))
    return b


@dataclass
class _Spec:
    name: str
    transform: str
    start: float
    lo: float
    hi: float
    vary: bool
    unit: str = ""
    kind: str = "model"       # "model" or "shift"
    scale: float = 1.0        # natural = scale * fwd(u) (shifts: dt)


class _FitStopped(Exception):
    pass


def _usable(r):
    """Residuals a fit can use: finite, with a finite sum of squares."""
    with np.errstate(over="ignore", invalid="ignore"):
        return bool(np.all(np.isfinite(r))) and math.isfinite(float(np.dot(r, r)))


def _specs_for(fam, start, fixed, bounds, given=()):
    """Parameter specs; starting values not in ``given`` (i.e. guessed) are
    moved into the bounds, given ones outside them are an error."""
    fixed = dict(fixed or {})
    bounds = dict(bounds or {})
    for nm in list(fixed) + list(bounds):
        if nm not in fam.names:
            raise ValueError(f"unknown parameter {nm!r} of {fam.name}; its parameters are "
                             f"{', '.join(fam.names)}")
    specs = []
    for p in fam.params:
        val = fixed.get(p.name, start[p.name])
        val = float(as_param(val, p.name, positive=p.transform != "lin", unit=p.unit))
        if p.name in bounds:
            lo, hi = bounds[p.name]
        elif p.bounds is not None:
            lo, hi = p.bounds
        else:
            lo, hi = val / 1e3, val * 1e3
        lo, hi = float(lo), float(hi)
        if not lo < hi:
            raise ValueError(f"bounds of {p.name} must satisfy lower < upper, got ({lo!r}, "
                             f"{hi!r})")
        if p.name not in fixed and p.name not in given and not lo < val < hi:
            span = (lo, hi) if p.transform == "lin" else None
            if span is not None:
                val = min(max(val, lo + 1e-3 * (hi - lo)), hi - 1e-3 * (hi - lo))
            elif math.isinf(hi):
                val = max(val, 2.0 * lo) if lo > 0 else val
            else:
                val = min(max(val, lo * (hi / lo) ** 1e-3 if lo > 0 else 0.5 * hi),
                          hi * (lo / hi) ** 1e-3 if lo > 0 else 0.5 * hi)
        if p.name not in fixed and not lo <= val <= hi:
            raise ValueError(f"starting value of {p.name} ({val!r} {p.unit}) is outside its "
                             f"bounds ({lo!r}, {hi!r})")
        specs.append(_Spec(p.name, p.transform, val, lo, hi, p.name not in fixed, p.unit))
    return specs


def _limits(max_nfev, timeout):
    if max_nfev is not None and (not isinstance(max_nfev, (int, np.integer))
                                 or isinstance(max_nfev, bool) or max_nfev < 1):
        raise ValueError(f"max_nfev must be a positive integer, got {max_nfev!r}")
    if timeout is not None:
        timeout = float(as_param(timeout, "timeout", unit="s"))
    return max_nfev, timeout


class _Engine:
    """Least squares on the internal coordinates of the varied parameters.

    ``evaluate(natural_rows)`` -> weighted residuals of shape (B, N), rows of
    NaN where the model cannot be evaluated; ``natural_rows`` is a list of
    dicts name -> float.
    """

    def __init__(self, specs, evaluate, timeout=None):
        self.specs = specs
        self.var = [s for s in specs if s.vary]
        if not self.var:
            raise ValueError("no parameter is varied (all are fixed)")
        self.evaluate = evaluate
        self.timeout = timeout
        self.t_start = time.monotonic()
        self.best = (math.inf, None)
        self.cache = {}
        self.nfev = 0
        self._row_seconds = 0.0            # time of one evaluation (measured at the start)
        self.u0 = np.array([_inv(s.transform, s.start / s.scale, s.name) for s in self.var])
        self.lb = np.array([_inv_bound(s.transform, s.lo / s.scale, False) for s in self.var])
        self.ub = np.array([_inv_bound(s.transform, s.hi / s.scale, True) for s in self.var])

    def natural(self, u):
        vals = {s.name: s.start for s in self.specs}
        with np.errstate(over="ignore"):     # a step beyond exp's range: inf, not a warning
            for s, ui in zip(self.var, u):
                vals[s.name] = float(s.scale * _fwd(s.transform, ui))
        return vals

    def _check_time(self):
        if self.timeout is not None and time.monotonic() - self.t_start > self.timeout:
            raise _FitStopped()

    def _eval_rows(self, U):
        self.nfev += len(U)
        if self.timeout is None or len(U) == 1 or self._row_seconds < 0.05:
            return self.evaluate([self.natural(u) for u in U])
        # slow rows (a non-linear model far from the data): one at a time, so
        # that the timeout is kept within one evaluation
        out = []
        for u in U:
            self._check_time()
            out.append(self.evaluate([self.natural(u)])[0])
        return out

    def fun(self, u):
        key = u.tobytes()
        if key in self.cache:
            return self.cache[key]
        self._check_time()
        r = self._eval_rows([u])[0]
        if not _usable(r):
            r = np.full(r.shape, 1e8)
        else:
            c = float(np.dot(r, r))
            if c < self.best[0]:
                self.best = (c, u.copy())
        if len(self.cache) > 64:
            self.cache.clear()
        self.cache[key] = r
        return r

    def steps(self, u):
        return np.array([1e-6 * max(1.0, abs(ui)) for ui in u])

    def jac(self, u):
        r0 = self.fun(u)
        self._check_time()
        h = self.steps(u)
        sign = np.where(u + h > self.ub, -1.0, 1.0)
        U = [u + sign[i] * h[i] * np.eye(u.size)[i] for i in range(u.size)]
        R = self._eval_rows(U)
        J = np.empty((r0.size, u.size))
        for i in range(u.size):
            ri, side = R[i], sign[i]
            if not _usable(ri):
                self._check_time()
                side = -sign[i]
                ri = self._eval_rows([u + side * h[i] * np.eye(u.size)[i]])[0]
            with np.errstate(over="ignore", invalid="ignore"):
                col = (ri - r0) / (side * h[i])
            # a column that cannot be evaluated on either side, or whose
            # difference overflows, carries no information
            J[:, i] = col if _usable(ri) and np.all(np.isfinite(col)) else 0.0
        return J

    def run(self, max_nfev=None, ftol=1e-10, xtol=1e-10, gtol=1e-10, final_jac=True):
        timeout, self.timeout = self.timeout, None      # the start is always evaluated
        t = time.monotonic()
        r0 = self.fun(self.u0)
        self._row_seconds = time.monotonic() - t
        self.timeout = timeout
        if np.all(r0 == 1e8):
            raise ValueError("the model cannot be evaluated at the starting values "
                             f"{self.natural(self.u0)}: give other params= or bounds=")
        stopped = False
        u0 = np.clip(self.u0, self.lb, self.ub)
        try:
            res = least_squares(self.fun, u0, jac=self.jac, bounds=(self.lb, self.ub),
                                method="trf", x_scale="jac", max_nfev=max_nfev, ftol=ftol,
                                xtol=xtol, gtol=gtol)
            u, msg, ok, active = res.x, res.message, bool(res.success), res.active_mask
        except _FitStopped:
            stopped = True
            u = self.best[1] if self.best[1] is not None else self.u0
            msg, ok, active = f"stopped after the timeout of {self.timeout:g} s", False, None
        except ValueError as exc:
            # scipy's own checks (finite Jacobian, finite steps): residuals so
            # large that the solver's products overflow (data in wrong units)
            at = self.natural(self.best[1] if self.best[1] is not None else self.u0)
            raise ValueError(f"the least-squares solver failed near {at}: {exc}; the "
                             f"residuals or their derivatives are far outside double "
                             f"precision (check the units of the data)") from exc
        self.timeout = None
        r = self.fun(u)
        J = self.jac(u) if final_jac else None
        return u, r, J, msg, ok, active, stopped


def _covariance(J, chisqr, nfree, scale_covar):
    """(cov, singular) in internal coordinates."""
    JTJ = J.T @ J
    try:
        s = np.linalg.svd(J, compute_uv=False)
        singular = s.size == 0 or s[-1] <= s[0] * 1e-12
        cov = np.linalg.pinv(JTJ, rcond=1e-15)
    except np.linalg.LinAlgError:
        return np.full(JTJ.shape, np.nan), True
    if scale_covar and nfree > 0:
        cov = cov * (chisqr / nfree)
    return cov, singular


def _impacts(fam, rows, m, v0, g, separation):
    """ImpactResults for parameter rows (dicts) at the cases (m, v0, g) arrays.

    Returns a list (one per row) of ImpactResult of shape (n_cases,), None
    where the model cannot be evaluated."""
    out = [None] * len(rows)
    if fam.vectorized and len(rows) > 1:
        vals = {p.name: np.array([r[p.name] for r in rows], float)[:, None]
                for p in fam.params}
        try:
            res = impact(fam.build(vals), m[None, :], v0[None, :], g=g[None, :],
                         separation=separation)
            return [_Row(res, i) for i in range(len(rows))]
        except (ValueError, RuntimeError, FloatingPointError, ZeroDivisionError,
                OverflowError):
            pass
    for i, r in enumerate(rows):
        try:
            vals = {p.name: r[p.name] for p in fam.params}
            out[i] = _Row(impact(fam.build(vals), m, v0, g=g, separation=separation), None)
        except (ValueError, RuntimeError, FloatingPointError, ZeroDivisionError,
                OverflowError):
            out[i] = None
    return out


class _Row:
    """Row ``i`` of a batched ImpactResult of shape (B, n) (or a whole (n,) one)."""

    def __init__(self, res, i):
        self.res, self.i = res, i

    def get(self, name):
        a = np.asarray(getattr(self.res, name), float)
        return a if self.i is None else a[self.i]

    def history(self, tau, j, which="force"):
        """History of case j at times tau (>= 0)."""
        h = getattr(self.res, which)(tau)
        h = np.asarray(h, float)
        return h[j] if self.i is None else h[self.i, j]


def _history_at(row, tau, j, which):
    out = np.zeros(tau.shape)
    on = tau >= 0
    if on.any():
        out[on] = row.history(tau[on], j, which)
    return out


def _batched_force(rows, shifts, ds):
    """The force histories of parameter rows at their shifted sample times in
    one evaluation of the contact histories, or None where that does not
    apply (then each row and trace is evaluated through ImpactResult.force).

    ``rows``: the :class:`_Row` of each parameter row (all of one batched
    ImpactResult whose solution provides ``states``, the compiled non-linear
    kernel); ``shifts[b][j]``: the time shift [s] of row ``b`` at trace ``j``;
    ``ds``: the traces.  Returns (B, sum of trace lengths), NaN rows where the
    history is not finite.  The same values as ``ImpactResult.force`` (the
    contact history for ``0 <= t <= t_c``, zero before the contact and after
    separation)."""
    if not rows or any(r is None for r in rows):
        return None
    res = rows[0].res
    sol = getattr(res, "_solution", None)
    if not hasattr(sol, "states") or any(r.res is not res for r in rows):
        return None
    n = len(ds)
    shape = np.shape(res.duration)
    if shape != ((n,) if rows[0].i is None else (shape[0], n)):
        return None
    tc = np.broadcast_to(np.asarray(res.duration, float), shape).reshape(-1)
    sizes = [d.t.size for d in ds]
    M = max(sizes)
    B = len(rows)
    T = np.zeros((B * n, M))
    cases = np.empty(B * n, dtype=np.int64)
    for b, r in enumerate(rows):
        base = 0 if r.i is None else r.i * n
        for j, d in enumerate(ds):
            tau = d.t - shifts[b][j]
            T[b * n + j, :d.t.size] = np.where(tau >= 0, tau, 0.0)
            cases[b * n + j] = base + j
    _, F = sol.states(T, cases)
    out = np.empty((B, sum(sizes)))
    for b in range(B):
        k = 0
        for j, d in enumerate(ds):
            tau = d.t - shifts[b][j]
            c = cases[b * n + j]
            f = F[b * n + j, :d.t.size]
            out[b, k:k + d.t.size] = np.where((tau >= 0) & (tau <= tc[c]), f, 0.0)
            k += d.t.size
        if not np.all(np.isfinite(out[b])):
            out[b] = np.nan
    return out


def _kernel_force_rows(fam, rows, ds, separation, fit_on="force"):
    """The histories fitted (``fit_on``: force, displacement or both, per
    trace in that order) of parameter rows at their shifted sample times
    straight from the compiled non-linear kernel (one call: the
    characteristics and the histories of every row and trace), or None where
    that does not apply (no kernel for the family, a case the kernel leaves to
    the reference, parameters the model refuses: the generic path then
    evaluates, and reports, them).  The same values as ``ImpactResult.force``
    and ``.displacement`` of :func:`_impacts` rows (the contact history for
    ``0 <= t <= t_c``, zero before the contact; after separation zero force
    and the free flight)."""
    if not fam.vectorized or getattr(fam, "linear", False) or not rows:
        return None
    from ..models import nonlinear as nl
    if not nl._kernel_usable():
        return None
    try:
        model = fam.build({p.name: np.array([r[p.name] for r in rows], float)
                           for p in fam.params})
    except (ValueError, FloatingPointError, ZeroDivisionError, OverflowError):
        return None
    spec = model._kernel_law() if isinstance(model, nl.NonlinearModel) else None
    if spec is None:
        return None
    from ..solvers import _kernel_ode as ko
    law, names, nb = spec
    B, n = len(rows), len(ds)
    try:
        pars = model._param_arrays()
        P = np.column_stack([np.broadcast_to(np.asarray(pars[k], float), (B,)) for k in names])
    except ValueError:
        return None
    P = np.repeat(P, n, axis=0)                       # case b * n + j
    m = np.tile([d.m for d in ds], B)
    v0 = np.tile([d.v0 for d in ds], B)
    g = np.tile([d.g for d in ds], B)
    parts = [("F", "t")] if fit_on in ("force", "both") else []
    if fit_on in ("displacement", "both"):
        parts.append(("x", "displacement_t"))
    taus, qt, orders = [], [], []
    for r in rows:
        for j, d in enumerate(ds):
            tj = [getattr(d, attr) - r.get(f"shift[{j}]", 0.0) for _, attr in parts]
            taus.append(tj)
            q = np.maximum(np.concatenate(tj), 0.0)
            o = np.argsort(q, kind="stable")
            orders.append(o)
            qt.append(q[o])
    qptr = np.concatenate([[0], np.cumsum([q.size for q in qt])]).astype(np.int64)
    res = ko.solve(law, P, nb, m, v0, g, separation, qptr, np.concatenate(qt))
    if np.any(res["status"]):
        return None
    tc = np.where(res["settled"], np.inf, res["ch"][:, 0])
    out = []
    for b in range(B):
        row = []
        for j in range(n):
            c = b * n + j
            sl = slice(qptr[c], qptr[c + 1])
            inv = np.empty(orders[c].size, dtype=np.int64)
            inv[orders[c]] = np.arange(inv.size)
            F, x = res["qF"][sl][inv], res["qY"][sl, 0][inv]
            k = 0
            for (which, _), tau in zip(parts, taus[c]):
                inside = (tau >= 0) & (tau <= tc[c])
                if which == "F":
                    row.append(np.where(inside, F[k:k + tau.size], 0.0))
                else:
                    dt = tau - tc[c]
                    xc, vc = res["y_end"][c, 0], res["y_end"][c, 1]
                    with np.errstate(invalid="ignore", over="ignore"):
                        free = xc + vc * dt + 0.5 * g[c] * dt * dt
                    row.append(np.where(inside, x[k:k + tau.size],
                                        np.where(tau < 0, 0.0, free)))
                k += tau.size
        out.append(np.concatenate(row))
    out = np.array(out)
    out[~np.all(np.isfinite(out), axis=1)] = np.nan
    return out
