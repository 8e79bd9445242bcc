r"""Which law fits: every model family fitted to the same traces and ranked.

:func:`select` fits each candidate family (linear and non-linear; optionally
also without gravity), ranks them by an information criterion with Akaike
weights, reports the residual diagnostics of each, the linearity verdict of
the best linear family across the traces, and names the best model with the
reason (:class:`Selection`).

Correlated residuals.  The criteria of independent Gaussian residuals,
:math:`\mathrm{AICc} = N\ln(\chi^2/N) + 2p + 2p(p+1)/(N-p-1)`, overstate the
evidence when the residuals are correlated (sensor ringing): :math:`N`
correlated residuals carry the information of fewer independent ones.  With
``effective_n=True`` (default) the log-likelihood term and the sample size
are those of :math:`N_\mathrm{eff}` residuals,

.. math:: \mathrm{AICc}_e = \frac{N_e}{N}\,N\ln\frac{\chi^2}{N} + 2p
          + \frac{2p(p+1)}{N_e-p-1},\qquad
          \mathrm{BIC}_e = \frac{N_e}{N}\,N\ln\frac{\chi^2}{N} + p\ln N_e,

with one :math:`N_e` for all candidates: that of the candidate with the
smallest :math:`\chi^2` (its residuals are the closest to the noise), from the
variance inflation of its parameters under the AR model of its residuals
(:mod:`~viscoimpact.identify.diagnostics`).  The recovery study
(``benchmarks/study_identification.py``, docs/identification.md) measures both.

Nested families.  Some families contain others as special cases or limits
(:data:`NESTED`): a model that contains the true one fits at least as well,
so the criterion separates them only by the parameter penalty.  Within 2 of
each other the criterion does not tell a family from one nested in it; the
intervals of the larger one's extra parameters do (:data:`NESTED_AT`: the
values at which it is the nested one, e.g. rho -> 0 for the Maxwell model in
the standard solid).  The simpler family is named unless those intervals
exclude its values, and the larger one is named when they do, even if the
simpler one ranks first; the reason says which and why.  (By the criterion
alone, Maxwell was named for 18 of 39 standard solids of rho = 0.1 with
ringing, seeds 4000--4019 and 4200--4218 of the recovery study; in 5 of the 6 of
them looked at, rho's 95 % interval excluded 0.)
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from .._validate import as_param
from .data import _as_datasets
from .diagnostics import ar_criteria
from .families import FAMILIES, family_of
from .fitting import fit

__all__ = ["NESTED", "NESTED_AT", "Selection", "select", "contains"]

#: family -> {family it contains: how}.
NESTED = {
    "standard-solid": {"maxwell": "rho -> 0",
                       "kelvin-voigt": "k0 -> inf, tau -> 0 with k0 (1 - rho) tau = b (a limit)"},
    "qlv": {"standard-solid": "n = 1 (A = k0, g_inf = rho)", "hertz": "g_inf -> 1"},
    "hunt-crossley": {"hertz": "c -> 0"},
    "power-law-damped": {"hunt-crossley": "C = 3/2 K c, p = n", "hertz": "C -> 0",
                         "nonlinear-kelvin-voigt": "n = p = 1",
                         "kelvin-voigt": "n = 1, p = 0"},
}


#: (family, nested family) -> the values of the family's parameters at which it is
#: the nested one: a number, or "lower" / "upper" for a limit at the bound.
NESTED_AT = {
    ("standard-solid", "maxwell"): {"rho": "lower"},
    ("qlv", "standard-solid"): {"n": 1.0},
    ("qlv", "hertz"): {"g_inf": "upper"},
    ("hunt-crossley", "hertz"): {"c": "lower"},
    ("power-law-damped", "hertz"): {"C": "lower"},
    ("power-law-damped", "nonlinear-kelvin-voigt"): {"n": 1.0, "p": 1.0},
}



def _excluded(big_row, small):
    """The parameters of the fitted ``big_row`` whose interval excludes the value
    at which it is the nested family ``small`` (``{name: (lo, hi, value)}``; empty
    where none does or the nesting has no such values, :data:`NESTED_AT`)."""
    at = NESTED_AT.get((_base(big_row["model"]), _base(small)))
    iv = big_row.get("intervals") or {}
    out = {}
    for name, val in (at or {}).items():
        if name not in iv or name not in big_row["params"]:
            return {}
        lo, hi = iv[name]
        est = big_row["params"][name]
        if not (math.isfinite(lo) and math.isfinite(hi)):
            return {}
        # a limit at a bound (0, or 1 for a fraction): the interval is on the log (logit)
        # scale and never reaches it; the delta method's linear-scale interval
        # est (1 -+ ln(hi/lo)/2) does, unless the interval spans less than e^2
        if val == "lower":
            ok = 0.0 < lo and math.log(hi / lo) < 2.0
            val = 0.0
        elif val == "upper":
            ok = hi < 1.0 and math.log((1.0 - lo) / (1.0 - hi)) < 2.0
            val = 1.0
        else:
            ok = not lo <= val <= hi
        if ok:
            out[name] = (float(lo), float(hi), float(val))
    return out


def _closure():
    out = {k: dict(v) for k, v in NESTED.items()}
    changed = True
    while changed:
        changed = False
        for big, small in list(out.items()):
            for s in list(small):
                for s2, how in out.get(s, {}).items():
                    if s2 not in small and s2 != big:
                        small[s2] = f"via {s}: {how}"
                        changed = True
    return out


_CONTAINS = _closure()


def _base(name):
    return name.split(",")[0].strip()


def contains(big, small):
    """Whether family ``big`` contains family ``small`` (as a special case or
    a limit, directly or through another family; names may carry a gravity
    suffix such as ``", g=0"``, which must then agree).

    Returns
    -------
    str or None
        How (e.g. ``"n = 1 (A = k0, g_inf = rho)"``), or None.
    """
    if big.partition(",")[2] != small.partition(",")[2]:
        return None
    return _CONTAINS.get(_base(big), {}).get(_base(small))


_CRITERIA = ("aicc", "aic", "bic", "aicc_ar", "bic_ar")


from .._display import Display  # noqa: E402  (short repr, HTML table: issue 18)


@dataclass(repr=False)
class Selection(Display):
    """The outcome of :func:`select`.

    Attributes
    ----------
    ranking : list of dict
        Best first: ``model``, ``family``, ``gravity``, ``params`` (model
        parameters), ``nvarys``, ``chisqr``, ``redchi``, ``aic``, ``aicc``,
        ``bic`` (with :math:`N_e` when ``effective_n``), ``aicc_raw``,
        ``bic_raw`` (independent residuals), ``delta`` (criterion minus the
        best's), ``weight`` (Akaike weight of the criterion), ``rho1``,
        ``durbin_watson``, ``n_eff``, ``success``, ``flags``.
    best : str
        The model named (see ``reason``).
    reason : str
        Why, with the numbers; states ties (delta < 2) and nesting.
    criterion : str
        ``"aicc"``, ``"aic"`` or ``"bic"``.
    effective_n : bool
    n_eff, ndata : float, int
        The common effective number of residuals and the number of residuals.
    fits : dict
        ``model -> FitResult``.
    failed : dict
        ``model -> message`` of candidates that could not be fitted.
    linearity : LinearityTest or None
        The best linear family across the traces (two or more traces).
    """

    ranking: list
    best: str
    reason: str
    criterion: str
    effective_n: bool
    n_eff: float
    ndata: int
    fits: dict = field(repr=False, default_factory=dict)
    failed: dict = field(default_factory=dict)
    linearity: object = None

    @property
    def best_fit(self):
        """The :class:`FitResult` of the best model."""
        return self.fits[self.best]

    def to_dict(self):
        """``ranking`` (best first: ``model``, ``params``, ``aicc``, ``bic``,
        ``redchi``, ``weight``, ...), ``best``, ``reason``, ``criterion``,
        ``effective_n``, ``n_eff``, ``ndata``, ``failed``, ``linearity``."""
        return {"ranking": [dict(r) for r in self.ranking], "best": self.best,
                "reason": self.reason, "criterion": self.criterion,
                "effective_n": self.effective_n, "n_eff": self.n_eff, "ndata": self.ndata,
                "failed": dict(self.failed),
                "linearity": None if self.linearity is None else self.linearity.to_dict()}

    def table(self):
        """The ranking as a Markdown table."""
        c = self.criterion.upper().replace("AICC", "AICc")
        L = [f"| model | p | chi2 | red. chi2 | lag-1 acf | {c} | delta {c} | weight | "
             f"parameters |", "|---|---:|---:|---:|---:|---:|---:|---:|---|"]
        for r in self.ranking:
            ps = ", ".join(f"{k} = {v:.4g}" for k, v in r["params"].items())
            fl = " (flags: " + "; ".join(sorted(r["flags"])) + ")" if r["flags"] else ""
            L.append(f"| {r['model']} | {r['nvarys']} | {r['chisqr']:.5g} | {r['redchi']:.4g} "
                     f"| {r['rho1']:.3f} | {r[self.criterion]:.5g} | {r['delta']:.3g} | "
                     f"{r['weight']:.3g} | {ps}{fl} |")
        for m, msg in self.failed.items():
            L.append(f"| {m} | | | | | | | | not fitted: {msg} |")
        return "\n".join(L)

    def __str__(self):
        n = (f"N_eff = {self.n_eff:.4g} of N = {self.ndata}" if self.effective_n
             else f"N = {self.ndata} (independent residuals assumed)")
        out = [f"Model selection by {self.criterion.upper().replace('AICC', 'AICc')} ({n})",
               self.table(), "", f"best: {self.best} -- {self.reason}"]
        if self.linearity is not None:
            out.append(f"linearity: {self.linearity.verdict}")
        return "\n".join(out)


def _with_gravity(ds, g):
    import dataclasses
    return [dataclasses.replace(d, g=g, summary=dict(d.summary)) for d in ds]


def _candidates(models, ds, g):
    if isinstance(models, str) and models == "all":
        names = list(FAMILIES)
    elif isinstance(models, str):
        names = [models]
    else:
        names = list(models)
    if not names:
        raise ValueError("models must be 'all' or a non-empty list of families")
    fams = [family_of(n)[0] for n in names]
    data_g = sorted({d.g for d in ds})
    if isinstance(g, str) and g in ("data", "both"):
        gs = [("", ds)]
        if g == "both" and any(x > 0 for x in data_g):
            gs.append((", g=0", _with_gravity(ds, 0.0)))
    else:
        gv = float(as_param(g, "g", allow_zero=True, unit="m/s^2"))
        gs = [(f", g={gv:g}", _with_gravity(ds, gv))]
    cands = []
    for suffix, dd in gs:
        for f in fams:
            cands.append((f.name + suffix, f, dd))
    # linear (vectorised, cheap) families first, so that a time budget goes to them first
    cands.sort(key=lambda c: (not c[1].linear, len(c[1].params)))
    return cands


def _row(name, fam, r):
    dg = r.diagnostics
    return {"model": name, "family": fam.name, "gravity": name.partition(",")[2].strip() or
            "data", "params": dict(r.model_params), "nvarys": r.nvarys, "chisqr": r.chisqr,
            "redchi": r.redchi, "aic_raw": r.aic, "aicc_raw": r.aicc, "bic_raw": r.bic,
            "rho1": dg.get("rho1", math.nan), "durbin_watson": dg.get("durbin_watson", math.nan),
            "n_eff": dg.get("n_eff", math.nan), "success": bool(r.success),
            "ringing": bool(dg.get("ringing", {}).get("fitted", False)),
            "intervals": {k: [float(x) for x in v] for k, v in r.intervals.items()
                          if k in fam.names},
            "flags": sorted({f"{k}: {v[0]}" for k, v in r.flags.items()}),
            **ar_criteria(r)}


def _criteria(rows, N, n_eff):
    f = n_eff / N
    for r in rows:
        p = r["nvarys"]
        ll = N * math.log(max(r["chisqr"], 1e-300) / N)
        r["aic"] = f * ll + 2 * p
        r["aicc"] = r["aic"] + (2.0 * p * (p + 1) / (n_eff - p - 1) if n_eff > p + 1
                                else math.inf)
        r["bic"] = f * ll + p * math.log(n_eff)


def _rank(rows, criterion):
    rows.sort(key=lambda r: r[criterion])
    c0 = rows[0][criterion]
    for r in rows:
        r["delta"] = r[criterion] - c0
    w = np.array([math.exp(-0.5 * r["delta"]) if math.isfinite(r["delta"]) else 0.0
                  for r in rows])
    w = w / w.sum() if w.sum() > 0 else w
    for r, wi in zip(rows, w):
        r["weight"] = float(wi)


def _reason(rows, criterion):
    c = criterion.upper().replace("AICC", "AICc")
    top = rows[0]
    best = top["model"]
    parts = []
    # a simpler family nested in the top one and within 2: named instead, unless the top
    # one's intervals exclude the values at which it is the simpler one (NESTED_AT)
    nested = [r for r in rows[1:] if r["delta"] < 2 and contains(top["model"], r["model"])]
    kept = {r["model"]: _excluded(top, r["model"]) for r in nested}
    supported = [r for r in nested if kept[r["model"]]]
    nested = [r for r in nested if not kept[r["model"]]]
    # a family that contains the top one, within 2, whose intervals exclude the values at
    # which it is the top one: the criterion does not tell them apart, its intervals do
    wider = [(r, _excluded(r, top["model"])) for r in rows[1:]
             if r["delta"] < 2 and contains(r["model"], top["model"])]
    wider = [(r, ex) for r, ex in wider if ex]
    if wider and not nested and not supported:
        r, ex = min(wider, key=lambda w: w[0]["delta"])
        best = r["model"]
        exs = ", ".join(f"{k} in [{lo:.3g}, {hi:.3g}] excludes {v:g}"
                        for k, (lo, hi, v) in ex.items())
        parts.append(f"{best} contains {top['model']} ({contains(best, top['model'])}) and is "
                     f"within delta {c} = {r['delta']:.3g} < 2 of it, and the data support "
                     f"its extra parameters ({exs}): {best} is named")
        supported = [r]
    elif supported and not nested:
        r = min(supported, key=lambda r: (r["nvarys"], r["delta"]))
        ex = ", ".join(f"{k} in [{lo:.3g}, {hi:.3g}] excludes {v:g}"
                       for k, (lo, hi, v) in kept[r["model"]].items())
        parts.append(f"lowest {c} (weight {top['weight']:.3g}); {r['model']} is nested in it "
                     f"and within delta {c} = {r['delta']:.3g} < 2, but the data support "
                     f"the extra parameters ({ex})")
    elif nested:
        simple = min(nested, key=lambda r: (r["nvarys"], r["delta"]))
        best = simple["model"]
        parts.append(f"{best} is nested in {top['model']} ({contains(top['model'], best)}) "
                     f"and within delta {c} = {simple['delta']:.3g} < 2 of it: the extra "
                     f"parameters are not supported by the data, the simpler model is named")
    else:
        parts.append(f"lowest {c} (weight {top['weight']:.3g})")
    if len(rows) > 1:
        nxt = next(r for r in rows if r["model"] != best)
        ref = next(r for r in rows if r["model"] == best)
        d = nxt[criterion] - ref[criterion]
        if abs(d) < 2 and not nested and not supported:
            parts.append(f"but not distinguishable from {nxt['model']}: delta {c} = {d:.3g} "
                         f"< 2")
        else:
            parts.append(f"next: {nxt['model']} at delta {c} = {d:+.3g}")
    bigger = [r["model"] for r in rows if r["model"] != best and contains(r["model"], best)]
    if bigger:
        parts.append(f"{', '.join(bigger)} contain{'s' if len(bigger) == 1 else ''} {best} "
                     f"(a model that contains the true one fits at least as well)")
    flagged = next(r for r in rows if r["model"] == best)["flags"]
    if flagged:
        parts.append("flags: " + "; ".join(flagged))
    return best, "; ".join(parts)


def _options_for(fam, fit_options):
    """``fit_options`` with ``params``/``fixed``/``bounds`` restricted to the
    parameters the family has (a fixed ``n`` applies to the power laws only)."""
    opts = dict(fit_options)
    for key in ("params", "fixed", "bounds"):
        if opts.get(key):
            opts[key] = {k: v for k, v in opts[key].items()
                         if k in fam.names or k.startswith("shift[")}
    return opts


def select(data, models="all", *, g="data", criterion="aicc_ar", effective_n=True,
           linearity=True, alpha=0.05, timeout=None, **fit_options):
    r"""Fit every candidate model family to the same traces and rank them.

    Parameters
    ----------
    data : TraceAnalysis, TraceData or list of them
        The traces (several: shared parameters, one time shift each).
    models : "all", str or list, optional
        Candidate families (names of :data:`FAMILIES`, classes or
        :class:`Family`); ``"all"`` (default) is every family of
        :data:`FAMILIES`.
    g : "data", "both" or float, optional
        Gravity during contact: each trace's own (default), each family also
        with ``g = 0`` (``"both"``: candidates ``"<family>, g=0"``), or one
        value [m/s^2] for all traces.
    criterion : {"aicc", "aic", "bic", "aicc_ar", "bic_ar"}
        Ranking criterion (default ``"aicc_ar"``, measured in docs/identification.md
        section 8: the criteria on N_eff break down when the fit has many
        nuisance parameters, e.g. a fitted ringing).  ``"aicc_ar"``/``"bic_ar"``: from the
        exact likelihood of each candidate's residuals under their own AR model
        (its order counted as parameters; ``effective_n`` does not apply).
    effective_n : bool, optional
        Use the effective number of residuals in the criteria (default
        True; see the module docstring).
    linearity : bool, optional
        With two or more traces, test the best linear family across them
        (:func:`linearity_test`, default True).
    alpha : float, optional
        Significance level of the linearity test.
    timeout : float, optional
        Time budget [s] of all fits, shared among the candidates still to fit.
    **fit_options
        Passed to :func:`fit` (``fit_on``, ``separation``...); ``params``,
        ``fixed`` and ``bounds`` go to each family with the entries of the
        parameters it has; ``intervals``, ``level`` and ``interval_options``
        are applied to the named best model only (the others keep the
        covariance intervals).

    Returns
    -------
    Selection

    Raises
    ------
    ValueError
        Unknown family or criterion, bad ``g``, or no candidate could be fitted.
    """
    if criterion not in _CRITERIA:
        raise ValueError(f"criterion must be one of {', '.join(map(repr, _CRITERIA))}, got "
                         f"{criterion!r}")
    ds = _as_datasets(data)
    cands = _candidates(models, ds, g)
    # intervals other than the covariance ones are made for the named model only
    iv_method = fit_options.pop("intervals", "covariance")
    iv_level = fit_options.pop("level", 0.95)
    iv_options = fit_options.pop("interval_options", None) or {}
    from .fitting import _check_intervals
    iv_method, iv_level = _check_intervals(iv_method, iv_level)
    deadline = None
    if timeout is not None:
        deadline = time.monotonic() + float(as_param(timeout, "timeout", unit="s"))
    fits, failed, rows, fams = {}, {}, [], {}
    for i, (name, fam, dd) in enumerate(cands):
        opts = _options_for(fam, fit_options)
        if deadline is not None:
            left = deadline - time.monotonic()
            if left <= 0:
                failed[name] = "not fitted: the time budget was used up"
                continue
            opts["timeout"] = left / (len(cands) - i)
        try:
            r = fit(fam, dd, **opts)
        except (ValueError, RuntimeError, ArithmeticError) as exc:
            # (ArithmeticError: FloatingPointError, OverflowError, ZeroDivisionError of a
            # candidate far from the data; the other candidates go on)
            failed[name] = (str(exc).splitlines() or [type(exc).__name__])[0][:200]
            continue
        fits[name], fams[name] = r, fam
        rows.append(_row(name, fam, r))
    if not rows:
        raise ValueError("no candidate model could be fitted: " +
                         "; ".join(f"{k}: {v}" for k, v in failed.items()))
    N = fits[rows[0]["model"]].ndata
    ref = min(rows, key=lambda r: r["chisqr"])
    n_eff = float(min(N, ref["n_eff"])) if effective_n else float(N)
    _criteria(rows, N, n_eff)
    _rank(rows, criterion)
    best, reason = _reason(rows, criterion)
    lt = None
    if linearity and len(ds) >= 2:
        lin = [r for r in rows if fams[r["model"]].linear]
        if lin:
            from .linearity import linearity_test
            name = lin[0]["model"]
            dd = next(c[2] for c in cands if c[0] == name)
            # the family's own fixed / bounds / starting values (a fixed n of the power
            # laws does not apply to a linear family), and what is left of the budget
            opts = _options_for(fams[name], fit_options)
            if deadline is not None:
                opts["timeout"] = max(deadline - time.monotonic(), 1.0)
            try:
                lt = linearity_test(dd, fams[name], alpha=alpha, joint=fits[name], **opts)
            except (ValueError, RuntimeError, ArithmeticError) as exc:
                failed[f"linearity ({name})"] = (str(exc).splitlines()
                                                 or [type(exc).__name__])[0][:200]
    if lt is not None:
        reason += f"; linearity ({lt.joint.family}): {lt.verdict.split(':')[0]}"
    if iv_method != "covariance" or iv_level != 0.95 or iv_options.get("estimator"):
        fits[best].conf_interval(iv_method, iv_level, **iv_options)
    return Selection(rows, best, reason, criterion, bool(effective_n), n_eff, int(N), fits,
                     failed, lt)

