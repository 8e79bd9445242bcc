r"""Is one (linear) model consistent with traces at several drop heights?

:func:`linearity_test` fits one model to all drop heights jointly and
separately per trace, and compares the nested least-squares fits by the
F-test, a likelihood-ratio test with the measured noise level, and the AIC
difference (:class:`LinearityTest`).

Repeat tests.  Per-trace parameters differ for two reasons: scatter between
repeats (specimen, positioning, sensor) and a change with the impact energy
(non-linearity).  With replicates at a height the two are separated by a
one-way analysis of variance of the per-trace parameters (on the fit's
log/logit/linear scales) grouped by drop height: between-height against
within-height variance, one F-test per parameter, Bonferroni-combined.  The
verdict says which it saw: "parameters change with impact energy", "scatter
between repeats only, no energy dependence detected", or "cannot tell: one
trace per height".

References
----------
.. [1] I. I. Argatov, "Mathematical modeling of linear viscoelastic impact:
   Application to drop impact testing of articular cartilage", Tribology
   International 63 (2013) 213-225, arXiv:1206.2681.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import stats

from .._validate import as_param
from .data import _as_datasets
from .families import family_of
from .fitting import FitResult, fit

__all__ = ["LinearityTest", "linearity_test"]


@dataclass
class LinearityTest:
    r"""One model for all drop heights against one per height (:func:`linearity_test`).

    Attributes
    ----------
    joint : FitResult
        All traces with shared model parameters.
    separate : list of FitResult
        One fit per trace.
    F, dfn, dfd, p_value : float
        The F statistic of the nested least-squares models,
        :math:`F = \frac{(\chi^2_J - \chi^2_S)/(p_S - p_J)}{\chi^2_S/(N - p_S)}`,
        its degrees of freedom and :math:`P(F_{dfn,dfd} \ge F)`.
    lr_stat, lr_p_value : float
        :math:`\chi^2_J - \chi^2_S` and its :math:`\chi^2_{dfn}` tail
        probability (valid when the weights are the true noise levels).
    delta_aic : float
        :math:`AIC_J - AIC_S` (lmfit convention, on the pooled residuals);
        negative favours the single model.
    alpha : float
        Significance level of the verdict.
    consistent : bool
        Whether one set of parameters explains all heights (``p_value >= alpha``).
    verdict : str
        One sentence stating the result, the test and the numbers.
    groups : list
        The drop-height group of each trace (0, 1, ...).
    energy : str
        ``"energy"`` (parameters change with impact energy), ``"scatter"``
        (scatter between repeats only, no energy dependence detected),
        ``"one per height"`` (cannot tell), ``"one height"`` (all repeats at
        one height: no energy dependence can be tested).
    anova : dict
        ``param -> {"F", "dfn", "dfd", "p_value"}`` of the between-height
        against within-height variance of the per-trace parameters.
    energy_p_value : float
        The Bonferroni-combined p-value of ``anova`` (NaN without replicates).
    """

    joint: FitResult
    separate: list[FitResult]
    F: float
    dfn: int
    dfd: int
    p_value: float
    lr_stat: float
    lr_p_value: float
    delta_aic: float
    alpha: float
    consistent: bool
    verdict: str
    groups: list[int] | None = None
    energy: str = ""
    anova: dict[str, dict[str, float]] | None = None
    energy_p_value: float = math.nan

    def to_dict(self) -> dict[str, Any]:
        """The test statistics, verdict and per-height parameters."""
        return {"F": self.F, "dfn": self.dfn, "dfd": self.dfd, "p_value": self.p_value,
                "lr_stat": self.lr_stat, "lr_p_value": self.lr_p_value,
                "delta_aic": self.delta_aic, "alpha": self.alpha,
                "consistent": self.consistent, "verdict": self.verdict,
                "joint": self.joint.model_params,
                "separate": [f.model_params for f in self.separate],
                "groups": list(self.groups or []), "energy": self.energy,
                "anova": dict(self.anova or {}), "energy_p_value": self.energy_p_value}

    def __str__(self) -> str:
        return self.verdict


def _groups(ds, groups, rtol=5e-3):
    """Group index of each trace: ``groups`` (labels) or equal impact velocities."""
    if groups is not None:
        groups = list(groups)
        if len(groups) != len(ds):
            raise ValueError(f"groups must give one drop height (label) per trace ({len(ds)}), "
                             f"got {len(groups)}")
        keys = list(dict.fromkeys(groups))
        return [keys.index(x) for x in groups]
    v_ref, out = [], []
    for d in ds:
        for i, v in enumerate(v_ref):
            if abs(d.v0 - v) <= rtol * max(abs(v), abs(d.v0)):
                out.append(i)
                break
        else:
            v_ref.append(d.v0)
            out.append(len(v_ref) - 1)
    return out


def _anova(sep, grp, fam):
    """One-way ANOVA of each varied model parameter (internal scale) by group."""
    G, n = max(grp) + 1, len(grp)
    out = {}
    for p in fam.params:
        if not all(p.name in f.varied for f in sep):
            continue
        y = np.array([f.params[p.name] for f in sep], float)
        if p.transform == "log":
            y = np.log(y)
        elif p.transform == "logit":
            y = np.log(y / (1.0 - y))
        g = np.array(grp)
        mean = y.mean()
        ssb = sum((g == k).sum() * (y[g == k].mean() - mean) ** 2 for k in range(G))
        ssw = sum(((y[g == k] - y[g == k].mean()) ** 2).sum() for k in range(G))
        dfn, dfd = G - 1, n - G
        if ssw > 0:
            F = (ssb / dfn) / (ssw / dfd)
            pv = float(stats.f.sf(F, dfn, dfd))
        else:
            F, pv = (math.inf, 0.0) if ssb > 0 else (math.nan, 1.0)
        out[p.name] = {"F": float(F), "dfn": int(dfn), "dfd": int(dfd), "p_value": pv}
    return out


def linearity_test(data: Sequence[Any], model: Any = "kelvin-voigt", *, alpha: float = 0.05,
                   joint: FitResult | None = None, groups: Sequence[Any] | None = None,
                   **fit_options: Any) -> LinearityTest:
    r"""Is one (linear) model consistent with traces at several drop heights?

    Fits ``model`` jointly to all traces (shared parameters, one time shift per
    trace) and separately to each, then compares the nested fits with the
    F-test (no assumption on the noise level), the likelihood-ratio test
    (assuming the measured noise levels) and the AIC difference.  A linear
    layer has one set of parameters for every impact velocity (Section 11 and
    Conclusions of [1]_); a significant improvement by per-height parameters
    rejects it.

    Parameters
    ----------
    data : list of TraceAnalysis or TraceData
        At least two traces (different drop heights).
    model : str, Family, type or instance, optional
        The model (default Kelvin--Voigt; any family works).
    alpha : float, optional
        Significance level of the verdict, in (0, 1) (default 0.05).
    joint : FitResult, optional
        The joint fit of ``model`` to all of ``data`` with the same
        ``fit_options``, if already made (it is not made again).
    groups : sequence, optional
        The drop height (or any label) of each trace; traces with equal labels
        are repeats.  Default: traces with impact velocities equal to 0.5 %
        are repeats.
    **fit_options
        Passed to :func:`fit` (``fit_on``, ``bounds``, ``fixed``, ``timeout``
        (per fit)...).

    Returns
    -------
    LinearityTest
    """
    ds = _as_datasets(data)
    if len(ds) < 2:
        raise ValueError(f"linearity_test needs at least 2 traces, got {len(ds)}")
    alpha = float(as_param(alpha, "alpha", upper=1.0))
    fam, _ = family_of(model)
    if joint is None:
        joint = fit(model, ds, **fit_options)
    elif not isinstance(joint, FitResult) or len(joint.labels) != len(ds):
        raise ValueError("joint must be the FitResult of fit(model, data, ...) of all "
                         f"{len(ds)} traces, got {type(joint).__name__}")
    # the per-trace fits give chi-squares and parameters: no costly intervals
    plain = {k: v for k, v in fit_options.items()
             if k not in ("intervals", "level", "interval_options")}
    if plain.get("ringing"):
        # nested models: each trace's fit has the ringing where the joint fit has it
        plain["ringing"] = bool(joint.diagnostics.get("ringing", {}).get("fitted"))
    sep = [fit(model, [d], **plain) for d in ds]
    chi_j = joint.chisqr
    chi_s = sum(f.chisqr for f in sep)
    N = joint.ndata
    p_j = joint.nvarys
    p_s = sum(f.nvarys for f in sep)
    dfn = p_s - p_j
    dfd = N - p_s
    if dfn <= 0 or dfd <= 0:
        raise ValueError(f"not enough data for the test: {N} points, {p_j} joint and {p_s} "
                         f"separate parameters")
    Fst = ((chi_j - chi_s) / dfn) / (chi_s / dfd)
    p = float(stats.f.sf(Fst, dfn, dfd))
    lr = chi_j - chi_s
    lr_p = float(stats.chi2.sf(lr, dfn))
    aic_j = N * math.log(chi_j / N) + 2 * p_j
    aic_s = N * math.log(chi_s / N) + 2 * p_s
    consistent = p >= alpha
    red_s = chi_s / dfd
    misfit = ""
    if red_s > 2.0:
        misfit = (f"; note: even the per-trace fits leave a reduced chi-square of "
                  f"{red_s:.3g} (weights = measured noise), so the {fam.name} model does not "
                  f"describe the individual traces either")
    varying = []
    for nm in fam.names:
        if nm in joint.varied:
            vals = ", ".join(f"{f.params[nm]:.4g}" for f in sep)
            varying.append(f"{nm} = [{vals}]")
    labels = ", ".join(joint.labels)
    grp = _groups(ds, groups)
    G, n = max(grp) + 1, len(ds)
    anova, e_p = {}, math.nan
    if G == n:
        energy = "one per height"
        why = ("cannot tell: one trace per height, so scatter between repeats and a change "
               "with impact energy cannot be told apart")
    elif G == 1:
        energy = "one height"
        why = (f"all {n} traces are repeats at one drop height: differences are scatter "
               f"between repeats; no energy dependence can be tested")
    else:
        anova = _anova(sep, grp, fam)
        e_p = min(1.0, len(anova) * min(a["p_value"] for a in anova.values())) if anova \
            else math.nan
        stat = "; ".join(f"{k}: F({a['dfn']}, {a['dfd']}) = {a['F']:.3g}, p = {a['p_value']:.3g}"
                         for k, a in anova.items())
        if e_p < alpha:
            energy = "energy"
            why = (f"parameters change with impact energy: between-height variance of the "
                   f"per-trace parameters exceeds the scatter between repeats (one-way ANOVA "
                   f"over {G} heights, {n} traces, Bonferroni p = {e_p:.3g} < {alpha:g}; "
                   f"{stat})")
        else:
            energy = "scatter"
            why = (f"scatter between repeats only, no energy dependence detected (one-way "
                   f"ANOVA over {G} heights, {n} traces, Bonferroni p = {e_p:.3g} >= "
                   f"{alpha:g}; {stat})")
    if consistent:
        verdict = (f"consistent: one {fam.name} model explains all {len(ds)} traces ({labels}); "
                   f"per-trace parameters do not improve the fit significantly (F-test of "
                   f"nested least squares: F({dfn}, {dfd}) = {Fst:.4g}, p = {p:.3g} >= "
                   f"{alpha:g}; likelihood ratio chi2({dfn}) = {lr:.4g}, p = {lr_p:.3g}; "
                   f"delta AIC = {aic_j - aic_s:+.4g}){misfit}")
        verdict += f"; repeats: {why}"
    else:
        verdict = (f"rejected: one {fam.name} model cannot explain all {len(ds)} traces "
                   f"({labels}); the parameters differ between the traces (F-test of nested "
                   f"least squares: F({dfn}, {dfd}) = {Fst:.4g}, p = {p:.3g} < {alpha:g}; "
                   f"likelihood ratio chi2({dfn}) = {lr:.4g}, p = {lr_p:.3g}; delta AIC = "
                   f"{aic_j - aic_s:+.4g}); {why}; per trace: {'; '.join(varying)}{misfit}")
    return LinearityTest(joint, sep, float(Fst), int(dfn), int(dfd), p, float(lr), lr_p,
                         float(aic_j - aic_s), alpha, consistent, verdict, grp, energy, anova,
                         float(e_p))
