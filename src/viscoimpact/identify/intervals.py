r"""Confidence intervals of fitted parameters that hold with correlated residuals.

:func:`compute_intervals` fills ``FitResult.intervals`` (``name -> (lower,
upper)``), ``interval_method``, ``level``, ``flags`` and ``combinations``
by one of four methods (all on the internal log/logit/linear scales of the
engine, so that intervals of positive parameters stay positive):

``"covariance"``
    :math:`\hat u \pm t_{(1+\ell)/2,\,\nu_e}\sqrt{C_{kk}}` with :math:`C` the
    sandwich covariance under the AR model of the residuals
    (:func:`~viscoimpact.identify.diagnostics.sandwich`; lmfit's scaled
    covariance for white residuals) and :math:`\nu_e = N_\mathrm{eff} - p`.
    The covariance estimator (``estimator=``): ``"ar"`` that sandwich;
    ``"hac"`` the Newey--West sandwich of the empirical score products
    (:func:`~viscoimpact.identify.diagnostics.hac`) with fixed-b quantiles;
    ``"max"`` (default, :data:`DEFAULT_ESTIMATOR`) the AR sandwich with each
    variance raised to the HAC one where the HAC 95 % interval is wider.  A
    stated standard uncertainty of v0 (``TraceData.v0_sd``) is propagated into
    every estimator (:func:`_v0_gradient`).
``"profile"``
    the profile :math:`\chi^2` of each parameter (the others refitted at each
    point) against :math:`\chi^2_{\min} + s^2 I_k c\, t^2` (:math:`s^2` the
    reduced :math:`\chi^2`, :math:`I_k` the parameter's variance inflation
    from the residual correlation, :math:`c` the variance correction of the
    covariance): it reproduces the covariance interval for
    a quadratic profile and follows the real one otherwise; a profile that
    stays below the threshold up to a bound is *flat*.
``"bootstrap"``
    the sieve bootstrap: the fitted model plus residuals simulated from their
    AR model with resampled (centred, variance-corrected) innovations, refitted
    ``n_boot`` times from the best fit; the intervals are the best fit plus or
    minus t times the bootstrap standard deviation on the internal scale (tail
    percentiles of a few dozen refits under-cover).  ``refit="full"``: each
    sample is fitted by the whole :func:`~viscoimpact.identify.fit` that made
    the result (its starts, the ringing's grid and restarts) instead of from the
    best fit, so that the spread includes the fit's jumps between the several
    minima of the least squares with a fitted ringing; its standard deviation is
    never taken below the covariance's.
``"mcmc"``
    ``emcee`` on the Gaussian likelihood whitened by the AR model, flat priors
    on the internal scales within the bounds; equal-tailed credible intervals.

Flags (``FitResult.flags``): a parameter within 2 % of its transformed range
from a bound is *at* it (the Kelvin--Voigt time shift 1.3 % from its bound
with a standard error of 8e-11 s is at its bound); relative errors beyond a
factor e (log scale) or 100 % (linear), flat profiles and correlations beyond
0.999 are *not identifiable*; for each group of parameters correlated beyond
0.99 the combination the data fix (the direction of least variance) is
reported, e.g. :math:`K x_*^n` of a power law with :math:`x_*` close to the
displacements of the contact.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np
from scipy import signal, stats

from .diagnostics import ar_model, fixed_b_quantile, hac, residual_diagnostics
from .engine import _Engine, _FitStopped, _fwd

__all__ = ["compute_intervals"]

#: Fraction of the transformed range within which a parameter is at its bound.
BOUND_FRACTION = 0.02
#: |correlation| beyond which a group's combination is reported / a parameter is unidentifiable.
COMBINATION_CORREL, UNIDENTIFIABLE_CORREL = 0.99, 0.999


def _nat(res, k, u):
    """Internal ``u`` of varied parameter ``k`` in natural units; at (or beyond) a
    bound the bound itself (exp(log(hi)) is not hi to the last bit)."""
    s, eng = res._eng.var[k], res._eng
    if u <= eng.lb[k] and math.isfinite(s.lo):
        return float(s.lo)
    if u >= eng.ub[k] and math.isfinite(s.hi):
        return float(s.hi)
    with np.errstate(over="ignore"):     # an endpoint beyond exp's range is inf
        return float(s.scale * _fwd(s.transform, u))


def _quantile(level, dof):
    return float(stats.t.ppf(0.5 + 0.5 * level, max(dof, 1.0)))


#: Covariance estimators of the ``"covariance"`` intervals (``estimator=``).
ESTIMATORS = ("ar", "hac", "max")
#: The default estimator (chosen by the recovery study, docs/identification.md §8).
DEFAULT_ESTIMATOR = "max"


def _v0_gradient(res):
    """d u / d v0_j (internal coordinates) of every trace j with a stated v0
    standard uncertainty: the implicit-function derivative of the least-squares
    solution, -(J^T J)^-1 J^T dr/dv0_j, dr/dv0_j by central differences (two
    residual evaluations per trace).  Returns [(j, sd_j, grad)]."""
    prob = res._problem
    if prob is None or res._J is None:
        return []
    out = []
    A = np.linalg.pinv(res._J.T @ res._J, rcond=1e-15)
    row = res._eng.natural(res._u)
    for j, d in enumerate(prob.ds):
        sd = float(getattr(d, "v0_sd", 0.0) or 0.0)
        if not (sd > 0 and math.isfinite(sd)):
            continue
        h = 1e-4 * abs(d.v0)
        rr = []
        for dv in (h, -h):
            ds = list(prob.ds)
            ds[j] = dataclasses.replace(d, v0=d.v0 + dv)
            pj = object.__new__(type(prob))
            pj.__dict__.update(prob.__dict__)
            pj.ds = ds
            pj.v0 = np.array([x.v0 for x in ds])
            rr.append(pj.evaluate([row])[0])
        dr = (rr[0] - rr[1]) / (2 * h)
        if not np.all(np.isfinite(dr)):
            continue
        out.append((j, sd, -A @ (res._J.T @ dr)))
    return out


def _covariance_part(res, estimator=None):
    """Diagnostics with the sandwich covariances (internal coordinates): the AR-model
    sandwich and the HAC (Newey-West) one, plus the v0 term; ``res._cov_eff`` is that
    of ``estimator`` (default :data:`DEFAULT_ESTIMATOR`)."""
    estimator = DEFAULT_ESTIMATOR if estimator is None else estimator
    if estimator not in ESTIMATORS:
        raise ValueError(f"estimator must be one of {', '.join(map(repr, ESTIMATORS))}, got "
                         f"{estimator!r}")
    scale = res.redchi if res.scale_covar else 1.0
    p = res.nvarys
    covs = {}
    if res._J is None or not math.isfinite(scale):
        dg = residual_diagnostics(res.residual, res._segments, res.nvarys)
        covs = {e: np.full((p, p), np.nan) for e in ESTIMATORS}
    else:
        dg = residual_diagnostics(res.residual, res._segments, res.nvarys, res._J, scale)
        cov = dg.pop("_cov_eff")
        white = dg.pop("_cov_white", None)
        # the residual variance of correlated noise: E chi2 = N s - tr(H Sigma) ~ s (N -
        # sum of the inflations), not s (N - p): the fit absorbs more of correlated noise
        N = res.ndata
        # never narrower than lmfit's scaled covariance (a chance negative correlation)
        infl = np.asarray(dg["inflation"], float)
        up = np.sqrt(np.where(infl < 1.0, 1.0 / infl, 1.0))
        cov = cov * np.outer(up, up)
        dg["inflation"] = [float(max(x, 1.0)) for x in infl]
        absorbed = float(np.sum(dg["inflation"]))
        if res.scale_covar and absorbed > p and N > p:
            fac = (N - p) / max(N - absorbed, 0.2 * N)
            cov = cov * fac
            dg["variance_correction"] = float(fac)
        cov = _with_baseline(res, cov, white, dg)
        covs["ar"] = cov
        if res._segments is not None and res.residual.size > p:
            ch, info = hac(res._J, res.residual, res._segments)
            d_w = np.diag(white)
            with np.errstate(divide="ignore", invalid="ignore"):
                ih = np.where(d_w > 0, np.diag(ch) / d_w, 1.0)
            info["inflation"] = [float(x) if math.isfinite(x) else 1.0 for x in ih]
            dg["hac"] = info
        else:                       # not a time series: the HAC is the white covariance
            ch = white
            dg["hac"] = {"bandwidth": 0.0, "b": 0.0, "inflation": [1.0] * p}
        covs["hac"] = ch
    dg.setdefault("inflation", [math.nan] * res.nvarys)
    dg["dof_eff"] = float(max(dg["n_eff"] - res.nvarys, 1.0))
    if "hac" in dg:
        # "max": the AR sandwich with each variance raised to the HAC one where that is
        # wider (95 % half-widths compared: t on N_eff - p against the fixed-b quantile)
        qa = _quantile(0.95, dg["dof_eff"])
        qh = fixed_b_quantile(dg["hac"]["b"], 0.95, dof=max(res.ndata - p, 1.0))
        with np.errstate(divide="ignore", invalid="ignore"):
            d = np.sqrt(np.diag(covs["hac"]) / np.diag(covs["ar"])) * qh / qa
        d = np.where(np.isfinite(d) & (d > 1.0), d, 1.0)
        covs["max"] = covs["ar"] * np.outer(d, d)
        dg["hac"]["max_factor"] = [float(x) for x in d]
    else:
        covs["max"] = covs["ar"]
    # the impact velocity's standard uncertainty (v0 fixed in the fit): propagated
    try:
        grads = _v0_gradient(res) if res._J is not None else []
    except (ValueError, RuntimeError, ArithmeticError):
        grads = []
    if grads:
        extra = sum(sd * sd * np.outer(g, g) for _, sd, g in grads)
        covs = {e: c + extra for e, c in covs.items()}
        # v0_sd [m/s] per trace; the variance added on the internal scale of each parameter
        dg["v0_propagated"] = {"sd": {f"trace {j}": sd for j, sd, _ in grads},
                               "variance": {s.name: float(extra[k, k])
                                            for k, s in enumerate(res._eng.var)}}
    dg["covariance_estimator"] = estimator
    res._cov_alt = covs
    res._cov_eff = covs[estimator]
    res.diagnostics = dg


def _baseline_model(res):
    """The AR model of the noise before the impact of every trace of the fit
    (weighted like the residuals), or None: the traces' ``baseline_noise``."""
    from .diagnostics import ar_model
    ds = res._data or []
    parts = [np.asarray(d.baseline_noise, float) / d.sigma for d in ds
             if getattr(d, "baseline_noise", None) is not None]
    if len(parts) != len(ds) or not parts:
        return None
    segs, i0 = [], 0
    for b in parts:
        segs.append(slice(i0, i0 + b.size))
        i0 += b.size
    x = np.concatenate(parts)
    x = x - np.concatenate([np.full(b.size, b.mean()) for b in parts])
    return ar_model(x, segs)


def _with_baseline(res, cov, white, dg):
    r"""The AR sandwich ``cov`` with each variance raised to the one under the
    noise measured before the impact, where that is wider.

    The AR model of the residuals is biased towards white noise when the fit
    absorbs part of the noise's slow content (a flexible model, a fitted
    ringing: on the recovery study's AR(1) noise of lag-1 0.7 the residuals
    of a fit with ringing showed 0.07--0.3).  The noise before the impact has
    not been fitted: its AR model gives the sandwich :math:`A J^T\Sigma_b J A`
    with :math:`\Sigma_b` its autocovariance (in the units of the weights),
    the covariance of the least-squares estimate under that noise.  The
    inflations, :math:`N_\mathrm{eff}` and the degrees of freedom follow the
    raised variances (``diagnostics["baseline_noise"]``)."""
    from .diagnostics import _segments, ar_autocorr, sandwich
    ar = _baseline_model(res)
    if ar is None or res._segments is None or not ar["gamma0"] > 0:
        return cov
    segs = _segments(res.residual.size, res._segments)
    longest = max(s.stop - s.start for s in segs)
    from .diagnostics import _n_lags
    rho = ar_autocorr(ar["phi"], _n_lags(ar["phi"], longest))
    cov_b, _ = sandwich(res._J, segs, rho, ar["gamma0"])
    with np.errstate(divide="ignore", invalid="ignore"):
        d = np.sqrt(np.diag(cov_b) / np.diag(cov))
    d = np.where(np.isfinite(d) & (d > 1.0), d, 1.0)
    dg["baseline_noise"] = {"order": ar["order"], "rho1": ar["rho1"],
                            "variance": float(ar["gamma0"]),
                            "factor": [float(x) for x in d]}
    if np.all(d == 1.0):
        return cov
    # the inflation over the white covariance s A (s = the scale of the residuals)
    d_w = np.diag(white)
    infl = [float(x) * float(di) ** 2 for x, di in zip(dg["inflation"], d)]
    dg["inflation"] = infl
    N = res.ndata
    gm = float(np.exp(np.mean(np.log(np.maximum(infl, 1e-300))))) if infl else 1.0
    dg["n_eff"] = float(min(N, N / gm)) if gm > 0 and np.all(d_w > 0) else dg["n_eff"]
    return cov * np.outer(d, d)


def _scale(res, level):
    """(quantile, per-parameter variance factor over s^2 (J^T J)^-1_kk) of the
    intervals of the current estimator (used by the profile threshold and the
    bootstrap as well as the covariance intervals)."""
    dg = res.diagnostics
    p = res.nvarys
    if dg.get("covariance_estimator") == "hac":
        h = dg["hac"]
        q = fixed_b_quantile(h["b"], level, dof=max(res.ndata - p, 1.0))
        fac = list(h["inflation"])
    else:
        q = _quantile(level, dg["dof_eff"])
        c = dg.get("variance_correction", 1.0)
        fac = [(x if math.isfinite(x) else 1.0) * c for x in dg["inflation"]]
        if dg.get("covariance_estimator") == "max" and "max_factor" in dg.get("hac", {}):
            fac = [f * d * d for f, d in zip(fac, dg["hac"]["max_factor"])]
    for k, f in enumerate(_v0_share(res)):
        if 0.0 < f < 1.0:
            fac[k] /= (1.0 - f)
    return q, fac


def _v0_share(res):
    """The share of the propagated v0 variance in each parameter's variance."""
    var = res.diagnostics.get("v0_propagated", {}).get("variance", {})
    out = []
    for k, s in enumerate(res._eng.var):
        c = res._cov_eff[k, k]
        out.append(float(var.get(s.name, 0.0) / c) if c > 0 else 0.0)
    return out


def _cov_intervals(res, level):
    q, _ = _scale(res, level)
    out = {}
    for k, s in enumerate(res._eng.var):
        sd = math.sqrt(res._cov_eff[k, k]) if res._cov_eff[k, k] >= 0 else math.nan
        u = res._u[k]
        if not math.isfinite(sd):
            out[s.name] = (math.nan, math.nan)
            continue
        lo = max(u - q * sd, res._eng.lb[k])
        hi = min(u + q * sd, res._eng.ub[k])
        out[s.name] = (_nat(res, k, lo), _nat(res, k, hi))
    return out, {}


# ---------------------------------------------------------------------------
# refits (profile, bootstrap)
# ---------------------------------------------------------------------------
def _refit(res, prob, u_start, fixed_k=None, fixed_u=None, deadline=None, tol=1e-8):
    """Refit of ``prob`` from internal ``u_start`` with varied parameter
    ``fixed_k`` held at internal ``fixed_u``; returns (u_full, chisqr)."""
    eng0 = res._eng
    nat = eng0.natural(u_start)
    specs = []
    for s in eng0.specs:
        s2 = dataclasses.replace(s, start=nat[s.name])
        specs.append(s2)
    if fixed_k is not None:
        name = eng0.var[fixed_k].name
        for s2 in specs:
            if s2.name == name:
                s2.vary = False
                s2.start = _nat(res, fixed_k, fixed_u)
    timeout = None
    if deadline is not None:
        timeout = deadline - time.monotonic()
        if timeout <= 0:
            raise _FitStopped()
    if not any(s.vary for s in specs):
        r = prob.evaluate([{s.name: s.start for s in specs}])[0]
        return np.array([fixed_u]), float(np.dot(r, r))
    eng = _Engine(specs, prob.evaluate, timeout)
    u, r, _, _, _, _, stopped = eng.run(None, ftol=tol, xtol=tol, gtol=tol, final_jac=False)
    if stopped:
        raise _FitStopped()
    full = np.empty(len(eng0.var))
    j = 0
    for k, s in enumerate(eng0.var):
        if k == fixed_k:
            full[k] = fixed_u
        else:
            full[k] = u[j]
            j += 1
    return full, float(np.dot(r, r))


def _ridge(res, k):
    """The linear prediction of the other parameters' optimum per unit of
    parameter ``k`` (internal scale): column ``k`` of the covariance over its
    diagonal, zeros where it is not finite."""
    cov = np.asarray(res._cov_eff, float)
    if not (cov[k, k] > 0) or not np.all(np.isfinite(cov[:, k])):
        return np.zeros(cov.shape[0])
    return cov[:, k] / cov[k, k]


def _refit_along(res, prob, start, k, u_k, slope, thr, deadline):
    """The profile's refit at ``u_k``: from ``start`` moved along the ridge
    (``slope``, :func:`_ridge`), and, where that ends past the threshold
    ``thr`` of the chi-square, also from ``start`` itself; the lower
    chi-square wins.

    Why: with a correlation of 0.999 (the stiffness and exponent of a
    power law) a refit started off the ridge can end in another minimum, far
    above the profile: in the recovery study (Hunt--Crossley with ringing,
    seed 4020) the profile of n closed to [4.011, 4.027] around the fit's
    4.019, its covariance interval [3.02, 5.02]."""
    eng = res._eng
    moved = start + slope * (u_k - start[k])
    ok = (np.all(np.isfinite(moved)) and np.any(moved != start)
          and np.all((moved > eng.lb) & (moved < eng.ub)))
    best, err = None, None
    for u0 in ([moved] if ok else []) + [start]:
        try:
            uf, c = _refit(res, prob, u0, k, u_k, deadline)
        except (ValueError, RuntimeError, ArithmeticError) as exc:
            err = exc
            continue
        if best is None or c < best[1]:
            best = (uf, c)
        if best[1] - res.chisqr < thr:
            break
    if best is None:
        raise err
    return best


def _needs_problem(res, method):
    if res._problem is None:
        raise ValueError(f"intervals={method!r} needs refits to the traces; this result "
                         f"({res.family}, summary data) has only 'covariance'")


def _profile(res, level, deadline, max_points=12):
    _needs_problem(res, "profile")
    prob = res._problem
    q, fac = _scale(res, level)
    s2 = res.redchi if res.scale_covar else 1.0
    out, flags = {}, {}
    for k, s in enumerate(res._eng.var):
        # the same scale as the covariance intervals (inflation and variance correction,
        # or the HAC inflation and fixed-b quantile; the v0 share)
        thr = s2 * fac[k] * q * q
        sd = math.sqrt(res._cov_eff[k, k]) if res._cov_eff[k, k] > 0 else math.nan
        lb, ub = res._eng.lb[k], res._eng.ub[k]
        span = ub - lb if math.isfinite(ub - lb) else 10.0
        if not (math.isfinite(sd) and sd > 0):
            sd = 0.05 * span
        sd = min(sd, 0.5 * span)
        slope = _ridge(res, k)
        ends = []
        for side in (-1.0, 1.0):
            bound = lb if side < 0 else ub
            u_prev, c_prev, start = res._u[k], 0.0, res._u
            delta = q * sd
            end, why = None, None
            for _ in range(max_points):
                u_try = res._u[k] + side * delta
                at_bound = (u_try - bound) * side >= 0
                if at_bound:
                    u_try = bound
                try:
                    uf, c = _refit_along(res, prob, start, k, u_try, slope, thr, deadline)
                except _FitStopped:
                    end, why = res._u[k] + side * q * sd, "timeout"
                    break
                except (ValueError, RuntimeError, ArithmeticError):
                    # the model cannot be evaluated there (a step far along a flat
                    # direction): halve the step; the end is the last point it could be
                    if abs(u_try - u_prev) > 0.05 * sd:       # to 5 % of a std error
                        delta = 0.5 * (abs(u_try - res._u[k]) + abs(u_prev - res._u[k]))
                        continue
                    end, why = u_prev, "unevaluable"
                    break
                dc = c - res.chisqr
                if dc < -1e-6 * max(res.chisqr, 1.0):
                    flags.setdefault(s.name, []).append(
                        "the profile found a lower chi-square than the fit: the fit was "
                        "not at its minimum")
                if dc > 4.0 * thr and abs(u_try - u_prev) > 0.05 * sd:
                    # far past the threshold (a curved ridge): a shorter step, so that
                    # the interpolation below spans at most twice the threshold's root
                    delta = 0.5 * (abs(u_try - res._u[k]) + abs(u_prev - res._u[k]))
                    continue
                if dc >= thr:
                    # sqrt(delta chi2) is nearly linear in u: interpolate
                    a, b = math.sqrt(max(c_prev, 0.0)), math.sqrt(dc)
                    f = (math.sqrt(thr) - a) / (b - a) if b > a else 1.0
                    end = u_prev + f * (u_try - u_prev)
                    break
                if at_bound:
                    end, why = bound, "flat"
                    break
                u_prev, c_prev, start = u_try, max(dc, 0.0), uf
                grow = math.sqrt(thr / dc) if dc > 0 else 4.0
                delta = abs(u_try - res._u[k]) * min(max(grow, 1.2), 4.0)
            if end is None:
                end, why = u_prev + side * 0.0, "unresolved"
            ends.append((end, why))
        (lo, why_lo), (hi, why_hi) = ends
        out[s.name] = (_nat(res, k, lo), _nat(res, k, hi))
        for side, why in (("lower", why_lo), ("upper", why_hi)):
            if why == "flat":
                flags.setdefault(s.name, []).append(
                    f"flat profile: the chi-square stays within the threshold up to the "
                    f"{side} bound")
            elif why == "timeout":
                flags.setdefault(s.name, []).append(
                    f"profile stopped at the timeout: the {side} end is the covariance one")
            elif why == "unevaluable":
                flags.setdefault(s.name, []).append(
                    f"the model cannot be evaluated beyond the {side} end of the profile: "
                    f"the interval ends there and may be too short")
            elif why == "unresolved":
                flags.setdefault(s.name, []).append(
                    f"the profile did not reach the threshold on the {side} side in "
                    f"{max_points} points (interval end is the last point)")
    return out, flags


#: What a bootstrap sample is refitted by (``refit=``).
REFITS = ("local", "full")


def _bootstrap(res, level, deadline, n_boot=200, seed=None, refit="local"):
    _needs_problem(res, "bootstrap")
    n_boot = int(n_boot)
    if n_boot < 10:
        raise ValueError(f"n_boot must be >= 10, got {n_boot!r}")
    if refit not in REFITS:
        raise ValueError(f"refit must be one of {', '.join(map(repr, REFITS))}, got {refit!r}")
    if refit == "full" and getattr(res, "_refit", None) is None:
        raise ValueError("refit='full' needs a result of identify.fit() fitted to the force "
                         "(it reruns that fit on each bootstrap sample)")
    prob = res._problem
    segs = res._segments
    r = res.residual
    ar = ar_model(r, segs)
    phi = ar["phi"]
    a = np.r_[1.0, -phi]
    innov = []
    for sg in segs:
        e = signal.lfilter(a, [1.0], r[sg])[phi.size:]
        innov.append(e)
    innov = np.concatenate(innov)
    innov = innov - innov.mean()
    nfree = max(res.nfree, 1)
    innov = innov * math.sqrt(r.size / nfree)
    noise = "the residuals' AR model"
    if refit == "full":
        # the noise before the impact where its long-run variance is the larger (as the
        # covariance, _with_baseline): a fit with a ringing absorbs the slow part of the
        # noise, and its residuals' AR model is near white
        base = _baseline_innovations(res)
        if base is not None and _long_run(*base) > _long_run(phi, innov):
            phi, innov = base
            a = np.r_[1.0, -phi]
            noise = "the AR model of the noise before the impact"
    pred = prob.obs + r / prob.wts
    rng = np.random.default_rng(seed)
    burn = 50 + 10 * phi.size
    samples = []
    for _ in range(n_boot):
        rs = np.empty(r.size)
        for sg in segs:
            n = sg.stop - sg.start
            e = rng.choice(innov, n + burn)
            rs[sg] = signal.lfilter([1.0], a, e)[burn:]
        obs = pred - rs / prob.wts
        if refit == "full":
            if deadline is not None and time.monotonic() >= deadline:
                break
            u = _refit_full(res, prob, obs, deadline)
            if u is not None:
                samples.append(u)
            continue
        try:
            u, _ = _refit(res, prob.with_obs(obs), res._u, deadline=deadline)
        except _FitStopped:
            break
        except ValueError:
            continue
        samples.append(u)
    if len(samples) < 10:
        raise ValueError(f"the bootstrap made only {len(samples)} refits (timeout?): too few "
                         f"for {level:g} intervals")
    U = np.array(samples)
    out, flags = {}, {}
    # the bootstrap spread on the internal scale, with the t quantile and the
    # variance correction of the covariance: percentiles of a few dozen refits
    # under-cover (measured: 86 % at 95 % with white noise and 50 refits)
    q, _ = _scale(res, level)
    c = math.sqrt(res.diagnostics.get("variance_correction", 1.0))
    if res.diagnostics.get("covariance_estimator") == "hac":
        c = 1.0
    v0 = res.diagnostics.get("v0_propagated", {}).get("variance", {})
    for k, s in enumerate(res._eng.var):
        col = U[:, k][np.isfinite(U[:, k])]
        sd = float(np.std(col, ddof=1)) * c if col.size >= 2 else math.nan
        # the v0 term is not in the refits: added in quadrature
        sd = math.sqrt(sd * sd + v0.get(s.name, 0.0))
        if refit == "full":
            # never narrower than the covariance interval: a few dozen refits of a
            # noise model estimated from the residuals can come out narrower than the
            # curvature says (the covariance also has the noise before the impact, §6)
            cov_sd = math.sqrt(res._cov_eff[k, k]) if res._cov_eff[k, k] > 0 else 0.0
            if cov_sd > sd:
                sd = cov_sd
            elif cov_sd > 0 and sd > 1.5 * cov_sd:
                flags.setdefault(s.name, []).append(
                    f"the refitted fits spread {sd / cov_sd:.3g} times the covariance's "
                    f"standard error: the least squares have several minima")
        lo = max(res._u[k] - q * sd, res._eng.lb[k])
        hi = min(res._u[k] + q * sd, res._eng.ub[k])
        out[s.name] = (_nat(res, k, lo), _nat(res, k, hi))
    res._samples = U
    res.diagnostics["bootstrap"] = {"refit": refit, "noise": noise, "refits": len(samples)}
    return out, flags, len(samples)


def _long_run(phi, innov):
    """Long-run variance (spectral density at zero) of the AR process with
    coefficients ``phi`` driven by ``innov``."""
    den = 1.0 - float(np.sum(phi))
    return float(np.var(innov)) / (den * den) if abs(den) > 1e-12 else math.inf


def _baseline_innovations(res):
    """(phi, centred innovations) of the AR model of the noise before the impact
    of every trace (weighted like the residuals), or None."""
    ar = _baseline_model(res)
    if ar is None or not ar["gamma0"] > 0:
        return None
    phi = np.asarray(ar["phi"], float)
    a = np.r_[1.0, -phi]
    parts = []
    for d in res._data:
        b = np.asarray(d.baseline_noise, float) / d.sigma
        parts.append(signal.lfilter(a, [1.0], b - b.mean())[phi.size:])
    e = np.concatenate(parts)
    return (phi, e - e.mean()) if e.size >= 8 else None


def _refit_full(res, prob, obs, deadline):
    """One bootstrap sample ``obs`` fitted by the whole :func:`fit` that made
    ``res`` (its starts, the ringing's grid and restarts: ``res._refit``), as
    internal coordinates of ``res``'s varied parameters (NaN where the refit
    has no such parameter), or None where the refit fails."""
    ds = [dataclasses.replace(d, force=np.array(obs[prob.force_segments[j]], float),
                              summary={}) for j, d in enumerate(res._data)]
    timeout = None if deadline is None else max(deadline - time.monotonic(), 1e-3)
    try:
        rb = res._refit(ds, timeout)
    except (ValueError, RuntimeError, ArithmeticError, np.linalg.LinAlgError):
        return None
    if not rb.success:
        return None
    pos = {s.name: i for i, s in enumerate(rb._eng.var)}
    return np.array([rb._u[pos[s.name]] if s.name in pos else math.nan
                     for s in res._eng.var])


def _mcmc(res, level, deadline, walkers=None, steps=600, burn=None, seed=None):
    _needs_problem(res, "mcmc")
    try:
        import emcee
    except ImportError:
        raise ImportError("intervals='mcmc' needs emcee: pip install viscoimpact[fit] (or pip "
                          "install emcee)") from None
    prob = res._problem
    segs = res._segments
    ar = ar_model(res.residual, segs)
    phi = ar["phi"]
    a = np.r_[1.0, -phi]
    nfree = max(res.nfree, 1)
    s2 = ar["sigma2"] * res.residual.size / nfree
    p = len(res._eng.var)
    walkers = int(walkers or max(2 * p + 2, 8))
    walkers += walkers % 2
    steps = int(steps)
    burn = int(steps // 3 if burn is None else burn)
    if not 0 <= burn < steps:
        raise ValueError(f"burn must be in [0, steps), got burn={burn!r}, steps={steps!r}")
    lb, ub = res._eng.lb, res._eng.ub

    def log_prob(U):
        U = np.atleast_2d(U)
        out = np.full(U.shape[0], -np.inf)
        ok = np.all((U > lb) & (U < ub), axis=1)
        if ok.any():
            R = prob.evaluate([res._eng.natural(u) for u in U[ok]])
            vals = []
            for row in R:
                if not np.all(np.isfinite(row)):
                    vals.append(-np.inf)
                    continue
                w = sum(float(np.sum(signal.lfilter(a, [1.0], row[sg])[phi.size:] ** 2))
                        for sg in segs)
                vals.append(-0.5 * w / s2)
            out[ok] = vals
        return out

    rng = np.random.default_rng(seed)
    sd = np.sqrt(np.clip(np.diag(res._cov_eff), 1e-24, None))
    sd = np.where(np.isfinite(sd), sd, 1e-3)
    # the walkers start in a small ball shaped like the covariance: strongly correlated
    # parameters (K and n of a power law) get walkers along their valley
    try:
        L = np.linalg.cholesky(res._cov_eff + 1e-12 * np.diag(sd * sd))
        p0 = res._u + 0.1 * rng.standard_normal((walkers, p)) @ L.T
    except np.linalg.LinAlgError:
        p0 = res._u + 0.1 * sd * rng.standard_normal((walkers, p))
    # inside the bounds (an infinite bound as it is: -inf + 1e-9 * inf was NaN)
    with np.errstate(invalid="ignore"):
        lo_in = np.where(np.isfinite(lb), lb + 1e-9 * (1 + np.abs(lb)), -np.inf)
        hi_in = np.where(np.isfinite(ub), ub - 1e-9 * (1 + np.abs(ub)), np.inf)
    p0 = np.clip(p0, lo_in, hi_in)
    sampler = emcee.EnsembleSampler(walkers, p, log_prob, vectorize=True)
    sampler._random = np.random.RandomState(int(rng.integers(2 ** 31)))   # reproducible
    # The time budget is checked between steps, not raised inside log_prob:
    # emcee prints the traceback of any exception of the log-probability before
    # re-raising it (the command line printed 7 lines of it before its one-line
    # error; fuzz `fit` entry).  A step costs one vectorised solve of the walkers.
    # (emcee's check of the initial state refuses a ball with a condition number
    # above 1e8, which correlated parameters give by nature)
    for _ in sampler.sample(p0, iterations=steps, progress=False,
                            skip_initial_state_check=True):
        if deadline is not None and time.monotonic() > deadline:
            break
    done = sampler.iteration
    if done <= burn + 10:
        raise ValueError(f"the MCMC ran only {done} steps (timeout?): too few after a burn-in "
                         f"of {burn}")
    chain = sampler.get_chain(discard=burn, flat=True)[: (done - burn) * walkers]
    out = {}
    for k, s in enumerate(res._eng.var):
        lo, hi = np.quantile(chain[:, k], [0.5 - 0.5 * level, 0.5 + 0.5 * level])
        out[s.name] = (_nat(res, k, lo), _nat(res, k, hi))
    res._samples = chain
    return out, {}, done


# ---------------------------------------------------------------------------
# flags and identifiable combinations
# ---------------------------------------------------------------------------
def _correlation(cov):
    sd = np.sqrt(np.clip(np.diag(cov), 0, None))
    with np.errstate(divide="ignore", invalid="ignore"):
        c = cov / np.outer(sd, sd)
    return np.where(np.isfinite(c), c, 0.0)


def _flags(res, intervals, extra):
    eng = res._eng
    flags = {s.name: [] for s in eng.var}
    for name, fl in extra.items():
        flags[name].extend(fl)
    cov = res._cov_eff
    C = _correlation(cov)
    singular = any("singular" in w for w in res.warnings)
    for k, s in enumerate(eng.var):
        u, lb, ub = res._u[k], eng.lb[k], eng.ub[k]
        span = ub - lb
        tol = BOUND_FRACTION * span if math.isfinite(span) else 1e-4 * max(1.0, abs(u))
        sd = math.sqrt(cov[k, k]) if cov[k, k] >= 0 else math.nan
        for side, d, b in (("lower", u - lb, s.lo), ("upper", ub - u, s.hi)):
            if math.isfinite(d) and d <= tol:
                flags[s.name].append(f"at {side} bound ({b:.6g} {s.unit}): the data do not "
                                     f"fix it inside the bounds")
        lo, hi = intervals.get(s.name, (math.nan, math.nan))
        v = res.params[s.name]
        if not any(f.startswith("at ") for f in flags[s.name]):
            for side, end, b in (("lower", lo, s.lo), ("upper", hi, s.hi)):
                if math.isfinite(end) and math.isfinite(b) and end == b:
                    flags[s.name].append(f"interval limited by the {side} bound")
        if s.transform in ("log", "logit"):
            big = math.isfinite(sd) and sd > 1.0
            rel = f"a factor {math.exp(sd):.3g}" if math.isfinite(sd) and sd < 700 else "huge"
        else:
            # relative to the parameter's own scale where the value is near zero (a
            # time shift of a fraction of a sample: 0.5 us +/- 0.9 us is identified
            # to a few % of the 20 us sample, not "183 %")
            ref = max(abs(v), abs(s.scale))
            rs = abs(s.scale * sd) / ref if ref else math.inf
            big = math.isfinite(sd) and rs > 1.0
            rel = f"{100 * rs:.3g} %"
        partners = [eng.var[j].name for j in range(len(eng.var))
                    if j != k and abs(C[k, j]) >= UNIDENTIFIABLE_CORREL]
        if singular or big or (not math.isfinite(sd)):
            flags[s.name].append(f"not identifiable: relative error {rel}" if not singular
                                 else "not identifiable: singular Jacobian")
        elif partners:
            flags[s.name].append("not identifiable alone: correlation beyond 0.999 with "
                                 + ", ".join(partners) + " (see the identifiable combination)")
    res.flags = {k: v for k, v in flags.items() if v}
    res.combinations = _combinations(res, C)


def _combinations(res, C):
    eng = res._eng
    p = len(eng.var)
    adj = np.abs(C) >= COMBINATION_CORREL
    seen, groups = set(), []
    for i in range(p):
        if i in seen:
            continue
        stack, grp = [i], []
        while stack:
            j = stack.pop()
            if j in seen:
                continue
            seen.add(j)
            grp.append(j)
            stack += [m for m in range(p) if adj[j, m] and m not in seen and m != j]
        if len(grp) > 1:
            groups.append(sorted(grp))
    out = []
    for grp in groups:
        # coordinates: ln(theta) for log/logit (logit for fractions), theta for linear
        D = np.array([eng.var[j].scale if eng.var[j].transform == "lin" else 1.0 for j in grp])
        cov = res._cov_eff[np.ix_(grp, grp)] * np.outer(D, D)
        if not np.all(np.isfinite(cov)):
            continue
        w, V = np.linalg.eigh(cov)
        v = V[:, 0]
        logs = [i for i, j in enumerate(grp) if eng.var[j].transform != "lin"]
        ref = max(logs, key=lambda i: abs(v[i])) if logs else int(np.argmax(np.abs(v)))
        v = v / v[ref]
        coords = np.array([res.params[eng.var[j].name] if eng.var[j].transform == "lin"
                           else res._u[j] for j in grp])
        val_log = float(np.dot(v, coords))
        terms, xs = [], {}
        for i, j in enumerate(grp):
            s = eng.var[j]
            if abs(v[i]) < 1e-3:           # a negligible term of the combination
                continue
            if s.transform == "lin":
                x = math.exp(v[i]) if abs(v[i]) < 700 else math.inf
                xs[s.name] = x
                terms.append(f"({x:.4g})^{s.name}")
            elif s.transform == "logit":
                terms.append(f"(g/(1-g))^{v[i]:.3g} [g = {s.name}]")
            else:
                terms.append(s.name if abs(v[i] - 1) < 1e-9 else f"{s.name}^{v[i]:.4g}")
        sd_comb = math.sqrt(max(w[0], 0.0))
        sd_each = [math.sqrt(max(cov[i, i], 0.0)) * abs(v[i]) for i in range(len(grp))]
        out.append({"params": [eng.var[j].name for j in grp],
                    "expression": " * ".join(terms),
                    "coefficients": {eng.var[j].name: float(v[i]) for i, j in enumerate(grp)},
                    "bases": xs,
                    "value": math.exp(val_log) if abs(val_log) < 700 else math.inf,
                    "relative_error": float(math.expm1(sd_comb)) if sd_comb < 700 else math.inf,
                    "gain": float(max(sd_each) / sd_comb) if sd_comb > 0 else math.inf})
    return out


def compute_intervals(res, method="covariance", level=0.95, *, timeout=None, estimator=None,
                      **options):
    """Fill ``res.intervals``, ``interval_method``, ``level``, ``flags``,
    ``combinations`` (and ``diagnostics``) by ``method``; see the module
    docstring.  ``options``: ``n_boot``, ``seed`` (bootstrap); ``walkers``,
    ``steps``, ``burn``, ``seed`` (mcmc); ``max_points`` (profile);
    ``timeout`` [s] of the whole computation; ``estimator`` (``"ar"`` or
    ``"hac"``, default the result's current one) the covariance that scales
    the covariance and profile intervals and the bootstrap."""
    if not res.diagnostics or "dof_eff" not in res.diagnostics or res._cov_alt is None:
        _covariance_part(res, estimator)
    elif estimator is not None and estimator != res.diagnostics.get("covariance_estimator"):
        if estimator not in ESTIMATORS:
            raise ValueError(f"estimator must be one of {', '.join(map(repr, ESTIMATORS))}, "
                             f"got {estimator!r}")
        res._cov_eff = res._cov_alt[estimator]
        res.diagnostics["covariance_estimator"] = estimator
    deadline = None if timeout is None else time.monotonic() + float(timeout)
    dg = res.diagnostics
    corr = (f"AR({dg['ar_order']}) residual model, N_eff = {dg['n_eff']:.4g} of {res.ndata}"
            if res._segments is not None else "independent residuals")
    if dg.get("covariance_estimator") == "hac":
        corr = (f"HAC Newey-West, Bartlett bandwidth {dg['hac']['bandwidth']:.3g} samples, "
                f"fixed-b quantile (b = {dg['hac']['b']:.3g})")
    elif dg.get("covariance_estimator") == "max" and res._segments is not None:
        corr += (f"; each variance at least the HAC Newey-West one (bandwidth "
                 f"{dg['hac']['bandwidth']:.3g} samples, fixed-b)")
    if dg.get("v0_propagated"):
        corr += "; v0 uncertainty propagated"
        dg["v0_propagated"]["share"] = {s.name: f for s, f in zip(res._eng.var, _v0_share(res))}
    if method == "covariance":
        iv, extra = _cov_intervals(res, level)
        desc = (f"covariance (sandwich, {corr}; t on {dg['dof_eff']:.4g} dof)"
                if dg.get("covariance_estimator") != "hac" else f"covariance ({corr})")
    elif method == "profile":
        iv, extra = _profile(res, level, deadline, **options)
        desc = f"profile likelihood (threshold scaled for the {corr})"
    elif method == "bootstrap":
        iv, extra, n = _bootstrap(res, level, deadline, **options)
        if options.get("refit", "local") == "full":
            desc = (f"sieve bootstrap ({n} refits, each by the whole fit; noise from "
                    f"{dg['bootstrap']['noise']}; never narrower than the covariance, "
                    f"{corr})")
        else:
            desc = f"sieve bootstrap ({n} refits; {corr})"
    elif method == "mcmc":
        iv, extra, n = _mcmc(res, level, deadline, **options)
        desc = f"mcmc (emcee, {n} steps; likelihood whitened by the {corr})"
    else:  # pragma: no cover - checked by the caller
        raise ValueError(f"unknown interval method {method!r}")
    res.intervals = iv
    res.interval_method = desc
    res.level = float(level)
    _flags(res, iv, extra)
    return iv
