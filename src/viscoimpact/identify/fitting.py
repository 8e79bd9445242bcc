r"""Least-squares fits of a model to measured traces.

:func:`fit` fits any model of the library -- the linear ones with or without
gravity, the non-linear laws of :mod:`viscoimpact.models.nonlinear`, or any
model built by a user function -- to the force history of one trace or
jointly to several traces (different drop heights share the model
parameters; each trace has its own time shift, because the contact start of
a trace is known only to a fraction of a sample).  Parameters live on
bounded, transformed scales (logarithm for positive scale parameters, logit
for fractions); the report (:class:`FitResult`) follows lmfit: values,
standard errors from the Jacobian, correlations, :math:`\chi^2`, reduced
:math:`\chi^2`, AIC, BIC and warnings for parameters at a bound.  The engine
is ``scipy.optimize.least_squares``; ``backend="lmfit"`` runs
``lmfit.minimize`` on the same residuals instead (``pip install
viscoimpact[fit]``).

Units are SI throughout (N, m, s, kg).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np
from scipy import stats

from ..impact import impact
from .data import _as_datasets
from .engine import (_batched_force, _covariance, _dfwd, _Engine, _FitStopped, _history_at,
                     _impacts, _kernel_force_rows, _limits, _Spec, _specs_for)
from .families import family_of, guess
from .inverse import _separation
from .ringing import (RAMP_SAMPLES, RINGING_NAMES, _check_ringing, _keeps, is_ringing,
                      ringing_choice, ringing_specs_from, ringing_term, ringing_units)

__all__ = ["FitResult", "fit"]


from .._display import Display  # noqa: E402  (short repr, HTML table: issue 18)


@dataclass(repr=False)
class FitResult(Display):
    r"""The outcome of :func:`fit` (or :func:`fit_summary`), reported like lmfit.

    Attributes
    ----------
    family : str
        The model family fitted.
    model
        The fitted model instance (best-fit parameters).
    params : dict
        Best-fit values [SI] of every parameter (model parameters, then the
        time shifts ``shift[j]`` [s] of the traces).
    stderr : dict
        Standard errors [SI] (NaN for fixed parameters or a singular fit).
    init : dict
        Starting values.
    bounds : dict
        ``name -> (lower, upper)``.
    varied : list of str
        Names of the varied parameters (order of ``covar``).
    covar : ndarray
        Covariance of the varied parameters (natural units).
    correl : dict
        ``(a, b) -> correlation`` for every pair of varied parameters.
    derived : dict
        ``name -> (value, stderr)`` of derived quantities (damping ratio...).
    chisqr, redchi : float
        :math:`\chi^2 = \sum r_i^2` of the weighted residuals and
        :math:`\chi^2/\nu`, :math:`\nu` = ``nfree``.
    aic, bic : float
        lmfit's :math:`N\ln(\chi^2/N) + 2p` and :math:`N\ln(\chi^2/N) + p\ln N`.
    p_value : float
        :math:`P(\chi^2_\nu \ge \chi^2)`, meaningful when the weights are
        the true standard deviations.
    ndata, nvarys, nfree : int
    success : bool
    message : str
    nfev : int
        Model evaluations (batched Jacobian rows count one each).
    residual : ndarray
        Weighted residuals at the solution.
    warnings : list of str
        Parameters at a bound, singular Jacobian, timeout.
    method : str
    fit_on : str
    labels : list of str
        One per trace (or per table row).
    scale_covar : bool
        Whether the covariance was scaled by the reduced :math:`\chi^2`.
    lmfit_result : object or None
        The ``lmfit.MinimizerResult`` with ``backend="lmfit"``.
    lmfit_minimizer : object or None
        The ``lmfit.Minimizer`` with ``backend="lmfit"`` (for
        ``lmfit.conf_interval(result.lmfit_minimizer, result.lmfit_result)``
        on the internal coordinates ``u_<name>``; it assumes independent
        residuals).
    intervals : dict
        ``name -> (lower, upper)`` [SI] at confidence ``level`` for every
        varied parameter, made by ``interval_method`` (see
        :meth:`conf_interval`).  Unlike ``stderr`` (lmfit's, from the
        Jacobian scaled by the reduced chi-square) they account for the
        autocorrelation of the residuals.
    interval_method : str
        ``"covariance"``, ``"profile"``, ``"bootstrap"`` or ``"mcmc"``, with
        what it assumed.
    level : float
        Confidence level of ``intervals``.
    flags : dict
        ``name -> list of str`` for parameters whose interval is not an
        ordinary one: ``"at lower bound"`` / ``"at upper bound"`` (within 2 %
        of the transformed range or within the interval), ``"not
        identifiable: ..."`` (relative error beyond a factor e, correlation
        beyond 0.99 in magnitude, or a flat profile).
    combinations : list of dict
        For each group of strongly correlated parameters, the combination that
        the data fix: ``expression``, ``value``, ``relative_error``,
        ``coefficients`` (on the internal scales), ``params``.
    diagnostics : dict
        Residual diagnostics: ``rho1`` (lag-1 autocorrelation),
        ``durbin_watson``, ``ar_order`` and ``ar_coef`` (the AR model of the
        residuals), ``n_eff`` (effective number of independent residuals),
        ``inflation`` (variance factor of each parameter from the correlation).
    """

    family: str
    model: object
    params: dict
    stderr: dict
    init: dict
    bounds: dict
    varied: list
    covar: np.ndarray
    correl: dict
    derived: dict
    chisqr: float
    redchi: float
    aic: float
    bic: float
    p_value: float
    ndata: int
    nvarys: int
    nfree: int
    success: bool
    message: str
    nfev: int
    residual: np.ndarray = field(repr=False)
    warnings: list = field(default_factory=list)
    method: str = "least_squares (trf)"
    fit_on: str = "force"
    labels: list = field(default_factory=list)
    scale_covar: bool = True
    lmfit_result: object = field(default=None, repr=False)
    lmfit_minimizer: object = field(default=None, repr=False)
    intervals: dict = field(default_factory=dict)
    interval_method: str = ""
    level: float = 0.95
    flags: dict = field(default_factory=dict)
    combinations: list = field(default_factory=list)
    diagnostics: dict = field(default_factory=dict)
    _data: list = field(default=None, repr=False)
    _problem: object = field(default=None, repr=False)
    _eng: object = field(default=None, repr=False)
    _u: object = field(default=None, repr=False)
    _J: object = field(default=None, repr=False)
    _segments: object = field(default=None, repr=False)
    _cov_eff: object = field(default=None, repr=False)
    _cov_alt: object = field(default=None, repr=False)
    _separation: str = field(default="force", repr=False)
    _title: str = field(default="", repr=False)
    _units: dict = field(default_factory=dict, repr=False)
    _refit: object = field(default=None, repr=False)

    @property
    def model_params(self):
        """The model parameters only (no time shifts, no ringing)."""
        return {k: v for k, v in self.params.items()
                if not k.startswith("shift[") and not is_ringing(k)}

    def report(self, min_correl=0.1):
        """An lmfit-style text report.

        Parameters
        ----------
        min_correl : float, optional
            Correlations of smaller magnitude are not listed (default 0.1).
        """
        L = ["[[Model]]", f"    {self.family}: {self._title}",
             f"    {len(self.labels)} data set(s): {', '.join(self.labels)}; fit on "
             f"{self.fit_on}",
             "[[Fit Statistics]]",
             f"    # fitting method   = {self.method}",
             f"    # function evals   = {self.nfev}",
             f"    # data points      = {self.ndata}",
             f"    # variables        = {self.nvarys}",
             f"    chi-square         = {self.chisqr:.6g}",
             f"    reduced chi-square = {self.redchi:.6g}",
             f"    Akaike info crit   = {self.aic:.6g}",
             f"    Bayesian info crit = {self.bic:.6g}",
             f"    P(chi2 >= chi-square) = {self.p_value:.4g}",
             "[[Variables]]"]
        w = max(len(k) for k in self.params) + 1
        for k, v in self.params.items():
            u = self._units.get(k, "")
            lo, hi = self.bounds.get(k, (None, None))
            if k in self.varied:
                se = self.stderr.get(k, math.nan)
                rel = f" ({abs(se / v) * 100:.2f}%)" if v and math.isfinite(se) else ""
                bad = [f.split(":")[0].split(" (")[0] for f in self.flags.get(k, [])
                       if f.startswith(("at ", "not identifiable"))]
                err = (f"[{'; '.join(bad)}: no standard error]" if bad
                       else f"+/- {se:.4g}{rel}")
                L.append(f"    {k + ':':<{w}} {v:.8g} {err} {u} "
                         f"(init = {self.init.get(k, math.nan):.6g}, bounds = [{lo:.4g}, "
                         f"{hi:.4g}])")
            else:
                L.append(f"    {k + ':':<{w}} {v:.8g} {u} (fixed)")
        if self.derived:
            L.append("[[Derived]]")
            for k, (v, se) in self.derived.items():
                L.append(f"    {k + ':':<{w}} {v:.8g} +/- {se:.4g}")
        pairs = sorted(((abs(c), a, b, c) for (a, b), c in self.correl.items()
                        if abs(c) >= min_correl and a < b or False), reverse=True)
        pairs = [(a, b, c) for _, a, b, c in pairs]
        if pairs:
            L.append(f"[[Correlations]] (unreported correlations are < {min_correl:.3f})")
            for a, b, c in pairs:
                L.append(f"    C({a}, {b}) = {c:+.4f}")
        if self.intervals:
            L.append(f"[[Intervals]] ({self.level:.3g} confidence, {self.interval_method})")
            for k, (lo, hi) in self.intervals.items():
                fl = self.flags.get(k)
                note = f"  <- {'; '.join(fl)}" if fl else ""
                L.append(f"    {k + ':':<{w}} [{lo:.6g}, {hi:.6g}] {self._units.get(k, '')}"
                         f"{note}")
            for c in self.combinations:
                L.append(f"    identifiable: {c['expression']} = {c['value']:.6g} "
                         f"(+/- {100 * c['relative_error']:.3g} %)")
        if self.diagnostics:
            dg = self.diagnostics
            L.append("[[Residuals]]")
            L.append(f"    lag-1 autocorrelation = {dg['rho1']:.4g}, Durbin-Watson = "
                     f"{dg['durbin_watson']:.4g}, AR({dg['ar_order']}) noise model, "
                     f"effective N = {dg['n_eff']:.4g} of {self.ndata}")
        if self.warnings:
            L.append("[[Warnings]]")
            L += [f"    {x}" for x in self.warnings]
        return "\n".join(L)

    def __str__(self):
        return self.report()

    def to_dict(self):
        """Plain-Python summary: statistics, ``params``, ``stderr``, ``derived``,
        ``correl`` (as ``"a,b"`` keys), ``warnings``."""
        return {"family": self.family, "method": self.method, "fit_on": self.fit_on,
                "labels": list(self.labels), "params": dict(self.params),
                "stderr": dict(self.stderr), "init": dict(self.init),
                "derived": {k: {"value": v, "stderr": s} for k, (v, s) in self.derived.items()},
                "correl": {f"{a},{b}": c for (a, b), c in self.correl.items() if a < b},
                "chisqr": self.chisqr, "redchi": self.redchi, "aic": self.aic,
                "bic": self.bic, "p_value": self.p_value, "ndata": self.ndata,
                "nvarys": self.nvarys, "nfree": self.nfree, "success": self.success,
                "message": self.message, "nfev": self.nfev, "warnings": list(self.warnings),
                "intervals": {k: [lo, hi] for k, (lo, hi) in self.intervals.items()},
                "interval_method": self.interval_method, "level": self.level,
                "flags": {k: list(v) for k, v in self.flags.items()},
                "combinations": [dict(c) for c in self.combinations],
                "diagnostics": dict(self.diagnostics),
                "aicc": self.aicc}

    @property
    def aicc(self):
        r"""The small-sample AIC :math:`\mathrm{AIC} + 2p(p+1)/(N-p-1)` (lmfit's AIC
        convention; ``inf`` when :math:`N \le p + 1`)."""
        N, p = self.ndata, self.nvarys
        return self.aic + 2.0 * p * (p + 1) / (N - p - 1) if N > p + 1 else math.inf

    def conf_interval(self, method="profile", level=0.95, **options):
        r"""Confidence intervals of the varied parameters; sets ``intervals``,
        ``interval_method``, ``level``, ``flags`` and ``combinations``.

        Parameters
        ----------
        method : {"covariance", "profile", "bootstrap", "mcmc"}
            ``"covariance"``: the Jacobian covariance with the residual
            autocorrelation (an AR model of the residuals, a sandwich
            estimate), t quantiles on the effective degrees of freedom, on the
            internal (log, logit) scales.  ``"profile"``: each parameter's
            profile :math:`\chi^2` (the others refitted) against a threshold
            scaled like the covariance.  ``"bootstrap"``: refits to the fitted
            model plus residuals simulated from their AR model with resampled
            innovations (the sieve bootstrap: it keeps the correlation);
            the best fit +- t bootstrap sd.  ``"mcmc"``: ``emcee`` on the likelihood
            whitened by the AR model (flat priors on the internal scales within
            the bounds); equal-tailed credible intervals.
        level : float, optional
            In (0, 1) (default 0.95).
        **options
            ``n_boot`` (bootstrap resamples, default 200), ``seed``,
            ``timeout`` [s] (of the whole computation), ``walkers``, ``steps``,
            ``burn`` (mcmc), ``estimator`` (``"ar"``: sandwich under the AR model
            of the residuals; ``"hac"``: Newey--West with fixed-b quantiles;
            default the result's current one).

        Returns
        -------
        dict
            ``name -> (lower, upper)``.

        Raises
        ------
        ValueError
            For an unknown method or a level outside (0, 1), or a method that
            needs refits of a result that has no traces (a summary fit).
        """
        from .intervals import compute_intervals
        method, level = _check_intervals(method, level)
        compute_intervals(self, method, level, **options)
        return self.intervals

    def to_pandas(self):
        """One row per parameter: value, stderr, relative error, init, bounds,
        varied, at_bound (requires pandas)."""
        import pandas as pd
        rows = []
        for k, v in self.params.items():
            lo, hi = self.bounds.get(k, (math.nan, math.nan))
            se = self.stderr.get(k, math.nan)
            rows.append({"parameter": k, "value": v, "stderr": se,
                         "relative_stderr": abs(se / v) if v else math.nan,
                         "init": self.init.get(k, math.nan), "min": lo, "max": hi,
                         "unit": self._units.get(k, ""), "varied": k in self.varied,
                         "at_bound": any(k in w_ and "bound" in w_ for w_ in self.warnings)})
        return pd.DataFrame(rows)

    def predict(self, index=0, t=None, which="force", ringing=True):
        """The fitted model's history for trace ``index`` at times ``t`` [s] of
        that trace's time base (default its samples), including its time shift.

        Parameters
        ----------
        index : int
        t : array_like, optional
        which : {"force", "displacement"}
        ringing : bool, optional
            Add the fitted ringing of the trace's force, if any (default True).

        Returns
        -------
        ndarray
            [N] or [m].
        """
        if not self._data:
            raise ValueError("predict() needs a fit to traces")
        d = self._data[index]
        t = d.t if t is None else np.asarray(t, float)
        s = self.params.get(f"shift[{index}]", 0.0)
        r = impact(self.model, d.m, d.v0, g=d.g, separation=self._separation)
        tau = t - s
        out = np.zeros(tau.shape)
        on = tau >= 0
        if on.any():
            h = r.force if which == "force" else r.displacement
            out[on] = np.asarray(h(tau[on]), float).reshape(-1)
        keys = [f"{k}[{index}]" for k in RINGING_NAMES]
        if ringing and which == "force" and all(k in self.params for k in keys):
            origins = getattr(self._problem, "origins", {})
            if origins is None:
                out += ringing_term(t, s, *(self.params[k] for k in keys), ramp=RAMP_SAMPLES * d.dt)
            else:
                out += ringing_term(t, origins.get(index, s), *(self.params[k] for k in keys))
        return out


def _finish(fam, eng, u, r, J, msg, ok, active, stopped, *, ndata, labels, fit_on, m_ref,
            scale_covar, data=None, separation="force", extra_units=None, method=None,
            cls=FitResult, problem=None, segments=None, **extra):
    specs = eng.specs
    nat = eng.natural(u)
    p = len(eng.var)
    nfree = ndata - p
    chisqr = float(np.dot(r, r))
    redchi = chisqr / nfree if nfree > 0 else math.nan
    warn = []
    if nfree <= 0:
        warn.append(f"{p} varied parameters for {ndata} data points: no degrees of freedom")
    cov_u, singular = _covariance(J, chisqr, nfree, scale_covar)
    if singular:
        warn.append("the Jacobian is (numerically) singular: some parameters are not "
                    "identifiable from these data; their standard errors are meaningless")
    D = np.array([s.scale * _dfwd(s.transform, ui) for s, ui in zip(eng.var, u)])
    cov = cov_u * np.outer(D, D)
    se = np.sqrt(np.maximum(np.diag(cov), 0.0))
    names = [s.name for s in eng.var]
    stderr = {s.name: math.nan for s in specs}
    stderr.update({n: float(v) for n, v in zip(names, se)})
    correl = {}
    for i, a in enumerate(names):
        for j, b in enumerate(names):
            if i != j:
                den = se[i] * se[j]
                correl[(a, b)] = float(cov[i, j] / den) if den > 0 else math.nan
    su = np.sqrt(np.maximum(np.diag(cov_u), 0.0))
    for k, (s, ui) in enumerate(zip(eng.var, u)):
        # at a bound: on it (to 1e-4), or closer to it than one standard error
        tol_k = max(1e-4 * max(1.0, abs(ui)), su[k] if math.isfinite(su[k]) else 0.0)
        near_lo = math.isfinite(eng.lb[k]) and ui - eng.lb[k] <= tol_k
        near_hi = math.isfinite(eng.ub[k]) and eng.ub[k] - ui <= tol_k
        if (active is not None and active[k] != 0) or near_lo or near_hi:
            side = "lower" if (near_lo or (active is not None and active[k] < 0)) else "upper"
            bnd = s.lo if side == "lower" else s.hi
            warn.append(f"parameter {s.name} is at its {side} bound {bnd:.6g} {s.unit} (within "
                        f"one standard error): the fit is constrained there and its standard "
                        f"error is not meaningful")
    if stopped:
        warn.append(msg)
    # derived quantities (delta method in natural coordinates)
    derived = {}
    mvals = {s.name: nat[s.name] for s in specs if s.kind == "model"}
    if fam.derived is not None:
        base = fam.derived(mvals, m_ref)
        grads = {k: np.zeros(p) for k in base}
        for i, s in enumerate(eng.var):
            if s.kind != "model":
                continue
            hstep = 1e-6 * max(abs(nat[s.name]), 1e-300)
            v2 = dict(mvals)
            v2[s.name] = nat[s.name] + hstep
            d2 = fam.derived(v2, m_ref)
            for k in base:
                grads[k][i] = (d2[k] - base[k]) / hstep
        for k, val in base.items():
            gk = grads[k]
            derived[k] = (float(val), float(math.sqrt(max(gk @ cov @ gk, 0.0))))
    model = fam.build(mvals)
    N = max(ndata, 1)
    aic = N * math.log(max(chisqr, 1e-300) / N) + 2 * p
    bic = N * math.log(max(chisqr, 1e-300) / N) + math.log(N) * p
    units = {s.name: s.unit for s in specs}
    units.update(extra_units or {})
    res = cls(
        family=fam.name, model=model, params=dict(nat), stderr=stderr,
        init={s.name: s.start for s in specs},
        bounds={s.name: (s.lo, s.hi) for s in specs}, varied=names, covar=cov,
        correl=correl, derived=derived, chisqr=chisqr, redchi=redchi, aic=aic, bic=bic,
        p_value=float(stats.chi2.sf(chisqr, nfree)) if nfree > 0 else math.nan,
        ndata=ndata, nvarys=p, nfree=nfree, success=ok, message=str(msg), nfev=eng.nfev,
        residual=r, warnings=warn, method=method or "least_squares (trf)", fit_on=fit_on,
        labels=labels, scale_covar=scale_covar, _data=data, _separation=separation,
        _title=fam.title, _units=units, _problem=problem, _eng=eng, _u=np.array(u, float),
        _J=J, **extra)
    return _attach(res, segments)


def _attach(res, segments=None):
    """The residual diagnostics and covariance intervals of a new result."""
    from .intervals import compute_intervals
    res._segments = res._problem.segments if res._problem is not None else segments
    compute_intervals(res, "covariance", 0.95)
    return res


_INTERVALS = ("covariance", "profile", "bootstrap", "mcmc")


def _check_intervals(method, level):
    if method not in _INTERVALS:
        raise ValueError(f"intervals must be one of {', '.join(map(repr, _INTERVALS))}, got "
                         f"{method!r}")
    lv = float(level) if isinstance(level, (int, float, np.floating)) else math.nan
    if not 0 < lv < 1:
        raise ValueError(f"level must be in (0, 1), got {level!r}")
    return method, lv


def _check_backend(backend):
    if backend not in ("scipy", "lmfit"):
        raise ValueError(f"backend must be 'scipy' or 'lmfit', got {backend!r}")
    if backend == "lmfit":
        try:
            import lmfit  # noqa: F401
        except ImportError:
            raise ImportError("backend='lmfit' needs lmfit: pip install viscoimpact[fit] "
                              "(or pip install lmfit), or use backend='scipy'") from None


def fit(model, data, *, params=None, fixed=None, bounds=None, fit_on="force",
        separation="force", fit_shift=True, scale_covar=True, backend="scipy",
        max_nfev=None, timeout=None, intervals="covariance", level=0.95,
        interval_options=None, ringing=False):
    r"""Fit a model to the force (and/or displacement) history of one or
    several traces.

    Parameters
    ----------
    model : str, Family, type or model instance
        The model family: a name of :data:`FAMILIES` (``"kelvin-voigt"``,
        ``"maxwell"``, ``"standard-solid"``, ``"hertz"``, ``"hunt-crossley"``,
        ``"nonlinear-kelvin-voigt"``, ``"power-law-damped"``, ``"qlv"``), a model
        class, a model instance (its parameters are the starting values), or
        :meth:`Family.custom` for any other model.
    data : TraceAnalysis, TraceData or list of them
        Several traces (e.g. several drop heights) are fitted jointly with
        shared model parameters; each has its own mass, velocity and gravity.
    params : dict, optional
        Starting values (default: the instance's, else :func:`guess`).
    fixed : dict, optional
        Parameters held at the given values.
    bounds : dict, optional
        ``name -> (lower, upper)`` in natural units.  Defaults: exponents in
        [0.5, 6], fractions in (1e-6, 1 - 1e-6), other (positive) parameters
        within a factor 1000 of their starting value.
    fit_on : {"force", "displacement", "both"}
        The residuals: force samples weighted by the trace's noise (default),
        the integrated displacement weighted by its uncertainty, or both
        (the displacement errors are correlated: its chi-square is only a
        guide).
    separation : {"force", "overlap"}
        Separation convention of the model impacts.
    fit_shift : bool, optional
        Fit a time shift per trace (default True; the contact start of a
        sampled trace is known only to a fraction of a sample).
    scale_covar : bool, optional
        Scale the covariance by the reduced chi-square (lmfit's default).
    backend : {"scipy", "lmfit"}
        ``scipy.optimize.least_squares`` (default) or ``lmfit.minimize``.
    max_nfev : int, optional
        Maximum number of optimiser iterations' function evaluations.
    timeout : float, optional
        Stop after this many seconds [s] with the best parameters so far (a
        warning says so).
    intervals : {"covariance", "profile", "bootstrap", "mcmc"}
        How ``FitResult.intervals`` are made (see :meth:`FitResult.conf_interval`):
        from the covariance corrected for the residual autocorrelation
        (default, no extra model evaluations), the profile likelihood, a
        residual bootstrap that keeps the residuals' correlation (sieve AR), or
        ``emcee`` (``pip install viscoimpact[fit]``).
    level : float, optional
        Confidence level of the intervals, in (0, 1) (default 0.95).
    interval_options : dict, optional
        Passed to :meth:`FitResult.conf_interval` (``n_boot``, ``seed``,
        ``timeout``, ``steps``, ``estimator`` ("ar" or "hac": the covariance
        estimator)...).
    ringing : bool or "auto", optional
        Fit the sensor ringing of each trace's force as a nuisance term, a
        damped oscillation from the contact start
        (:mod:`~viscoimpact.identify.ringing`; parameters ``ringing_cos[j]``,
        ``ringing_sin[j]`` [N], ``ringing_freq[j]`` [Hz], ``ringing_zeta[j]``).
        The ringing starts at the model's contact start (``shift[j]``), with
        a smooth step over two samples.  The fit without it runs first and
        gives the starting values: the fit with it runs from two starts
        (:func:`~viscoimpact.identify.ringing.ringing_specs_from`) and, where
        the ringing is kept, is restarted along the principal axis of its
        covariance (:data:`HOPS`); the ``timeout`` applies to each of these
        fits.  ``"auto"``: keep the ringing only where it lowers
        the AICc by more than 10 (:data:`~viscoimpact.identify.ringing.EVIDENCE`;
        ``diagnostics["ringing"]`` says which was kept and by how much).
        Default False (``viscoimpact fit --ringing`` defaults to ``"auto"``).

    Returns
    -------
    FitResult

    Raises
    ------
    ValueError
        Unknown family or parameter, bad bounds or starting values, a model
        that cannot be evaluated at the start.
    """
    fam, inst = family_of(model)
    ds = _as_datasets(data)
    max_nfev, timeout = _limits(max_nfev, timeout)
    if fit_on not in ("force", "displacement", "both"):
        raise ValueError(f"fit_on must be 'force', 'displacement' or 'both', got {fit_on!r}")
    _separation(separation)
    _check_backend(backend)
    method, level = _check_intervals(intervals, level)
    ringing = _check_ringing(ringing, fit_on)
    if fit_on != "force":
        for i, d in enumerate(ds):
            if d.displacement is None:
                raise ValueError(f"fit_on={fit_on!r} needs the displacement of data[{i}] "
                                 f"(use a TraceAnalysis or give TraceData.displacement)")
    start = dict(inst or {})
    if params:
        start.update(params)
    missing = [n for n in fam.names if n not in start]
    if missing:
        g0 = guess(fam, ds)
        for n in missing:
            start[n] = g0[n]
    given = set(params or {}) | set(inst or {})
    specs = _specs_for(fam, start, fixed, bounds, given)
    if fit_shift:
        for j, d in enumerate(ds):
            tc = d.summary.get("duration", math.nan)
            lim = max(5.0 * d.dt, 0.25 * tc if math.isfinite(tc) else 0.0)
            specs.append(_Spec(f"shift[{j}]", "lin", 0.0, -lim, lim, True, "s", "shift", d.dt))
    plain = None
    spec_sets = [specs]
    if ringing:
        plain = fit(model, data, params=params, fixed=fixed, bounds=bounds, fit_on=fit_on,
                    separation=separation, fit_shift=fit_shift, scale_covar=scale_covar,
                    backend=backend, max_nfev=max_nfev, timeout=timeout)
        spec_sets = ringing_specs_from(plain, specs)
    # with ringing, its start is the model's contact start (origins None)
    origins = None if plain is not None else {}
    units = {f"shift[{j}]": "s" for j in range(len(ds))}
    units.update(ringing_units(len(ds)))

    def run(specs, origins, nfev=None):
        nfev = max_nfev if nfev is None else (nfev if max_nfev is None else min(nfev, max_nfev))
        prob = _Problem(fam, ds, fit_on, separation, specs, origins)
        eng = _Engine(specs, prob.evaluate, timeout)
        common = dict(ndata=prob.obs.size,
                      labels=[d.label or f"trace {j}" for j, d in enumerate(ds)],
                      fit_on=fit_on, m_ref=float(prob.m[0]), scale_covar=scale_covar,
                      data=ds, separation=separation, extra_units=units, problem=prob)
        if backend == "lmfit":
            return _run_lmfit(fam, eng, common, nfev)
        out = eng.run(nfev)
        return _finish(fam, eng, *out, **common)

    errors = (ValueError, RuntimeError, ArithmeticError, np.linalg.LinAlgError)
    try:
        if plain is None:
            res = run(specs, origins)
        else:
            # with ringing: a fit from each start, the best of them
            best, first = None, None
            for sp in spec_sets:
                try:
                    r1 = run(sp, origins)
                except errors as exc:
                    first = first or exc
                    continue
                if best is None or _better(r1, best[0]):
                    best = (r1, sp)
            if best is None:
                raise first
            res, sp = best
            # the restarts only for a ringing that will be kept (a white-noise trace
            # under "auto" costs no more fits than that)
            if ringing is True or _keeps(plain, res, ringing)[0]:
                res = _hop(res, sp, origins, run, errors)
    except errors as exc:
        if plain is None or ringing is True:
            raise
        # "auto": the fit without ringing stands, and says why
        res = plain
        res.diagnostics["ringing"] = {
            "mode": "auto", "fitted": False, "traces": {},
            "reason": "ringing not kept: its fit failed: "
                      + ((str(exc).splitlines() or [type(exc).__name__])[0][:200])}
        plain = None
    if plain is not None:
        res = ringing_choice(plain, res, ringing)
    # what the bootstrap's refit="full" reruns: this fit, on the result's parameter space
    if fit_on == "force":
        free = [n for n in fam.names if n not in (fixed or {})]
        res._refit = functools.partial(
            _refit_whole, model, params=params, fixed=fixed, separation=separation,
            bounds={n: res.bounds[n] for n in free if n in res.bounds}, fit_shift=fit_shift,
            scale_covar=scale_covar, backend=backend, max_nfev=max_nfev, fit_timeout=timeout,
            ringing=bool(res.diagnostics.get("ringing", {}).get("fitted", False)))
    if method != "covariance" or level != 0.95 or (interval_options or {}).get("estimator"):
        res.conf_interval(method, level, **(interval_options or {}))
    return res


def _refit_whole(model, data, timeout, *, fit_timeout=None, **options):
    """:func:`fit` of ``data`` with ``options`` and the shorter of two timeouts:
    the fit's own and what the interval's budget has left."""
    t = timeout if fit_timeout is None else min(fit_timeout, timeout or math.inf)
    return fit(model, data, timeout=t, **options)


#: Steps [principal standard deviations] of the restarts of :func:`_hop`.
HOPS = (-3.0, 3.0)


def _hop(res, specs, origins, run, errors):
    """The fit ``res`` (from ``specs``), restarted along the principal axis of
    its covariance (steps :data:`HOPS` of the axis' standard deviation) and
    replaced by the best restart that lowers the chi-square.

    Why: with a ringing term the least squares have several minima along the
    ridge of the model's shape against the ringing's first swing; a fit from
    one start ends in a minimum above another one on some traces (recovery
    study, Hunt--Crossley with ringing, seed 4086: n in [2.40, 2.75] from the
    starts alone, truth 3).  Measured on that study's first 120 Hunt--Crossley
    traces with ringing (seeds 4000--4119), coverage of n's 95 % interval:
    86.7 % without restarts, 89.2 % with steps of +-2 and +-4 in two rounds
    from four starts, 88.3 % with +-3 in one round from two starts (five fits
    per fit with ringing instead of up to thirteen), 87.5 % with these: restarts
    only from inside the bounds and with their evaluations capped (the cost of
    a wrong family's fit on the numpy path: power-law damped on a
    standard-solid trace 57 -> 8 s)."""
    import dataclasses
    cov = np.asarray(res._cov_eff, float) if res._cov_eff is not None else None
    if cov is None or not np.all(np.isfinite(cov)):
        return res
    w, V = np.linalg.eigh(0.5 * (cov + cov.T))
    if not w[-1] > 0:
        return res
    axis = V[:, -1] * math.sqrt(w[-1])
    eng = res._eng
    best = res
    for c in HOPS:
        u = np.asarray(res._u, float) + c * axis
        if not np.all((u > eng.lb) & (u < eng.ub)):
            continue        # beyond a bound: not a neighbouring minimum
        nat = eng.natural(u)
        sp = [dataclasses.replace(s, start=nat[s.name]) if s.vary and s.name in nat
              else s for s in specs]
        try:
            # a restart far along the axis can reach parameters where the model
            # is costly (power-law damped on a standard-solid trace, numpy path:
            # 99 s for one restart against 4 s for the fit): its evaluations are
            # capped at twice the fit's (nfev counts the Jacobian's rows)
            r = run(sp, origins, 2 * max(int(res.nfev or 0) // (res.nvarys + 1), 25))
        except errors:
            continue
        if _better(r, best) and r.chisqr < best.chisqr - 1e-6 * max(best.chisqr, 1.0):
            best = r
    return best


def _better(a, b):
    """Whether fit ``a`` is better than fit ``b``: a success over a failure,
    else the lower chi-square."""
    if bool(a.success) != bool(b.success):
        return bool(a.success)
    ca = a.chisqr if math.isfinite(a.chisqr) else math.inf
    cb = b.chisqr if math.isfinite(b.chisqr) else math.inf
    return ca < cb


class _Problem:
    """The residuals of one fit: the family, the traces, what is fitted.

    ``evaluate(rows)`` gives the weighted residuals ``(model - obs) * w`` of
    parameter rows (dicts), NaN rows where the model cannot be evaluated;
    ``segments`` are the slices of the residual vector that are contiguous in
    time (one per trace and fitted quantity), over which the residual
    autocorrelation is measured.  ``with_obs`` gives the same problem on other
    observations (the bootstrap)."""

    def __init__(self, fam, ds, fit_on, separation, specs=(), origins=None):
        self.fam, self.ds, self.fit_on, self.separation = fam, ds, fit_on, separation
        # the traces whose force carries a fitted ringing (identify.ringing)
        self.ringing = sorted({int(s.name.rpartition("[")[2][:-1]) for s in specs
                               if s.kind == "ringing"})
        self.force_segments = {}
        # start of each trace's ringing [s]; None: the model's contact start (shift[j])
        self.origins = None if origins is None else dict(origins)
        self.m = np.array([d.m for d in ds])
        self.v0 = np.array([d.v0 for d in ds])
        self.g = np.array([d.g for d in ds])
        obs, wts, self.segments = [], [], []
        i0 = 0
        for j, d in enumerate(ds):
            parts = []
            if fit_on in ("force", "both"):
                parts.append((d.force, 1.0 / d.sigma))
            if fit_on in ("displacement", "both"):
                parts.append((d.displacement, 1.0 / d.sigma_displacement))
            for y, w in parts:
                if y is d.force:
                    self.force_segments[j] = slice(i0, i0 + y.size)
                obs.append(y)
                wts.append(np.full(y.size, w))
                self.segments.append(slice(i0, i0 + y.size))
                i0 += y.size
        self.obs = np.concatenate(obs)
        self.wts = np.concatenate(wts)

    def with_obs(self, obs):
        """The same problem fitted to the observations ``obs`` (natural units)."""
        new = object.__new__(_Problem)
        new.__dict__.update(self.__dict__)
        new.obs = np.asarray(obs, float)
        return new

    def predict_rows(self, rows):
        """Model predictions (natural units) of parameter rows, NaN rows where
        the model cannot be evaluated, with the fitted ringing."""
        out = self._predict_model(rows)
        for j in self.ringing:
            seg, t = self.force_segments[j], self.ds[j].t
            for b, r in enumerate(rows):
                if self.origins is None:        # tied to the model's contact start
                    origin, ramp = r.get(f"shift[{j}]", 0.0), RAMP_SAMPLES * self.ds[j].dt
                else:
                    origin, ramp = self.origins.get(j, 0.0), 0.0
                out[b, seg] += ringing_term(t, origin, *(r[f"{k}[{j}]"] for k in RINGING_NAMES),
                                            ramp=ramp)
        return out

    def _predict_model(self, rows):
        # the compiled non-linear kernel: characteristics and histories of
        # every row in one call
        fast = _kernel_force_rows(self.fam, rows, self.ds, self.separation, self.fit_on)
        if fast is not None:
            return np.array(fast, float)
        names_m = self.fam.names
        keys = [tuple(r[n] for n in names_m) for r in rows]
        uniq = list(dict.fromkeys(keys))
        res = _impacts(self.fam, [dict(zip(names_m, k)) for k in uniq], self.m, self.v0,
                       self.g, self.separation)
        byk = dict(zip(uniq, res))
        if self.fit_on == "force":
            # the compiled non-linear kernel: every row's history in one call
            fast = _batched_force([byk[k] for k in keys],
                                  [[r.get(f"shift[{j}]", 0.0) for j in range(len(self.ds))]
                                   for r in rows], self.ds)
            if fast is not None:
                return np.array(fast, float)
        out = np.empty((len(rows), self.obs.size))
        for b, (r, k) in enumerate(zip(rows, keys)):
            row = byk[k]
            if row is None:
                out[b] = np.nan
                continue
            parts = []
            try:
                for j, d in enumerate(self.ds):
                    s = r.get(f"shift[{j}]", 0.0)
                    if self.fit_on in ("force", "both"):
                        parts.append(_history_at(row, d.t - s, j, "force"))
                    if self.fit_on in ("displacement", "both"):
                        parts.append(_history_at(row, d.displacement_t - s, j, "displacement"))
                out[b] = np.concatenate(parts)
            except (ValueError, RuntimeError, FloatingPointError):
                out[b] = np.nan
        return out

    def evaluate(self, rows):
        return (self.predict_rows(rows) - self.obs) * self.wts


def _lmfit_name(name):
    return "".join(c if c.isalnum() else "_" for c in name).strip("_")


def _run_lmfit(fam, eng, common, max_nfev, cls=FitResult, **extra):
    """Run lmfit.minimize on the engine's residuals.

    The lmfit parameters are the internal coordinates ``u_<name>`` (log,
    logit or scaled), and every natural parameter is an lmfit expression of
    its coordinate, so that lmfit's report and standard errors are in
    natural units."""
    import lmfit
    pars = lmfit.Parameters()
    nat = {}
    for k, s in enumerate(eng.var):
        base = _lmfit_name(s.name)
        un = f"u_{base}"
        lo = eng.lb[k] if math.isfinite(eng.lb[k]) else -np.inf
        hi = eng.ub[k] if math.isfinite(eng.ub[k]) else np.inf
        pars.add(un, value=float(eng.u0[k]), min=lo, max=hi)
        expr = {"log": f"exp({un})", "logit": f"1/(1+exp(-{un}))",
                "lin": f"{s.scale!r}*{un}"}[s.transform]
        pars.add(base, expr=expr)
        nat[s.name] = base

    def resid(p):
        u = np.array([p[f"u_{_lmfit_name(s.name)}"].value for s in eng.var])
        return eng.fun(u)

    kws = {"max_nfev": max_nfev} if max_nfev else {}
    try:
        mini = lmfit.Minimizer(resid, pars, scale_covar=common["scale_covar"])
        mres = mini.minimize(method="leastsq", **kws)
    except _FitStopped:                  # the timeout: the best parameters so far
        eng.timeout = None
        u = eng.best[1] if eng.best[1] is not None else eng.u0
        r, J = eng.fun(u), eng.jac(u)
        res = _finish(fam, eng, u, r, J, "stopped after the timeout", False, None, True,
                      method="lmfit.minimize (leastsq)", cls=cls, **common, **extra)
        res.lmfit_result = None
        return res
    eng.timeout = None
    u = np.clip(np.array([mres.params[f"u_{_lmfit_name(s.name)}"].value for s in eng.var]),
                eng.lb, eng.ub)
    r = eng.fun(u)
    J = eng.jac(u)
    res = _finish(fam, eng, u, r, J, mres.message, bool(mres.success), None, False,
                  method="lmfit.minimize (leastsq)", cls=cls, **common, **extra)
    for s in eng.var:
        pv = mres.params[nat[s.name]]
        if pv.stderr is not None and math.isfinite(pv.stderr):
            res.stderr[s.name] = float(pv.stderr)
    res.lmfit_result = mres
    res.lmfit_minimizer = mini
    return res
