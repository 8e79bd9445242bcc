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
contact (:math:`H` the unit step; :math:`a_j \ne 0` is a mode already moving
when the contact starts, as after a ringing excited at the first touch).

The start :math:`t_j` is held in each fit: the model's contact start (its
fitted ``shift[j]``) of the fit without ringing, then, in a second fit, that of
the first fit with ringing.  Measured on the recovery study's Hunt--Crossley
traces with ringing (30 seeds from 5000; z = error / stated standard error of
n on the fit's internal scale):

* a start that moves with the shift makes the least squares jump wherever it
  crosses a sample: the fit stuck at whole samples of shift, with far too
  small a standard error of the shift and, through it, of the exponent
  (seeds 5001, 5012, 5024: n = 3.57, 2.71, 2.69 with 95 % intervals of
  +-0.05, truth 3; sd of z 6.6);
* the detected contact start (the trace's origin) as the start: a smooth onset
  is detected samples late and the first swings of the ringing go to the
  model's onset: n low by 0.8 standard errors on average (mean z -0.83);
* held at the model's start (this): mean z 0.14, sd of z 1.8 (the remaining
  shortfall of the Hunt--Crossley coverage, docs/identification.md section 8).  Its
parameters are ``ringing_cos[j]``, ``ringing_sin[j]`` [N], ``ringing_freq[j]``
[Hz] and ``ringing_zeta[j]`` [-].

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

__all__ = ["RINGING_NAMES", "ringing_bounds", "ringing_start", "ringing_term"]

#: Parameter names of the ringing of trace ``j``: ``f"{name}[{j}]"``.
RINGING_NAMES = ("ringing_cos", "ringing_sin", "ringing_freq", "ringing_zeta")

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
    lo = 1.5 / tc if math.isfinite(tc) and tc > 0 else 10.0 * (1.0 / dt) / 1e3
    hi = 0.45 / dt
    if not lo < 0.9 * hi:
        return None
    return lo, hi


def ringing_term(t, shift, a, b, f, zeta):
    """The ringing of one trace at times ``t`` [s], started at ``shift`` [s]
    (see the module docstring)."""
    tau = np.asarray(t, float) - shift
    out = np.zeros(tau.shape)
    on = tau > 0
    if on.any():
        w = 2.0 * math.pi * f
        wd = w * math.sqrt(max(1.0 - zeta * zeta, 0.0))
        tt = tau[on]
        out[on] = np.exp(-zeta * w * tt) * (a * np.cos(wd * tt) + b * np.sin(wd * tt))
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
    tau = np.asarray(t, float) - shift
    on = tau > 0
    y = np.asarray(resid, float)[on]
    tt = tau[on]
    best = (math.inf, 0.0, 0.0, math.sqrt(band[0] * band[1]), zetas[0])
    if y.size < 4:
        return best[1:]
    lo, hi = band
    for f in np.geomspace(lo * 1.0001, hi * 0.9999, n_freq):
        w = 2.0 * math.pi * f
        for z in zetas:
            e = np.exp(-z * w * tt)
            wd = w * math.sqrt(1.0 - z * z)
            X = np.column_stack([e * np.cos(wd * tt), e * np.sin(wd * tt)])
            coef, *_ = np.linalg.lstsq(X, y, rcond=None)
            rss = float(np.sum((y - X @ coef) ** 2))
            if rss < best[0]:
                best = (rss, float(coef[0]), float(coef[1]), float(f), float(z))
    return best[1:]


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


def ringing_specs_from(plain, specs):
    """The specs of the fit with ringing: ``specs`` (the model and shifts)
    started at the fit without ringing ``plain``, and the ringing of each
    trace whose contact can hold one (:func:`ringing_bounds`), started by
    :func:`ringing_start` on ``plain``'s residuals."""
    import dataclasses
    out = []
    for s in specs:
        if s.vary and s.name in plain.params and math.isfinite(plain.params[s.name]):
            s = dataclasses.replace(s, start=_inside(s, plain.params[s.name]))
        out.append(s)
    for j, d in enumerate(plain._data):
        band = ringing_bounds(d.summary.get("duration", math.nan), d.dt)
        if band is None:
            continue
        resid = np.asarray(d.force, float) - plain.predict(j)
        start = ringing_start(d.t, resid, plain.params.get(f"shift[{j}]", 0.0), band)
        out.extend(ringing_specs(j, start, band, float(d.sigma)))
    return out


#: Evidence [AICc units] the ringing must add to be kept by ``ringing="auto"``.
EVIDENCE = 10.0


def restart_specs(res, specs):
    """``specs`` started at the solution of the fit ``res``."""
    import dataclasses
    return [dataclasses.replace(s, start=_inside(s, res.params[s.name]))
            if s.vary and math.isfinite(res.params.get(s.name, math.nan)) else s
            for s in specs]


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
    from .diagnostics import ar_criteria
    delta_ar = float(ar_criteria(res)["aicc_ar"] - ar_criteria(plain)["aicc_ar"])
    delta_raw = float(res.aicc - plain.aicc)
    traces = {}
    for j in range(len(res._data or [])):
        keys = [f"{k}[{j}]" for k in RINGING_NAMES]
        if all(k in res.params for k in keys):
            a, b, f, z = (res.params[k] for k in keys)
            traces[j] = {"amplitude": float(math.hypot(a, b)), "freq": float(f),
                         "zeta": float(z)}
    best = min(delta_raw, delta_ar)
    keep = mode is True or (math.isfinite(best) and best < -EVIDENCE and bool(traces)
                            and (res.success or not plain.success))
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
