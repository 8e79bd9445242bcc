r"""Synthetic drop tests of known truth, for recovery studies of the fits.

:func:`synthetic_analysis` makes one trace of a model of the library (with
gravity) at 50 kHz, adds noise at the level of real cartilage records and
analyses it (:func:`~viscoimpact.lab.analysis.analyze_trace`), exactly as a
measured trace would be:

* ``"white"``: Gaussian noise of 0.5 % of the peak force;
* ``"ringing"``: the sensor ringing that dominates real residuals -- a damped
  sinusoid excited at the contact start (amplitude 2--4 % of the peak force,
  2.5--4 kHz, damping ratio 0.05, random phase) -- plus AR(1) noise
  (:math:`\phi = 0.7`, marginal sd 0.5 % of the peak force).  The baseline
  before the impact shows only the AR(1) part, so the weights of the fit (the
  baseline noise) leave a reduced :math:`\chi^2` of 10--40, as on real records.

:func:`replicate` runs one replicate of the study: the selection among the
candidate families (:func:`~viscoimpact.identify.select`), and the intervals
of the true family's fit by each method, with whether they cover the truth.
``benchmarks/study_identification.py`` runs many.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from typing import Any, Literal

import numpy as np

from ..constants import STANDARD_GRAVITY

__all__ = ["TRUTHS", "NOISES", "truth_model", "ringing_signal", "synthetic_analysis",
           "replicate"]

#: family -> true parameters (in the family's parameterisation).
TRUTHS = {
    "standard-solid": {"k0": 3e6, "rho": 0.1, "tau": 3.5e-4},
    "hunt-crossley": {"K": 1e13, "c": 0.8, "n": 3.0},
    "qlv": {"A": 1e13, "n": 3.0, "g_inf": 0.3, "tau": 3e-4},
    "power-law-damped": {"K": 1e13, "C": 1e6, "n": 3.0, "p": 1.0},
}

NOISES = ("white", "ringing")

#: Noise sd as a fraction of the peak force.
WHITE_FRACTION = 5e-3


def truth_model(family: Any, params: Mapping[str, float] | None = None
                ) -> tuple[Any, dict[str, float]]:
    """The library model of ``family`` with parameters ``params`` (default
    :data:`TRUTHS`)."""
    from .families import family_of
    fam, _ = family_of(family)
    vals = dict(TRUTHS[fam.name] if params is None else params)
    return fam.build(vals), vals


def _noise(kind, t, t_impact, peak, rng):
    s = WHITE_FRACTION * peak
    if kind == "white":
        return s * rng.standard_normal(t.size)
    if kind != "ringing":
        raise ValueError(f"noise must be one of {', '.join(NOISES)}, got {kind!r}")
    phi = 0.7
    e = rng.standard_normal(t.size + 200) * s * math.sqrt(1 - phi * phi)
    x = np.empty_like(e)
    x[0] = e[0] / math.sqrt(1 - phi * phi)
    for i in range(1, e.size):
        x[i] = phi * x[i - 1] + e[i]
    ar = x[200:]
    return ar + ringing_signal(t, t_impact, peak, rng)


def ringing_signal(t, t_impact, peak, rng):
    """The study's sensor ringing: a damped mode started at ``t_impact``,
    amplitude uniform in 2--4 % of ``peak``, frequency uniform in 2.5--4 kHz,
    damping ratio 0.05, phase uniform (drawn from ``rng`` in that order)."""
    amp = rng.uniform(0.02, 0.04) * peak
    f = rng.uniform(2.5e3, 4e3)
    zeta = 0.05
    w = 2 * math.pi * f
    tau = t - t_impact
    return np.where(tau > 0, amp * np.exp(-zeta * w * np.clip(tau, 0, None))
                    * np.sin(w * np.sqrt(1 - zeta ** 2) * tau + rng.uniform(0, 2 * math.pi)),
                    0.0)


def synthetic_analysis(family: str, noise: Literal["white", "ringing"] = "white",
                       seed: int | Sequence[int] | None = None, *, m: float = 0.1,
                       h0: float = 0.05, g: float = STANDARD_GRAVITY, rate: float = 50e3,
                       params: Mapping[str, float] | None = None) -> tuple[Any, dict[str, float]]:
    """One analysed synthetic trace of a family's true model.

    Parameters
    ----------
    family : str
        A key of :data:`TRUTHS` (or any family with ``params``).
    noise : {"white", "ringing"}
    seed : int or sequence of int, optional
        Seed of the noise (and the sub-sample impact time):
        :func:`numpy.random.default_rng` takes either.
    m, h0, g, rate : float, optional
        Impactor mass [kg], drop height [m], gravity [m/s^2], sampling rate [Hz].
    params : dict, optional
        True parameters (default :data:`TRUTHS`).

    Returns
    -------
    (TraceAnalysis, dict)
        The analysis and the true parameters.
    """
    from ..lab.analysis import analyze_trace
    from ..lab.synthesis import synthesize_trace
    rng = np.random.default_rng(seed)
    mdl, vals = truth_model(family, params)
    pre = 2e-3
    t_imp = pre + rng.uniform(0, 1) / rate
    t, F = synthesize_trace(mdl, m, h0=h0, g=g, rate=rate, t_impact=t_imp, pre=pre)
    peak = float(np.max(F))
    sig = F + _noise(noise, t, t_imp, peak, rng)
    an = analyze_trace(t, sig, "force", m, h0=h0, g=g)
    return an, vals


def replicate(family: str, noise: Literal["white", "ringing"], seed: int, *,
              models: Literal["all"] | Sequence[Any] | None = "all",
              methods: Sequence[str] = ("covariance", "profile", "bootstrap"),
              level: float = 0.95, n_boot: int = 100, fit_timeout: float = 60.0,
              select_options: Mapping[str, Any] | None = None,
              estimators: Sequence[str] = ("ar", "hac"),
              interval_timeout: float | None = None,
              ringing: bool | str = False, repeats: int = 1) -> dict[str, Any]:
    """One replicate of the recovery study.

    Parameters
    ----------
    family : str
        The true family (a key of :data:`TRUTHS`).
    noise : {"white", "ringing"}
    seed : int
    models : "all" or list, optional
        Candidates of the selection (``None``: no selection, only the true
        family is fitted).
    methods : sequence of str, optional
        Interval methods evaluated on the true family's fit
        (:meth:`FitResult.conf_interval`; ``"bootstrap_full"``: the bootstrap
        with ``refit="full"``).
    level : float, optional
    n_boot : int, optional
        Bootstrap refits.
    fit_timeout : float, optional
        Time budget of each fit [s].
    interval_timeout : float, optional
        Time budget of each interval computation [s] (default ``10 fit_timeout``).
    select_options : dict, optional
        Passed to :func:`select`.
    estimators : sequence of str, optional
        Covariance estimators (``"ar"``, ``"hac"``, ``"max"``) each method is
        evaluated with, on the same fit: keys ``method`` (``"ar"``),
        ``method_hac`` and ``method_max``.
    ringing : bool or "auto", optional
        The ``ringing`` option of every fit (:func:`fit`: the sensor ringing
        fitted as a nuisance term).
    repeats : int, optional
        Drops of the same impactor at the same height on the same material,
        fitted jointly (the series a test standard asks for at each site:
        three drops in ASTM F1292, five specimens in ISO 6603-2).  1 (default):
        one trace, made with ``seed``; ``k > 1``: the traces of seeds
        ``(seed, 0) ... (seed, k - 1)``, each with its own noise and ringing.

    Returns
    -------
    dict
        ``family``, ``noise``, ``seed``, ``truth``, ``redchi``, ``rho1``,
        ``n_eff``, ``repeats``; ``selection`` (``best``, ``best_raw`` (independent-residual
        AICc), ranking names, ``ok`` / ``ok_raw``: the true family or one that
        contains it; ``picks``: the model named by each criterion -- ``select``
        (:func:`select`'s default), ``aicc`` with N_eff, ``aicc_raw``,
        ``aicc_ar``, ``bic_ar`` -- with ``ok``);
        ``intervals`` (method -> {param: [lo, hi]}), ``covered`` (method ->
        {param: bool}), ``seconds`` (method -> time).
    """
    from .fitting import fit
    from .selection import contains, select
    repeats = int(repeats)
    if repeats < 1:
        raise ValueError(f"repeats must be a whole number >= 1, got {repeats}")
    if repeats == 1:
        an, truth = synthetic_analysis(family, noise, seed)
    else:
        series = [synthetic_analysis(family, noise, [int(seed), k]) for k in range(repeats)]
        an, truth = [a for a, _ in series], series[0][1]
    out: dict[str, Any] = {"family": family, "noise": noise, "seed": int(seed), "truth": truth,
           "repeats": repeats, "intervals": {}, "covered": {}, "seconds": {}, "flags": {}}
    t0 = time.monotonic()
    res = None
    if models is not None:
        sel = select(an, models, linearity=False, timeout=fit_timeout * 8,
                     **{"ringing": ringing, **(select_options or {})})
        picks = {c: _pick(sel.ranking, c) for c in ("aicc", "aicc_raw", "aicc_ar", "bic_ar")}
        picks["select"] = sel.best            # select's default criterion
        best_raw = picks["aicc_raw"]
        raw = sorted(sel.ranking, key=lambda r: r["aicc_raw"])

        def ok(name):
            return bool(name == family or contains(name, family))
        out["selection"] = {"best": sel.best, "best_raw": best_raw, "ok": ok(sel.best),
                            "ok_raw": ok(best_raw), "top": sel.ranking[0]["model"],
                            "top_raw": raw[0]["model"], "ok_top": ok(sel.ranking[0]["model"]),
                            "ok_top_raw": ok(raw[0]["model"]),
                            "ranking": [r["model"] for r in sel.ranking],
                            "delta": [r["delta"] for r in sel.ranking],
                            "n_eff": sel.n_eff, "reason": sel.reason,
                            "picks": {c: {"best": b, "ok": ok(b)} for c, b in picks.items()}}
        res = sel.fits.get(family)
        out["seconds"]["select"] = time.monotonic() - t0
    if res is None:
        t0 = time.monotonic()
        res = fit(family, an, timeout=fit_timeout, ringing=ringing)
        out["seconds"]["fit"] = time.monotonic() - t0
    out["ringing"] = res.diagnostics.get("ringing")
    out.update(redchi=res.redchi, rho1=res.diagnostics["rho1"], n_eff=res.diagnostics["n_eff"],
               fitted={k: res.params[k] for k in truth}, success=bool(res.success))
    out["hac"] = {k: v for k, v in res.diagnostics.get("hac", {}).items() if k != "inflation"}
    out["linear"] = _linearisation(res, truth)
    for meth, est in [(m, e) for m in methods for e in estimators]:
        key = meth if est == "ar" else f"{meth}_{est}"
        t0 = time.monotonic()
        opts: dict[str, Any] = ({"n_boot": n_boot, "seed": seed}
                                if meth.startswith("bootstrap") else {})
        if meth == "bootstrap_full":        # the whole fit reruns on every sample
            opts["refit"] = "full"
        if meth == "mcmc":
            opts = {"seed": seed}
        try:
            iv = res.conf_interval(meth.partition("_")[0], level, estimator=est, **opts,
                                   timeout=fit_timeout * 10 if interval_timeout is None
                                   else interval_timeout)
        except (ValueError, RuntimeError) as exc:
            out["intervals"][key] = str(exc)
            continue
        out["seconds"][key] = time.monotonic() - t0
        out["intervals"][key] = {k: list(iv[k]) for k in truth}
        out["covered"][key] = {k: bool(iv[k][0] <= v <= iv[k][1]) for k, v in truth.items()}
        out["flags"][key] = {k: v for k, v in res.flags.items() if k in truth}
        if meth.startswith("bootstrap"):
            out.setdefault("bootstrap", {})[key] = dict(res.diagnostics.get("bootstrap", {}))
    return out


def _linearisation(res, truth):
    """What a covariance estimator needs, to evaluate others offline on the same
    replicate: the Jacobian, residuals, segments, internal solution and truth."""
    from .engine import _inv
    if res._J is None:
        return None
    eng = res._eng
    u_true = {}
    for s in eng.var:
        if s.name in truth:
            try:
                u_true[s.name] = _inv(s.transform, truth[s.name] / s.scale, s.name)
            except ValueError:
                u_true[s.name] = math.nan
    return {"J": np.asarray(res._J).round(10).tolist(),
            "r": np.asarray(res.residual).round(10).tolist(),
            "segments": [[sg.start, sg.stop] for sg in (res._segments or [])],
            "names": [s.name for s in eng.var], "u": [float(x) for x in res._u],
            "lb": [float(x) for x in eng.lb], "ub": [float(x) for x in eng.ub],
            "u_true": u_true, "redchi": float(res.redchi), "ndata": int(res.ndata)}


def _pick(ranking, criterion):
    """The model :func:`select` would name with ``criterion`` on these rows (the
    same nesting rule)."""
    import copy

    from .selection import _rank, _reason
    rows = copy.deepcopy(ranking)
    _rank(rows, criterion)
    return _reason(rows, criterion)[0]
