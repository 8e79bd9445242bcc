r"""Sensor ringing as a nuisance term of a fit.

A drop-test force signal carries the ringing of the sensor and impactor
structure, excited by the contact's onset: a damped oscillation of a few kHz
(the striker's natural frequency of ISO 6603-2, the resonance that SAE
J211/ISO 6487 channel classes filter out).  Left in the residuals it is a
correlated, non-stationary error: the covariance corrections of
:mod:`~viscoimpact.identify.intervals` treat it as stationary and the
smooth-onset laws trade their exponent against it (docs/identification.md §6).
Fitted as part of the model it leaves white (or AR) residuals.  Per trace
:math:`j`, with :math:`\tau = t - t_j` the time since the ringing's start
:math:`t_j`,

.. math::

    r_j(t) = H(\tau)\, e^{-\zeta\omega\tau}\,\bigl(a_j \cos\omega_d\tau
             + b_j \sin\omega_d\tau\bigr),
    \qquad \omega = 2\pi f_j,\ \omega_d = \omega\sqrt{1-\zeta_j^2},

the free response of a lightly damped second-order sensor mode started at the
contact (:math:`H` a step, below; :math:`a_j \ne 0` is a mode already moving
when the contact starts, as after a ringing excited at the first touch).

The start :math:`t_j` is the model's contact start (its fitted ``shift[j]``),
and :math:`H` a smooth step over :data:`RAMP_SAMPLES` samples centred on it
(:math:`3x^2 - 2x^3`), so that the least squares are smooth in the shift.
Measured on the recovery study's traces with ringing (seeds from 4000; z =
error / stated standard error of n):

* a start that moves with the shift behind a hard step makes the least
  squares jump wherever it crosses a sample: the fit stuck at whole samples of
  shift, with far too small a standard error of the shift and, through it, of
  the exponent (seeds 5001, 5012, 5024: n = 3.57, 2.71, 2.69 with 95 %
  intervals of +-0.05, truth 3);
* a start held at the fit without ringing's model start (session 9's
  design): that start is samples late or early when the fit without ringing
  traded its onset against the ringing, and the fit with ringing ended in a
  minimum above another one (Hunt--Crossley seed 4031: chi-square 73.3 at
  n = 4.11, 43.6 with n held at the truth 3; the ringing held 8 samples after
  the model's start): Hunt--Crossley coverage of n 83.7 % in 202 replicates;
* a linear ramp over one sample: continuous, but with a kink at every sample,
  where the fit stopped (seed 4008: n = 2.72, chi-square 24.9 against 22.0
  from another start): coverage of n 77.5 % in 80 replicates;
* the smooth step over two samples (this), with the starts of
  :func:`ringing_specs_from` and the restarts of the fit: coverage of n
  87.5--89 % (Hunt--Crossley, by the variant of starts and restarts:
  ``fitting._hop``) and 89 % (QLV, four starts) in 120 replicates (seeds
  4000--4119, where the design was chosen); on new seeds (the study's fifth
  run, docs/identification.md section 8) 82 % (Hunt--Crossley) and 87 % (QLV).

Its parameters are ``ringing_cos[j]``, ``ringing_sin[j]`` [N],
``ringing_freq[j]`` [Hz] and ``ringing_zeta[j]`` [-].

The frequency is bounded below by :math:`1.5/t_c`, the first zero of the
spectrum of a half-sine pulse of the contact's duration :math:`t_c`: below it
an oscillation cannot be told from the shape of the contact force, which is
the model's; above it by 0.45 of the sampling rate.  Starting values come from
a grid search over the residuals of the fit without ringing (linear least
squares in :math:`a, b` on a grid of :math:`f` and :math:`\zeta`).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["RINGING_NAMES", "ringing_bounds", "ringing_candidates", "ringing_start",
           "ringing_term"]

#: Parameter names of the ringing of trace ``j``: ``f"{name}[{j}]"``.
RINGING_NAMES = ("ringing_cos", "ringing_sin", "ringing_freq", "ringing_zeta")

#: Width [samples] of the smooth step that starts the ringing at the model's
#: contact start (module docstring).
RAMP_SAMPLES = 2.0

#: Bounds of the damping ratio of the ringing mode.
ZETA_BOUNDS = (1e-3, 0.7)

_UNITS = {"ringing_cos": "N", "ringing_sin": "N", "ringing_freq": "Hz", "ringing_zeta": ""}


def is_ringing(name):
    """Whether ``name`` is a parameter of the ringing term."""
    return name.startswith(RINGING_NAMES)


def ringing_bounds(tc, dt):
    """Frequency bounds [Hz] of the ringing of a contact of duration ``tc`` [s]
    sampled every ``dt`` [s]; ``None`` where the band is empty (a contact of
    too few samples to hold an oscillation faster than its own shape)."""
    lo = 1.5 / tc if math.isfinite(tc) and tc > 0 else 0.01 / dt
    hi = 0.45 / dt
    if not lo < 0.9 * hi:
        return None
    return lo, hi


def ringing_term(t, shift, a, b, f, zeta, ramp=0.0):
    """The ringing of one trace at times ``t`` [s], started at ``shift`` [s]
    (see the module docstring); with ``ramp`` [s] > 0 the step :math:`H` is a
    linear ramp over ``ramp`` centred on the start (the term is then
    continuous in ``shift``)."""
    tau = np.asarray(t, float) - shift
    out = np.zeros(tau.shape)
    h = 0.5 * ramp if ramp > 0 else 0.0
    on = tau > -h
    if on.any():
        w = 2.0 * math.pi * f
        wd = w * math.sqrt(max(1.0 - zeta * zeta, 0.0))
        tt = np.maximum(tau[on], 0.0)
        out[on] = np.exp(-zeta * w * tt) * (a * np.cos(wd * tt) + b * np.sin(wd * tt))
        if h > 0:
            x = np.clip((tau[on] + h) / ramp, 0.0, 1.0)
            out[on] *= x * x * (3.0 - 2.0 * x)
    return out


def ringing_start(t, resid, shift, band, n_freq=160, zetas=(0.01, 0.03, 0.1, 0.3)):
    """Starting values ``(a, b, f, zeta)`` of the ringing of one trace.

    Parameters
    ----------
    t, resid : ndarray
        Sample times [s] and the residuals (data - model) [N] of the fit
        without ringing.
    shift : float
        That fit's time shift [s] (the start of the ringing).
    band : (float, float)
        Frequency bounds [Hz] (:func:`ringing_bounds`).

    Returns
    -------
    tuple of float
        The ringing of least squares over the grid (log-spaced frequencies in
        ``band``, the damping ratios ``zetas``).
    """
    return ringing_candidates(t, resid, shift, band, 1, n_freq, zetas)[0]


def ringing_candidates(t, resid, shift, band, k=3, n_freq=160,
                       zetas=(0.01, 0.03, 0.1, 0.3), spacing=0.15):
    """The ``k`` best starts ``(a, b, f, zeta)`` of the grid of
    :func:`ringing_start`, best first, with frequencies at least a fraction
    ``spacing`` apart (fewer where the grid has fewer such minima)."""
    tau = np.asarray(t, float) - shift
    on = tau > 0
    y = np.asarray(resid, float)[on]
    tt = tau[on]
    if y.size < 4:
        return [(0.0, 0.0, math.sqrt(band[0] * band[1]), zetas[0])]
    lo, hi = band
    grid = []
    for f in np.geomspace(lo * 1.0001, hi * 0.9999, n_freq):
        w = 2.0 * math.pi * f
        for z in zetas:
            e = np.exp(-z * w * tt)
            wd = w * math.sqrt(1.0 - z * z)
            X = np.column_stack([e * np.cos(wd * tt), e * np.sin(wd * tt)])
            coef, *_ = np.linalg.lstsq(X, y, rcond=None)
            rss = float(np.sum((y - X @ coef) ** 2))
            grid.append((rss, float(coef[0]), float(coef[1]), float(f), float(z)))
    grid.sort(key=lambda g: g[0])
    out = []
    for g in grid:
        if all(abs(math.log(g[3] / o[3])) > spacing for o in out):
            out.append(g)
            if len(out) == k:
                break
    return [g[1:] for g in out]


def ringing_specs(j, start, band, scale):
    """The four parameter specs of the ringing of trace ``j``.

    ``start`` is ``(a, b, f, zeta)``; ``scale`` [N] the scale of the amplitudes
    (the trace's noise); amplitudes are bounded by ``±1e4 scale``."""
    from .engine import _Spec
    a, b, f, z = start
    lim = 1e4 * scale
    lo, hi = band
    f = min(max(f, lo * 1.001), hi * 0.999)
    z = min(max(z, ZETA_BOUNDS[0] * 1.01), ZETA_BOUNDS[1] * 0.99)
    return [_Spec(f"ringing_cos[{j}]", "lin", float(np.clip(a, -0.99 * lim, 0.99 * lim)),
                  -lim, lim, True, "N", "ringing", scale),
            _Spec(f"ringing_sin[{j}]", "lin", float(np.clip(b, -0.99 * lim, 0.99 * lim)),
                  -lim, lim, True, "N", "ringing", scale),
            _Spec(f"ringing_freq[{j}]", "log", float(f), lo, hi, True, "Hz", "ringing"),
            _Spec(f"ringing_zeta[{j}]", "logit", float(z), *ZETA_BOUNDS, True, "", "ringing")]


def ringing_units(n_traces):
    """Units of the ringing parameters of ``n_traces`` traces."""
    return {f"{k}[{j}]": u for j in range(n_traces) for k, u in _UNITS.items()}


def _check_ringing(ringing, fit_on):
    """The ringing option of :func:`~viscoimpact.identify.fit`: False, True or
    ``"auto"`` (False where no force is fitted and the option is ``"auto"``)."""
    if isinstance(ringing, (bool, np.bool_)):
        ringing = bool(ringing)
    elif not (isinstance(ringing, str) and ringing == "auto"):
        raise ValueError(f"ringing must be True, False or 'auto', got {ringing!r}")
    if ringing and fit_on == "displacement":
        if ringing is True:
            raise ValueError("ringing=True needs the force fitted (fit_on='force' or 'both'), "
                             "got fit_on='displacement'")
        return False
    return ringing


def _inside(spec, value):
    """``value`` moved strictly inside the bounds of ``spec`` (on its internal
    scale), for a start from a previous fit that ended on a bound."""
    from .engine import _fwd, _inv, _inv_bound
    lo = _inv_bound(spec.transform, spec.lo / spec.scale, False)
    hi = _inv_bound(spec.transform, spec.hi / spec.scale, True)
    try:
        u = _inv(spec.transform, value / spec.scale, spec.name)
    except ValueError:
        return spec.start
    if math.isfinite(lo) and math.isfinite(hi):
        eps = 1e-6 * (hi - lo)
        u = min(max(u, lo + eps), hi - eps)
    return float(spec.scale * _fwd(spec.transform, u))


def ringing_specs_from(plain, specs, starts=None):
    """The specs of the fits with ringing, one list per start: ``specs`` (the
    model and shifts) started at the fit without ringing ``plain``, and the
    ringing of each trace whose contact can hold one (:func:`ringing_bounds`)
    started at the candidates of :func:`ringing_candidates` on ``plain``'s
    residuals (the ``i``-th list: the ``i``-th candidate of every trace,
    ``starts`` lists at most, default :data:`STARTS`); a last list starts the
    model at ``specs``' own starting values (the guess), with the best
    candidate."""
    import dataclasses
    starts = STARTS if starts is None else int(starts)
    model = []
    for s in specs:
        if s.vary and s.name in plain.params and math.isfinite(plain.params[s.name]):
            s = dataclasses.replace(s, start=_inside(s, plain.params[s.name]))
        model.append(s)
    per_trace = []
    for j, d in enumerate(plain._data):
        band = ringing_bounds(d.summary.get("duration", math.nan), d.dt)
        if band is None:
            continue
        resid = np.asarray(d.force, float) - plain.predict(j)
        cands = ringing_candidates(d.t, resid, plain.params.get(f"shift[{j}]", 0.0), band,
                                   max(starts - 1, 1))
        per_trace.append((j, band, cands, float(d.sigma)))
    out = []
    for i in range(max(starts - 1, 1)):
        if i and all(i >= len(c) for _, _, c, _ in per_trace):
            break
        extra = [sp for j, band, c, sig in per_trace
                 for sp in ringing_specs(j, c[min(i, len(c) - 1)], band, sig)]
        out.append(model + extra)
    if starts > 1 and per_trace:
        guess = [s if s.kind == "shift" or is_ringing(s.name) else
                 next(g for g in specs if g.name == s.name) for s in model]
        out.append(guess + [sp for j, band, c, sig in per_trace
                            for sp in ringing_specs(j, c[0], band, sig)])
    return out


#: Starts of the fit with ringing (:func:`ringing_specs_from`): the grid's
#: best ringing with the fit without ringing's model, and with the model's own
#: starting values (the least squares have several minima: the model's
#: smooth onset trades against the first swing of the ringing).
STARTS = 2


#: Evidence [AICc units] the ringing must add to be kept by ``ringing="auto"``.
EVIDENCE = 10.0


def _keeps(plain, res, mode):
    """(keep, delta AICc, delta AICc of the AR likelihood) of the fit with
    ringing ``res`` against ``plain`` (:func:`ringing_choice`'s rule)."""
    from .diagnostics import ar_criteria
    delta_ar = float(ar_criteria(res)["aicc_ar"] - ar_criteria(plain)["aicc_ar"])
    delta_raw = float(res.aicc - plain.aicc)
    best = min(delta_raw, delta_ar)
    keep = mode is True or (math.isfinite(best) and best < -EVIDENCE
                            and (res.success or not plain.success))
    return keep, delta_raw, delta_ar


def ringing_choice(plain, res, mode):
    """The fit to report: ``res`` (with ringing) where ``mode`` is True, or
    (``mode="auto"``) where it lowers the AICc of ``plain`` by more than
    :data:`EVIDENCE` on the likelihood of independent residuals or on that of
    their AR model; ``diagnostics["ringing"]`` of the result says which and why.

    Why 10, not 0: the frequency is searched over a band, so the ringing fits
    white noise better than its four parameters suggest (a look-elsewhere
    effect): with a threshold of 0 (on the AR likelihood) it was kept on 20 of
    the 39 white-noise traces of a first run of the recovery study (seeds from
    3000, 4 families), with 10 on none of them.  In the run of
    ``benchmarks/results/study_identification_v4a.jsonl`` it was kept on 187 of
    190 ringing traces and 0 of 20 white ones (docs/identification.md section
    8; of the 3, 2 ringing fits stopped at the evaluation limit and 1 ended in
    a local minimum).  Why either likelihood: an AR(2--3) model of the
    residuals follows a damped oscillation, so the AR likelihood alone can miss
    a ringing that the fit removes (Hunt--Crossley seed 3004 of the study:
    reduced chi-square 4.68 -> 0.94 while the AR criterion rose by 8.2).
    """
    keep, delta_raw, delta_ar = _keeps(plain, res, mode)
    traces = {}
    for j in range(len(res._data or [])):
        keys = [f"{k}[{j}]" for k in RINGING_NAMES]
        if all(k in res.params for k in keys):
            a, b, f, z = (res.params[k] for k in keys)
            traces[j] = {"amplitude": float(math.hypot(a, b)), "freq": float(f),
                         "zeta": float(z)}
    best = min(delta_raw, delta_ar)
    keep = keep and bool(traces)
    info = {"mode": "auto" if mode == "auto" else "on", "fitted": bool(keep),
            "delta_aicc": delta_raw, "delta_aicc_ar": delta_ar,
            "traces": traces if keep else {}}
    what = f"AICc {delta_raw:+.4g}, AICc of the AR likelihood {delta_ar:+.4g}"
    if keep:
        info["reason"] = f"ringing fitted: {what} against the fit without it"
        res.diagnostics["ringing"] = info
        return res
    info["reason"] = (f"ringing not kept: {what} (kept below -{EVIDENCE:g})"
                      if math.isfinite(best) else "ringing not kept: its fit failed")
    plain.diagnostics["ringing"] = info
    return plain
