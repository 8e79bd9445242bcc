r"""From a drop-test trace to the impact characteristics.

A drop-weight test records either the contact force :math:`F(t)` (a load
cell under the specimen or in the impactor) or the acceleration :math:`a(t)`
of the impactor (an accelerometer on it).  :func:`analyze_trace` takes such a
record as calibrated arrays ``t, signal`` (SI units; from
:func:`viscoimpact.lab.trace.read_trace_csv`, a reader and its calibration, or
a segment of a longer record) and gives every quantity of the paper's Table 1
and Sections 2--8:

* contact start and end, found robustly in the presence of noise and of a
  sensor offset (:mod:`viscoimpact.lab.contact`);
* the impactor's velocity and displacement by integration from the known
  impact velocity :math:`v_0` at the contact start,

  .. math:: \ddot x = g - F/m,\qquad \dot x(t_s) = v_0,\quad x(t_s) = 0

  (for an accelerometer :math:`F = m(g - a)`, :math:`a` positive downwards,
  i.e. into the layer);
* contact duration, maximum force and displacement and their times, the
  restitution :math:`e_* = -\dot x(t_c)/v_0`, the energy balance
  (:math:`\Delta E/E_0 = 1 - e_*^2`, the work of gravity during contact, the
  work done on the layer), and with a :class:`~viscoimpact.lab.specimen.Specimen`
  :math:`E_{\max}`, :math:`E_{10}`, :math:`\sigma_{\max}`, :math:`\epsilon_{\max}`
  (Section 10 of Argatov 2013, cited in :mod:`viscoimpact.lab`);
* the metrics labs report (:mod:`viscoimpact.lab.metrics`: loading rates,
  strain rates, ASTM D7136 energies and densities, g-max and HIC, the ISO
  6603-2 points, Dynatup-style histories);
* a standard uncertainty of every scalar, propagated from the noise, the
  edge locations and the impact velocity (see "Uncertainties");
* plausibility checks (:mod:`viscoimpact.lab.plausibility`): a result that
  cannot be physical is flagged (``plausible``, ``checks``, an
  ``"implausible: ..."`` warning naming what to check) or, with
  ``plausibility="raise"``, an error; never silent.

:func:`analyze_csv` is :func:`~viscoimpact.lab.trace.read_trace_csv` followed
by :func:`analyze_trace`.

The kinematics
--------------
After the detection (:mod:`viscoimpact.lab.contact`, steps 1--4: baseline,
thresholds, sub-sample edges, peak force):

* *Integration* on the contact grid (edge, samples, edge): composite Simpson
  (``scipy.integrate.cumulative_simpson``) over the samples, trapezoids on
  the two partial edge intervals (exact for the linear edge model).
* *Maximum displacement*: :math:`t_m` where the velocity changes sign
  (linear interpolation), :math:`x_m` by cubic Hermite interpolation.

Uncertainties
-------------
Every scalar :math:`q` of the result gets a standard uncertainty
(``uncertainty[q]``) from independent sources, combined in quadrature and
kept apart in ``uncertainty_budget``:

* ``noise``: the measured noise of the record, propagated by Monte Carlo (a
  parametric bootstrap): the record around the contact is perturbed
  ``mc_samples`` times by Gaussian noise of the baseline's standard deviation
  and lag-1 autocorrelation (an AR(1) process, so that a filtered record's
  correlated noise integrates as it should) plus a common offset of the
  baseline mean's error; the edges are located again
  (:func:`~viscoimpact.lab.contact.edges`) and every quantity recomputed, on
  the samples of the nominal grid while they stay inside (which sample next
  to an edge is used is the sampling phase's, below); the sample standard
  deviation is the noise part (relative precision :math:`1/\sqrt{2K}`, 9 %
  with the default :math:`K = 64`).  The energy residual, a check of the
  integration, is recomputed at the nominal edges: an edge moved against the
  samples changes it only as a change of the sampling phase does;
* ``start_edge``, ``end_edge``: the part of each edge's uncertainty that is not
  noise -- where in its sampling interval a force step (or a smooth edge)
  lies, :math:`\Delta t/\sqrt{12}`, a tenth of that for a ramp -- times the
  derivative of :math:`q` with respect to the edge time (central
  differences; a force step moves along its extrapolation line); 0 for the
  energy residual, which a shift of the edge and the samples together leaves
  unchanged;
* ``v0``: the impact velocity's uncertainty ``v0_sd`` times
  :math:`\partial q/\partial v_0` (central difference over :math:`\pm`
  ``v0_sd``; the derivatives are kept in ``v0_sensitivity`` even when
  ``v0_sd`` is 0, e.g. :math:`\partial e_*/\partial v_0 = -(1 + e_*)/v_0`);
* ``integration``: the sampling phase -- where the samples fall inside the
  contact (the impact's place inside its sampling interval, uniform over
  impacts) moves the partial edge intervals, integrated as straight lines
  (the work over one, a cubic, is off by about :math:`S^2 h^4/(8m)` at a
  force rate :math:`S`, :math:`h` anywhere in :math:`(0.1, 1.1]\,\Delta t`), and
  the samples' places on the curve: the standard deviation of :math:`q` over
  the contact sampled again at 16 phases (the samples inside smoothed by a
  cubic Savitzky--Golay filter of 7, a cubic spline, the edge lines; a ramp
  edge stays, a step edge moves with the samples, so that with a step edge,
  whose place in its interval the edge term holds, only the energy residual
  takes it; :func:`~viscoimpact.lab.propagation._phase_runs`); and for the
  works :math:`\int F v\,dt` their difference from the impactor's energy
  balance at the same instant (two routes of integration of the same
  quantity), in quadrature.  The energy residual of a Maxwell impact at 29
  samples per contact: 1.65e-5 of :math:`E_0` from the phase, 6.4e-6 from the
  noise.

The HIC's noise part is linearised (:math:`\sigma_H = 2.5 H\sigma_I/I` with
:math:`I` the integral over its window) instead of recomputed.  Bias is not
included: the unseen part of a smooth edge (estimated in ``unseen_start``,
``unseen_end``, with a warning when it exceeds a sample), the finite
differences of :math:`E_{\max}` and of the loading rate at a few tens of
samples per contact (and the Monte Carlo around an already noisy maximum of
a derivative understates its spread by about a third; see the tests).  All
times are taken from the contact start and the record's first sample, so the
uncertainties do not depend on the origin of its clock.

The trace must contain at least 20 samples
(:data:`~viscoimpact.lab.trace.MIN_SAMPLES`), at least 10 of them before the
impact (the baseline, :data:`~viscoimpact.lab.contact.MIN_BASELINE`), and at
least :data:`MIN_CONTACT` inside the contact.

Sign conventions: force positive in compression (the layer pushes the
impactor back), displacement and velocity positive into the layer,
acceleration positive downwards.  A sensor with the opposite sign needs
``polarity=-1`` (e.g. an accelerometer that reads the deceleration as
positive).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .._validate import as_param
from ..constants import STANDARD_GRAVITY
from .contact import detect, edges, unseen_edges
from .metrics import LabMetrics, absorbed_energy, cumulative_integral
from .metrics import modulus_curve as _modulus_curve
from .plausibility import ImplausibleResultError, check_plausibility
from .propagation import contact_grid, evaluate, propagate
from .specimen import SIGMA_10, Specimen
from .trace import check_kind, check_trace, read_trace_csv

__all__ = ["TraceAnalysis", "analyze_trace", "analyze_csv", "MIN_CONTACT", "MC_SAMPLES"]

#: Least number of samples inside the contact.
MIN_CONTACT = 5

#: Default number of Monte Carlo realisations of the noise (module notes).
MC_SAMPLES = 64



from .._display import Display  # noqa: E402  (short repr, HTML table: issue 18)


@dataclass(repr=False)
class TraceAnalysis(Display):
    r"""Everything :func:`analyze_trace` finds in one trace (SI units).

    Times of events are measured from the contact start :math:`t_s`.

    Attributes
    ----------
    kind : str
        ``"force"`` or ``"acceleration"``.
    m, v0, h0, g : float
        Impactor mass [kg], impact velocity [m/s], drop height [m] (NaN if
        ``v0`` was given), gravity during contact [m/s^2].
    t_start, t_end : float
        Contact start :math:`t_s` and end in the record's time base [s].
    duration : float
        Contact duration :math:`t_c` [s].
    restitution : float
        :math:`e_* = -\dot x(t_c)/v_0` [-].
    restitution_impulse : float
        :math:`\int_{t_m}^{t_c}F\,dt / \int_0^{t_m}F\,dt` [-] (Poisson).
    rebound : bool
        Whether the impactor leaves the layer upwards (:math:`e_* > 0`).
    max_force, time_of_max_force : float
        :math:`F_M` [N] and :math:`t_M` [s].
    max_displacement, time_of_max_displacement : float
        :math:`x_m` [m] and :math:`t_m` [s].
    displacement_at_separation, velocity_at_separation : float
        :math:`x(t_c)` [m] (the unrecovered indentation) and :math:`\dot x(t_c)` [m/s].
    impulse : float
        :math:`\int_0^{t_c} F\,dt` [N s].
    energy_initial, energy_rebound : float
        :math:`E_0 = \tfrac12 m v_0^2` and :math:`\tfrac12 m\dot x(t_c)^2` [J].
    energy_loss_ratio : float
        :math:`\Delta E/E_0 = 1 - e_*^2` [-] (Section 1 of Argatov 2013).
    work_gravity : float
        Work of the impactor's weight during contact, :math:`m g\,x(t_c)` [J].
    work_layer : float
        Net work done on the layer, :math:`\int F\,dx` [J] (the energy it
        dissipated or kept): :math:`\tfrac12 m\dot x_c^2 = E_0 + W_g - W_{\rm layer}`.
    work_compression, work_restitution : float
        Work absorbed by the layer until :math:`t_m` and returned after it [J].
    energy_residual : float
        :math:`(\tfrac12 m\dot x_c^2 - E_0 - W_g + W_{\rm layer})/E_0`, a check of
        the numerical integration (should be ~1e-4 or less).
    E_max, time_of_E_max, E_10, time_of_E_10, sigma_ref : float
        Incremental dynamic moduli [Pa] of Section 10 (NaN without a specimen,
        :math:`E_{10}` NaN if the stress never reaches ``sigma_ref``).
    sigma_max, eps_max : float
        :math:`F_M/(\pi a^2)` [Pa] and :math:`x_m/h` [-] (NaN without a specimen).
    baseline, noise_sd : float
        Zero level and noise of the raw signal, in its SI unit (N or m/s^2).
    force_noise_sd : float
        The noise as a force [N].
    threshold, release : float
        Detection and release levels in noise standard deviations.
    start_edge, end_edge : str
        ``"ramp"`` (located by extrapolation), ``"step"`` (a jump of the
        force, located at the middle of its sampling interval) or
        ``"smooth"`` (the force leaves the baseline gently; the part below the
        release level is missed).
    n_baseline, n_contact : int
        Samples used for the baseline and samples inside the contact.
    dt : float
        Median sampling interval [s].
    uncertainty : dict
        One-standard-deviation estimate [SI] of every scalar result (keys: the
        field names, e.g. ``duration``, ``restitution``, ``max_force``,
        ``max_displacement``, ``impulse``, ``E_max``, and the
        :class:`~viscoimpact.lab.metrics.LabMetrics` names), from the noise,
        the edges and ``v0_sd`` combined (module notes).
    warnings : list of str
        Conditions that make a result doubtful (each tells something: none
        fires on a clean record).
    t, force, acceleration, velocity, displacement : ndarray
        Histories on the contact grid (start edge, samples, end edge); ``t``
        from the contact start.
    window_time, window_force : ndarray
        Baseline-subtracted force [N] of the samples around the contact (10 %
        of the duration, at least 3 samples, on each side), times from the
        contact start; what :func:`viscoimpact.identify.fit` fits.
    specimen : Specimen or None
    v0_sd : float
        Standard uncertainty of ``v0`` [m/s] that was propagated (0: exact).
    polarity : int
        The sensor sign used (1 or -1).
    metrics : LabMetrics
        The lab metrics (:mod:`viscoimpact.lab.metrics`): loading and strain
        rates, ASTM D7136 energies and densities, g-max, HIC, ISO 6603-2 points.
    uncertainty_budget : dict
        ``{"noise" | "start_edge" | "end_edge" | "v0" | "integration": {name: sd}}``,
        the parts of ``uncertainty`` [SI] (module notes).
    v0_sensitivity : dict
        :math:`\partial q/\partial v_0` of every scalar [its unit per m/s].
    unseen_start, unseen_end : float
        Estimated part of a smooth edge below the release level that the
        detection does not see [s] (0 or NaN for ramps and steps;
        :mod:`viscoimpact.lab.contact`).
    opposite_peak : float
        Largest excursion of the record below its baseline, as a force [N]
        (positive; larger than ``max_force`` for a reversed sensor).
    checks : list of Finding
        What :func:`~viscoimpact.lab.plausibility.check_plausibility` found.
    plausible : bool
        No check of level ``"error"`` fired.
    baseline_force : ndarray
        The record before the impact (the baseline's samples), as a force [N]
        with the baseline removed: the noise whose autocorrelation the
        intervals of a fit use (:mod:`viscoimpact.identify.intervals`).
    """

    kind: str
    m: float
    v0: float
    h0: float
    g: float
    t_start: float
    t_end: float
    duration: float
    restitution: float
    restitution_impulse: float
    rebound: bool
    max_force: float
    time_of_max_force: float
    max_displacement: float
    time_of_max_displacement: float
    displacement_at_separation: float
    velocity_at_separation: float
    impulse: float
    energy_initial: float
    energy_rebound: float
    energy_loss_ratio: float
    work_gravity: float
    work_layer: float
    work_compression: float
    work_restitution: float
    energy_residual: float
    E_max: float
    time_of_E_max: float
    E_10: float
    time_of_E_10: float
    sigma_ref: float
    sigma_max: float
    eps_max: float
    baseline: float
    noise_sd: float
    force_noise_sd: float
    threshold: float
    release: float
    start_edge: str
    end_edge: str
    n_baseline: int
    n_contact: int
    dt: float
    uncertainty: dict
    warnings: list
    t: np.ndarray = field(repr=False)
    force: np.ndarray = field(repr=False)
    acceleration: np.ndarray = field(repr=False)
    velocity: np.ndarray = field(repr=False)
    displacement: np.ndarray = field(repr=False)
    window_time: np.ndarray = field(repr=False)
    window_force: np.ndarray = field(repr=False)
    specimen: Specimen | None = field(default=None, repr=False)
    v0_sd: float = 0.0
    polarity: int = 1
    metrics: LabMetrics = field(default_factory=LabMetrics, repr=False)
    uncertainty_budget: dict = field(default_factory=dict, repr=False)
    v0_sensitivity: dict = field(default_factory=dict, repr=False)
    unseen_start: float = math.nan
    unseen_end: float = math.nan
    opposite_peak: float = math.nan
    checks: list = field(default_factory=list)
    plausible: bool = True
    baseline_force: np.ndarray | None = field(default=None, repr=False)

    _ARRAYS = ("t", "force", "acceleration", "velocity", "displacement", "window_time",
               "window_force", "specimen", "baseline_force")

    @property
    def stress(self):
        """Engineering stress history :math:`F/(\\pi a^2)` [Pa] (needs a specimen)."""
        self._need_specimen("stress")
        return self.force / float(self.specimen.area)

    @property
    def strain(self):
        """Engineering strain history :math:`x/h` [-] (needs a specimen)."""
        self._need_specimen("strain")
        return self.displacement / float(self.specimen.thickness)

    def _need_specimen(self, what):
        if self.specimen is None:
            raise ValueError(f"{what} needs a specimen: analyze_trace(..., "
                             f"specimen=viscoimpact.Specimen(radius, thickness))")

    def to_dict(self):
        """All scalar results (and ``uncertainty``, ``warnings``) as plain Python
        values, SI units; histories are left out (see :meth:`histories`)."""
        out = {}
        for k in self.__dataclass_fields__:
            if k in self._ARRAYS:
                continue
            v = getattr(self, k)
            if isinstance(v, (np.floating, np.integer)):
                v = v.item()
            elif isinstance(v, LabMetrics):
                v = v.to_dict()
            elif k == "uncertainty_budget":
                v = {a: {c: float(d) for c, d in b.items()} for a, b in v.items()}
            elif isinstance(v, dict):
                v = {a: float(b) for a, b in v.items()}
            elif k == "checks":
                v = [c.to_dict() for c in v]
            elif isinstance(v, list):
                v = list(v)
            elif isinstance(v, (bool, np.bool_)):
                v = bool(v)
            out[k] = v
        if self.specimen is not None:
            out["radius"] = float(self.specimen.radius)
            out["thickness"] = float(self.specimen.thickness)
        return out

    def to_pandas(self):
        """The scalar results as a one-row :class:`pandas.DataFrame` (SI units;
        ``uncertainty`` as ``<name>_uncertainty`` columns, the ``metrics`` as
        columns of their own, ``warnings`` and the ``checks``' rules joined)."""
        import pandas as pd
        d = self.to_dict()
        unc = d.pop("uncertainty")
        for k in ("uncertainty_budget", "v0_sensitivity"):
            d.pop(k)
        d.update(d.pop("metrics"))
        d["warnings"] = "; ".join(d["warnings"])
        d["checks"] = "; ".join(c["rule"] for c in d["checks"])
        for k, v in unc.items():
            d[f"{k}_uncertainty"] = v
        return pd.DataFrame([d])

    def histories(self):
        """The contact histories as a :class:`pandas.DataFrame`: ``t`` [s] from the
        contact start, ``force`` [N], ``acceleration`` [m/s^2], ``velocity``
        [m/s], ``displacement`` [m] and, with a specimen, ``stress`` [Pa] and
        ``strain`` [-]."""
        import pandas as pd
        return pd.DataFrame(self.history_columns())

    def history_columns(self):
        """The histories of :meth:`histories` as a dict of arrays (no pandas)."""
        cols = {"t": self.t, "force": self.force, "acceleration": self.acceleration,
                "velocity": self.velocity, "displacement": self.displacement}
        if self.specimen is not None:
            cols["stress"] = self.stress
            cols["strain"] = self.strain
        return cols

    @property
    def energy(self):
        """Work done on the specimen, :math:`U(t) = \\int_0^t F\\,dx` [J], on the
        contact grid (Dynatup's energy history)."""
        return cumulative_integral(self.t, self.force * self.velocity)

    @property
    def absorbed_energy(self):
        """ASTM D7136 :math:`E_a(t) = \\tfrac12 m(v_0^2 - v^2) + m g\\,\\delta` [J] on the
        contact grid (equal to :attr:`energy` up to the integration error)."""
        return absorbed_energy(self.velocity, self.displacement, self.m, self.v0, self.g)

    def dynatup(self):
        """Dynatup-style histories as a dict of arrays: ``t`` [s] from the contact
        start, ``F`` [N], ``v`` [m/s], ``D`` (deflection) [m], ``U`` (energy
        :math:`\\int F\\,dD`) [J] and ``E_a`` (ASTM D7136) [J]."""
        return {"t": self.t, "F": self.force, "v": self.velocity, "D": self.displacement,
                "U": self.energy, "E_a": self.absorbed_energy}

    def modulus_curve(self):
        """The incremental dynamic modulus on the loading branch (samples inside
        the contact, edges left out): a dict of arrays ``t`` [s], ``strain``,
        ``stress`` [Pa], ``E_dyn`` [Pa]
        (:func:`~viscoimpact.lab.metrics.modulus_curve`; needs a specimen)."""
        self._need_specimen("modulus_curve")
        sl = slice(1, -1)
        return _modulus_curve(self.t[sl], self.force[sl], self.displacement[sl],
                              self.specimen)

    def value(self, name):
        """A scalar result by name: a field or a :class:`LabMetrics` field."""
        if name in LabMetrics.names():
            return getattr(self.metrics, name)
        v = getattr(self, name, None)
        if not isinstance(v, (float, int, np.floating, np.integer)) or isinstance(v, bool):
            raise ValueError(f"name must be a scalar result of the analysis, got {name!r}")
        return float(v)

    def report(self):
        """The lab report: every scalar with its standard uncertainty (SI units),
        the warnings and the checks, as text."""
        rows = []
        names = list(self.uncertainty)
        w = max(len(k) for k in names) if names else 10
        for k in names:
            v = self.value(k)
            u = self.uncertainty[k]
            rows.append(f"{k:<{w}s}  {v: .6g}  +/- {u:.2g}")
        rows += [f"warning: {x}" for x in self.warnings]
        rows += [f"check {c.level}: {c.message}" for c in self.checks if c.level == "error"]
        return "\n".join(rows)

    def __str__(self):
        rows = [("duration", self.duration * 1e3, "ms"),
                ("restitution", self.restitution, ""),
                ("max_force", self.max_force, "N"),
                ("time_of_max_force", self.time_of_max_force * 1e3, "ms"),
                ("max_displacement", self.max_displacement * 1e3, "mm"),
                ("time_of_max_displacement", self.time_of_max_displacement * 1e3, "ms"),
                ("energy_loss_ratio", self.energy_loss_ratio, "")]
        if self.specimen is not None:
            rows += [("sigma_max", self.sigma_max / 1e6, "MPa"),
                     ("eps_max", self.eps_max, ""),
                     ("E_max", self.E_max / 1e6, "MPa"), ("E_10", self.E_10 / 1e6, "MPa")]
        return "\n".join(f"{k:<26s} {v:.6g} {u}".rstrip() for k, v, u in rows)


def _number(x, name, unit, allow_zero=False):
    return float(as_param(x, name, allow_zero=allow_zero, unit=unit))


def _v0_of(v0, h0, g, v0_sd, h0_sd):
    """``(v0, h0 or NaN, v0_sd)`` from the velocity arguments of :func:`analyze_trace`."""
    if (v0 is None) == (h0 is None):
        raise ValueError("give exactly one of v0 (impact velocity) and h0 (drop height)")
    if h0_sd is not None and h0 is None:
        raise ValueError("h0_sd needs h0 (the drop height whose uncertainty it is)")
    est_sd = None
    if v0 is not None and not isinstance(v0, (int, float, np.number)) \
            and hasattr(v0, "sd") and (hasattr(v0, "v0") or hasattr(v0, "value")):
        est_sd = v0.sd
        v0 = v0.v0 if hasattr(v0, "v0") else v0.value
    if v0 is not None:
        v = _number(v0, "v0", "m/s")
        h = math.nan
    else:
        h = _number(h0, "h0", "m")
        if g <= 0:
            raise ValueError(f"h0 needs g > 0 m/s^2 to give an impact velocity (v0 = sqrt(2 g "
                             f"h0)), got g={g!r}")
        v = math.sqrt(2.0 * g * h)
    sd = 0.0
    if est_sd is not None:
        sd = _number(est_sd, "v0.sd", "m/s", allow_zero=True)
    if v0_sd is not None:
        sd = _number(v0_sd, "v0_sd", "m/s", allow_zero=True)
    if h0_sd is not None:
        if v0_sd is not None:
            raise ValueError("give v0_sd or h0_sd, not both")
        sd = g * _number(h0_sd, "h0_sd", "m", allow_zero=True) / v   # dv0/dh0 = g/v0
    if not sd < v:
        raise ValueError(f"v0_sd must be smaller than v0 = {v!r} m/s, got {sd!r} m/s")
    return v, h, sd


def analyze_trace(t, signal, kind="force", m=None, v0=None, h0=None, g=STANDARD_GRAVITY,
                  specimen=None, *, polarity=1, baseline=None, offset=None, noise=None,
                  threshold=5.0, release=2.0, sigma_ref=SIGMA_10, smooth=None, v0_sd=None,
                  h0_sd=None, hic_window=None, plausibility="warn", mc_samples=MC_SAMPLES,
                  mc_seed=0):
    r"""Analyse a drop-test trace: contact, histories, every characteristic, its
    uncertainty and its plausibility.

    Parameters
    ----------
    t : array_like, shape (M,)
        Sample times [s], strictly increasing, ``M >= 20``; any origin.
    signal : array_like, shape (M,)
        Contact force [N] (``kind="force"``, positive in compression) or
        impactor acceleration [m/s^2] (``kind="acceleration"``, positive
        downwards, i.e. into the layer: :math:`g` in free fall).  A constant
        offset is removed (the baseline).
    kind : {"force", "acceleration"}
        What ``signal`` is.
    m : float
        Impactor mass [kg], ``> 0`` (required).
    v0 : float or estimate, optional
        Impact velocity [m/s], ``> 0``, at the contact start; or an estimate
        with attributes ``v0`` (or ``value``) and ``sd`` [m/s], whose ``sd`` is
        propagated.
    h0 : float, optional
        Drop height [m] instead of ``v0``: :math:`v_0 = \sqrt{2 g h_0}` (needs
        ``g > 0``).
    g : float, optional
        Gravity acting on the impactor during contact [m/s^2], ``>= 0``
        (default 9.80665, a drop test; 0 for a horizontal impact).
    specimen : Specimen, optional
        Sample geometry for :math:`\sigma_{\max}`, :math:`\epsilon_{\max}`,
        :math:`E_{\max}`, :math:`E_{10}`, the rates and the energy densities
        (NaN without it).
    polarity : {1, -1}, optional
        Sign of the sensor relative to the conventions above.
    baseline : int, optional
        Number of leading samples that are certainly before the impact (default:
        found automatically).
    offset : float, optional
        Known zero level of ``signal`` (its unit); default the baseline mean.
    noise : float, optional
        Known noise standard deviation of ``signal`` (its unit), ``> 0``;
        default from the baseline.
    threshold : float, optional
        Detection level in noise standard deviations, ``> 0`` (default 5).
    release : float, optional
        Release (hysteresis) level, ``0 < release <= threshold`` (default 2).
    sigma_ref : float, optional
        Reference stress of :math:`E_{10}` [Pa] (default 10 MPa).
    smooth : int, optional
        Odd window (samples, ``>= 5``) of a cubic Savitzky--Golay filter
        applied to the force before it is differentiated for :math:`E_{\max}`,
        :math:`E_{10}` and the loading rate (default none; finite differences
        amplify noise by about :math:`1/(\omega_0\Delta t)`).
    v0_sd : float, optional
        Standard uncertainty of ``v0`` [m/s], ``0 <= v0_sd < v0`` (default 0,
        or the estimate's ``sd``); propagated into every quantity.
    h0_sd : float, optional
        Standard uncertainty of ``h0`` [m] instead: ``v0_sd = g h0_sd / v0``.
    hic_window : float, optional
        Largest HIC window [s] (default none, ASTM F1292; 0.015 for HIC15).
    plausibility : {"warn", "raise"}, optional
        What a result that cannot be physical does
        (:mod:`viscoimpact.lab.plausibility`): be recorded in ``checks``,
        ``plausible`` (False) and ``warnings`` (``"implausible: ..."``; default),
        or raise :class:`~viscoimpact.lab.plausibility.ImplausibleResultError`
        (a ``ValueError`` carrying the analysis).
    mc_samples : int, optional
        Monte Carlo realisations of the noise, ``>= 8`` (default 64).
    mc_seed : int, optional
        Seed of those realisations (default 0: the same record gives the same
        uncertainties).

    Returns
    -------
    TraceAnalysis

    Notes
    -----
    The detector is described in :mod:`viscoimpact.lab.contact`, the
    integration and the uncertainties in the module notes, the metrics in
    :mod:`viscoimpact.lab.metrics`.

    Raises
    ------
    ValueError
        Bad inputs (naming the parameter), NaN or non-increasing samples
        (naming the sample), too few samples, no contact found, a contact
        that starts before or ends after the record;
        :class:`~viscoimpact.lab.plausibility.ImplausibleResultError` for an
        unphysical result with ``plausibility="raise"``.
    """
    check_kind(kind)
    if m is None:
        raise ValueError("m (impactor mass in kg) is required")
    m = float(as_param(m, "m", unit="kg"))
    g = float(as_param(g, "g", allow_zero=True, unit="m/s^2"))
    v0, h0v, v0_sd = _v0_of(v0, h0, g, v0_sd, h0_sd)
    if polarity not in (1, -1):
        raise ValueError(f"polarity must be 1 or -1, got {polarity!r}")
    threshold = float(as_param(threshold, "threshold", unit="noise sd"))
    release = float(as_param(release, "release", unit="noise sd"))
    if release > threshold:
        raise ValueError(f"release must be <= threshold ({threshold!r}), got {release!r}")
    sigma_ref = float(as_param(sigma_ref, "sigma_ref", unit="Pa"))
    if specimen is not None and not isinstance(specimen, Specimen):
        raise ValueError(f"specimen must be a viscoimpact.Specimen, got "
                         f"{type(specimen).__name__}")
    if smooth is not None:
        if not isinstance(smooth, (int, np.integer)) or smooth < 5 or smooth % 2 == 0:
            raise ValueError(f"smooth must be an odd number of samples >= 5, got {smooth!r}")
    if baseline is not None and (not isinstance(baseline, (int, np.integer))
                                 or isinstance(baseline, bool)):
        raise ValueError(f"baseline must be a number of samples (int), got {baseline!r}")
    if hic_window is not None:
        hic_window = float(as_param(hic_window, "hic_window", unit="s"))
    if plausibility not in ("raise", "warn"):
        raise ValueError(f"plausibility must be 'raise' or 'warn', got {plausibility!r}")
    if not isinstance(mc_samples, (int, np.integer)) or isinstance(mc_samples, bool) \
            or mc_samples < 8:
        raise ValueError(f"mc_samples must be an integer >= 8, got {mc_samples!r}")
    t, s = check_trace(t, signal)
    E0 = 0.5 * m * v0 * v0
    if not (m * v0 > 0 and E0 > 0 and math.isfinite(E0) and math.isfinite(m * g)):
        raise ValueError(f"m={m!r} kg and v0={v0!r} m/s are outside the supported range "
                         f"(their momentum and energy must be finite and non-zero)")
    opts = dict(kind=kind, m=m, v0=v0, h0=h0v, g=g, v0_sd=v0_sd, specimen=specimen,
                polarity=polarity, baseline=baseline, offset=offset, noise=noise,
                threshold=threshold, release=release, sigma_ref=sigma_ref, smooth=smooth,
                hic_window=hic_window, mc_samples=int(mc_samples), mc_seed=mc_seed)
    try:
        with np.errstate(over="raise", divide="raise", invalid="raise"):
            a = _analyze(t, s, **opts)
    except (OverflowError, ZeroDivisionError, FloatingPointError) as exc:
        raise ValueError(f"the trace cannot be analysed with m={m!r} kg, v0={v0!r} m/s, "
                         f"g={g!r} m/s^2: "
                         f"the arithmetic leaves the floating-point range ({exc}); check "
                         f"the units (SI: kg, m/s, N or m/s^2, s)") from None
    a.checks = check_plausibility(a)
    a.plausible = not any(c.level == "error" for c in a.checks)
    for c in a.checks:
        a.warnings.append(c.message if c.level == "warning" else f"implausible: {c.message}")
    if not a.plausible and plausibility == "raise":
        raise ImplausibleResultError(a)
    return a


def _analyze(t, s, *, kind, m, v0, h0, g, v0_sd, specimen, polarity, baseline, offset,
             noise, threshold, release, sigma_ref, smooth, hic_window, mc_samples, mc_seed):
    """The body of :func:`analyze_trace` (validated inputs)."""
    # the signal as a force (the contact force plus an offset)
    scale = polarity * (1.0 if kind == "force" else -m)
    y = scale * s
    off = None if offset is None else scale * float(as_param(offset, "offset",
                                                              positive=False))
    nz = None if noise is None else abs(scale) * float(as_param(noise, "noise"))
    d = detect(t, y, baseline=baseline, offset=off, noise=nz, threshold=threshold,
               release=release)
    F_all = y - d.z
    # times from the first sample: the record's clock origin (a LabVIEW time
    # stamp of 3.7e9 s) must not enter any arithmetic
    t0 = float(t[0])
    tr = t - t0
    start, end = edges(tr, F_all, d, threshold)
    ts, te = start.t, end.t
    dt = float(np.median(np.diff(tr)))
    warnings = []
    # the contact grid: edge, interior samples (not within 0.1 dt of an edge), edge
    tg, Fg, inside = contact_grid(tr, F_all, start, end)
    if inside.size < MIN_CONTACT:
        hint = ": sample faster"
        if -np.min(F_all) > d.P:
            hint = (f"; the record's largest excursion is of the opposite sign "
                    f"({-np.min(F_all):.3g} against {d.P:.3g} above the baseline, as a force "
                    f"in N): the sensor's polarity is probably reversed and this 'contact' a "
                    f"lobe of ringing; try polarity={-polarity}")
        raise ValueError(f"only {inside.size} samples inside the contact (t_c ~ "
                         f"{te - ts:.3g} s at a sampling interval of {dt:.3g} s); at least "
                         f"{MIN_CONTACT} are needed{hint}")
    if inside.size < 20:
        warnings.append(f"only {inside.size} samples in the contact: the maxima and the "
                        f"moduli are coarse")
    cfg = dict(specimen=specimen, sigma_ref=sigma_ref, smooth=smooth,
               n_interior=int(inside.size), hic_window=hic_window)
    vals, (ag, vg, xg) = evaluate(tg, Fg, m, v0, g, cfg, warnings, with_hic=True)
    _check_finite_kinematics(
        x_m=vals["max_displacement"], x_c=vals["displacement_at_separation"],
        v_c=vals["velocity_at_separation"], E0=vals["energy_initial"],
        E1=vals["energy_rebound"], W_g=vals["work_gravity"], W_l=vals["work_layer"],
        W_c=vals["work_compression"])
    if not vals["rebound"]:
        warnings.append(f"the impactor still moves into the layer when the force returns "
                        f"to zero (velocity {vals['velocity_at_separation']:.3g} m/s): no "
                        f"rebound")
    if not vals["x_m_found"]:
        warnings.append("the velocity does not change sign during the contact: x_m is the "
                        "displacement at separation")
    level = d.T_off - d.z
    unseen = unseen_edges(tr, F_all, d, level)
    for edge, blind, where in ((start, unseen[0], "starts"), (end, unseen[1], "ends")):
        if edge.kind == "smooth" and blind > 0.5 * dt:
            warnings.append(f"the force {where} more gently than a straight line: about "
                            f"{blind * 1e6:.3g} us ({blind / dt:.2g} samples) of the contact "
                            f"below the release level ({release:g} noise sd) is not seen, so "
                            f"the duration is short and the restitution and x_m slightly "
                            f"biased; fit a model (viscoimpact.identify.fit) to locate the "
                            f"edge")
    unc, budget, sens = propagate(tr, F_all, start, end, d, threshold, vals, m, v0, g,
                                  v0_sd, cfg, mc_samples, mc_seed, MIN_CONTACT)
    # the fit window: 10 % of the duration (>= 3 samples) either side
    tc = te - ts
    pad = max(0.1 * tc, 3 * dt)
    win = np.nonzero((tr >= ts - pad) & (tr <= te + pad))[0]
    lab = LabMetrics.from_values(vals)
    return TraceAnalysis(
        kind=kind, m=m, v0=v0, h0=h0, g=g, t_start=float(ts + t0), t_end=float(te + t0),
        duration=vals["duration"], restitution=vals["restitution"],
        restitution_impulse=vals["restitution_impulse"], rebound=vals["rebound"],
        max_force=vals["max_force"], time_of_max_force=vals["time_of_max_force"],
        max_displacement=vals["max_displacement"],
        time_of_max_displacement=vals["time_of_max_displacement"],
        displacement_at_separation=vals["displacement_at_separation"],
        velocity_at_separation=vals["velocity_at_separation"], impulse=vals["impulse"],
        energy_initial=vals["energy_initial"], energy_rebound=vals["energy_rebound"],
        energy_loss_ratio=vals["energy_loss_ratio"], work_gravity=vals["work_gravity"],
        work_layer=vals["work_layer"], work_compression=vals["work_compression"],
        work_restitution=vals["work_restitution"], energy_residual=vals["energy_residual"],
        E_max=vals["E_max"], time_of_E_max=vals["time_of_E_max"], E_10=vals["E_10"],
        time_of_E_10=vals["time_of_E_10"], sigma_ref=sigma_ref,
        sigma_max=vals["sigma_max"], eps_max=vals["eps_max"],
        baseline=float(d.z / scale), noise_sd=float(d.s / abs(scale)),
        force_noise_sd=float(d.s), threshold=threshold, release=release,
        start_edge=start.kind, end_edge=end.kind, n_baseline=int(d.n_base),
        n_contact=int(inside.size), dt=dt, uncertainty=unc, warnings=warnings,
        t=tg, force=Fg, acceleration=ag, velocity=vg, displacement=xg,
        window_time=tr[win] - ts, window_force=F_all[win], specimen=specimen,
        baseline_force=np.array(F_all[:int(d.n_base)], float),
        v0_sd=v0_sd, polarity=polarity, metrics=lab, uncertainty_budget=budget, v0_sensitivity=sens,
        unseen_start=float(unseen[0]) if start.kind == "smooth" else 0.0,
        unseen_end=float(unseen[1]) if end.kind == "smooth" else 0.0,
        opposite_peak=float(max(0.0, -np.min(F_all))))


def _check_finite_kinematics(**values):
    """OverflowError if a kinematic or energy value overflowed in float
    arithmetic (which, unlike numpy's, does not raise): e.g. g = 1e300 m/s^2."""
    bad = [f"{k} = {float(v)!r}" for k, v in values.items() if not math.isfinite(v)]
    if bad:
        raise OverflowError(", ".join(bad))


def analyze_csv(path, kind=None, m=None, v0=None, h0=None, g=STANDARD_GRAVITY, specimen=None,
                *, time_col=0, signal_col=1, time_unit="s", signal_unit=None, **options):
    """:func:`read_trace_csv` followed by :func:`analyze_trace`.

    ``kind`` defaults to what ``signal_unit`` says; ``signal_unit`` defaults
    to ``"N"`` for a force and ``"m/s^2"`` for an acceleration.  Other keyword
    arguments go to :func:`analyze_trace`.

    Returns
    -------
    TraceAnalysis
    """
    if signal_unit is None:
        signal_unit = "m/s^2" if kind == "acceleration" else "N"
    tr = read_trace_csv(path, time_col, signal_col, time_unit, signal_unit, kind=kind)
    return analyze_trace(tr.t, tr.signal, tr.kind, m, v0=v0, h0=h0, g=g, specimen=specimen,
                         **options)
