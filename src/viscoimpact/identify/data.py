"""Measured traces prepared for fitting.

:class:`TraceData` holds one trace (from a
:class:`~viscoimpact.lab.analysis.TraceAnalysis` or from raw arrays) with
its weights and the crude characteristics (duration, restitution, largest
displacement and force, loading exponent) from which
:func:`~viscoimpact.identify.guess` starts; ``_as_datasets`` accepts one
trace or a list of them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .._validate import as_param
from ..constants import STANDARD_GRAVITY

__all__ = ["TraceData"]


@dataclass
class TraceData:
    r"""One trace prepared for :func:`fit`.

    Usually made by :meth:`from_analysis` from a
    :class:`~viscoimpact.lab.analysis.TraceAnalysis`; can be made from raw
    arrays (the force history of a model, a trace from another tool).

    Attributes
    ----------
    t : ndarray
        Sample times [s], measured from (approximately) the contact start; the
        fit adds a time shift per trace.
    force : ndarray
        Contact force [N] at ``t`` (baseline removed).
    m, v0, g : float
        Impactor mass [kg], impact velocity [m/s], gravity during contact [m/s^2].
    sigma : float
        Noise standard deviation of ``force`` [N] (the weights).
    displacement_t, displacement : ndarray or None
        Displacement history [s], [m] for ``fit_on="displacement"`` or
        ``"both"``.
    sigma_displacement : float or None
        Its standard uncertainty [m].
    summary : dict
        ``duration``, ``restitution``, ``max_displacement``, ``max_force`` of
        the trace, for :func:`guess`.
    label : str
    dt : float
        Sampling interval [s] (scale of the time shift).
    v0_sd : float
        Standard uncertainty of ``v0`` [m/s] (0: exact); with a non-zero value
        the fit's intervals include its propagation (``v0`` stays fixed).
    baseline_noise : ndarray or None
        The record's noise before the impact, as a force [N] (baseline
        removed): the intervals of a fit also use its autocorrelation, which
        the fitted model cannot absorb (:mod:`~viscoimpact.identify.intervals`).
    """

    t: np.ndarray
    force: np.ndarray
    m: float
    v0: float
    g: float = STANDARD_GRAVITY
    sigma: float = 1.0
    displacement_t: np.ndarray | None = None
    displacement: np.ndarray | None = None
    sigma_displacement: float | None = None
    summary: dict = field(default_factory=dict)
    label: str = ""
    dt: float = 0.0
    v0_sd: float = 0.0
    baseline_noise: np.ndarray | None = None

    def __post_init__(self):
        self.t = np.asarray(as_param(self.t, "t", positive=False, unit="s"), float)
        self.force = np.asarray(as_param(self.force, "force", positive=False, unit="N"), float)
        if self.t.ndim != 1 or self.t.shape != self.force.shape or self.t.size < 3:
            raise ValueError(f"t and force must be 1-d arrays of the same length >= 3, got "
                             f"shapes {self.t.shape} and {self.force.shape}")
        if np.any(np.diff(self.t) <= 0):
            i = int(np.nonzero(np.diff(self.t) <= 0)[0][0]) + 1
            raise ValueError(f"t must increase strictly (sample {i})")
        self.m = float(as_param(self.m, "m", unit="kg"))
        self.v0 = float(as_param(self.v0, "v0", unit="m/s"))
        self.g = float(as_param(self.g, "g", allow_zero=True, unit="m/s^2"))
        self.sigma = float(as_param(self.sigma, "sigma", unit="N"))
        self.v0_sd = float(as_param(self.v0_sd, "v0_sd", allow_zero=True, unit="m/s"))
        if not self.dt:
            self.dt = float(np.median(np.diff(self.t)))
        if self.baseline_noise is not None:
            b = np.asarray(self.baseline_noise, float).reshape(-1)
            self.baseline_noise = b if b.size >= 8 and np.all(np.isfinite(b)) else None
        if not self.summary:
            self.summary = _crude_summary(self.t, self.force, self.m, self.v0, self.g)

    @classmethod
    def from_analysis(cls, analysis, label=""):
        """From a :class:`~viscoimpact.lab.analysis.TraceAnalysis`: the force
        samples around the contact (``window_time``, ``window_force``), the
        measured noise as the weight (a noise-free trace gets 1e-9 of the peak
        force), the integrated displacement with its uncertainty."""
        from ..lab.analysis import TraceAnalysis
        if not isinstance(analysis, TraceAnalysis):
            raise ValueError(f"analysis must be a TraceAnalysis, got {type(analysis).__name__}")
        sigma = analysis.force_noise_sd
        if not sigma > 0:
            sigma = 1e-9 * abs(analysis.max_force)
        summ = {k: float(getattr(analysis, k)) for k in ("duration", "restitution",
                                                          "max_displacement", "max_force")}
        summ["loading_exponent"] = _loading_exponent(analysis.t, analysis.force,
                                                     analysis.displacement,
                                                     analysis.time_of_max_force)
        sx = analysis.uncertainty.get("max_displacement", 0.0) or 1e-9 * analysis.max_displacement
        return cls(analysis.window_time, analysis.window_force, analysis.m, analysis.v0,
                   analysis.g, sigma, analysis.t, analysis.displacement, sx, summ,
                   label or (f"h0={analysis.h0 * 1e3:.4g} mm" if math.isfinite(analysis.h0)
                             else f"v0={analysis.v0:.4g} m/s"), analysis.dt,
                   _finite_or_zero(getattr(analysis, "v0_sd", 0.0)),
                   getattr(analysis, "baseline_force", None))


def _finite_or_zero(x):
    x = float(x or 0.0)
    return x if math.isfinite(x) and x > 0 else 0.0


def _loading_exponent(t, F, x, tM):
    """Log-log slope of F against x on the loading branch (20 % to 90 % of the
    largest force), a starting value of a power-law exponent (NaN if undefined)."""
    FM = float(np.max(F))
    sel = (t <= tM) & (F > 0.2 * FM) & (F < 0.9 * FM) & (x > 0)
    if sel.sum() < 3:
        return math.nan
    n = float(np.polyfit(np.log(x[sel]), np.log(F[sel]), 1)[0])
    return min(max(n, 1.0), 5.0) if math.isfinite(n) else math.nan


def _crude_summary(t, F, m, v0, g):
    FM = float(np.max(F))
    on = np.nonzero(F > 0.02 * FM)[0]
    if on.size < 2:
        return {"duration": math.nan, "restitution": math.nan, "max_displacement": math.nan,
                "max_force": FM}
    i0, i1 = on[0], on[-1]
    tt, ff = t[i0:i1 + 1], F[i0:i1 + 1]
    a = g - ff / m
    v = v0 + np.concatenate([[0.0], np.cumsum(0.5 * (a[1:] + a[:-1]) * np.diff(tt))])
    x = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(tt))])
    return {"duration": float(tt[-1] - tt[0]), "restitution": float(-v[-1] / v0),
            "max_displacement": float(np.max(x)), "max_force": FM}


def _as_datasets(data):
    from ..lab.analysis import TraceAnalysis
    items = data if isinstance(data, (list, tuple)) else [data]
    if not items:
        raise ValueError("data must be a TraceAnalysis, a TraceData or a non-empty list of them")
    out = []
    for i, d in enumerate(items):
        if isinstance(d, TraceAnalysis):
            out.append(TraceData.from_analysis(d))
        elif isinstance(d, TraceData):
            out.append(d)
        else:
            raise ValueError(f"data[{i}] must be a TraceAnalysis or a TraceData, got "
                             f"{type(d).__name__}")
    return out
