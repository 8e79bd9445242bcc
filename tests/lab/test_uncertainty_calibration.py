"""Calibration of the standard uncertainties of :func:`~viscoimpact.lab.analysis.analyze_trace`.

The other tests of the analysis (the round trips of ``test_analysis.py``) use ``uncertainty``
only as an upper bound (an error within 3.5 of it), which a sigma that is too
large always passes.  Here the stated sigma of every scalar that the analysis
gives one for -- the six characteristics, the energies, the moduli, every
:class:`~viscoimpact.lab.metrics.LabMetrics` quantity -- must *match* the
observed scatter: over ``N_REP`` seeded noisy replicates of one impact (new
noise, a new position of the impact inside its sampling interval, a new
measurement of ``v0`` drawn with the stated ``v0_sd``) the sample standard
deviation of the results is compared with the root mean square of the stated
sigma, ``0.8 <= stated / observed <= 1.2``.

Why ``N_REP = 400``: the sampling error of a standard deviation estimated
from ``n`` Gaussian values is ``1/sqrt(2 n)``, 3.5 % here, so the +-20 % band
is 5.7 of those; the stated sigma is the root mean square over ``N_SIGMA =
64`` analyses (``MC = 8`` Monte Carlo draws each), whose own sampling error
depends on how much it varies between replicates (2--4 % for most
quantities, 7--11 % for the moduli and the times of the largest force rate,
whose Monte Carlo is of a maximum of a derivative).  Each assertion message
gives the quantity's combined sampling error and the kurtosis of its scatter.
A result farther than ``GROSS`` stated sigma from the median is a gross
error: it is counted (test_no_gross_errors) and left out of the scatter, so
that the two ways of being miscalibrated -- a wrong sigma, a tail the sigma
does not describe -- are reported apart.  The replicate traces are made in one vectorised call (the force of one
:func:`viscoimpact.impact`, sampled at every replicate's times), not by the
code under test.

Cost: each replicate is analysed by ``analyze_trace`` itself; for the
replicates whose stated sigma is not used the uncertainty propagation
(``propagation.propagate`` as the analysis calls it, which does not change
any value) is patched out, which saves 80 % of the time (about 6 s a
scenario).  The scenarios: a Kelvin--Voigt layer, whose force steps at
contact (the start edge's sigma is its sampling resolution dt/sqrt(12),
which the scatter of the times from the start then checks), and two ramp
onsets -- standard solid and Maxwell -- whose edges are the zeros of fitted
ramps (their sigma the noise Monte Carlo's).

Quantities that are miscalibrated today are not loosened: they are strict
``xfail`` with the ratio measured (here, and with 600 replicates while
writing this), so that the suite fails as soon as one of them becomes
calibrated (remove it from ``MISCALIBRATED`` or ``GROSS_ERRORS`` then) and the
lists are the report.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import pytest

import viscoimpact as vi
from viscoimpact.lab import analysis
from viscoimpact.lab.analysis import analyze_trace

M = 0.1
G = vi.STANDARD_GRAVITY
H0 = 0.05
RATE = 50e3
SPEC = vi.Specimen(2.5e-3, 0.5e-3)
N_REP = 400
N_SIGMA = 64
MC = 8
BAND = (0.8, 1.2)
#: a result farther than this many stated sigma from the median is a gross error
#: (a Gaussian scatter has none in 1e8 replicates)
GROSS = 6.0

#: scenario -> (model, kind, noise sd [signal unit], offset, v0_sd [m/s], seed)
SCENARIOS = {
    # a force step at contact (the start edge is a step: its sigma is dt/sqrt(12))
    "kelvin-voigt-force": (vi.KelvinVoigt(2e6, 150.0), "force", 2.0, 15.0, 1e-3, 11),
    # ramp onsets: the force rises from zero at a finite rate at both edges
    "standard-solid-force": (vi.StandardSolid(3e6, 3e5, 3.5e-4), "force", 2.0, 15.0, 1e-3, 12),
    "maxwell-force": (vi.Maxwell(3e6, 1500.0), "force", 2.0, 15.0, 1e-3, 13),
}

#: (scenario, quantity) -> stated/observed measured today (N_REP = 400).
#: Until the edge detector was rewritten (a hinge fit of the edge samples, the
#: baseline samples included: lab/contact.py) this list held the Kelvin--Voigt
#: duration (0.78: the end edge switched to another rule in ~10 % of the
#: replicates) and energy residual (2.6), and the gross errors below held nine
#: quantities timed from a start edge taken as smooth (1 of 400), three more
#: with 5--7 of 400; the ramp onsets (standard solid, Maxwell) were not
#: calibrated at all (their start edge was a mixture of step, smooth and
#: ramp).  The displacement at separation of the Kelvin--Voigt impact (and
#: m g times it, the work of gravity) was then stated 21 % too large: the
#: Monte Carlo noise took the baseline's lag-1 correlation estimate, clipped
#: at 0 but not tested, for white noise (1.19 since a correlation within two
#: standard errors of 0 is taken as 0).  The energy residual of the Maxwell
#: impact (a check of the integration, ~1e-5 of E0) was stated 21 % too small
#: (0.788): it depends on where the samples fall -- the work over a partial
#: edge interval, a cubic integrated by a trapezoid, is off by ~S^2 h^4/(8 m),
#: and a sample within 0.1 dt of an edge is dropped (a jump) -- which no term
#: described (the noise part caught some of the jump, 2x the scatter at a
#: fixed phase).  Measured with the scenario split by source: noise alone
#: 6.4e-6, the impact's place in its sampling interval alone 1.5e-5, v0 alone
#: 4e-9; the sampling-phase term of the integration (propagation._phase_runs)
#: now gives 1.65e-5, the noise part 6.4e-6 at the nominal edges: 1.06 (the
#: standard solid 0.98, Kelvin--Voigt 1.05).
MISCALIBRATED = {}

#: (scenario, quantity) -> gross errors today (of N_REP): none since the
#: hinge fit of the edges (before it: the start edge of the force step taken as
#: "smooth" in ~3 % of the replicates, when a noise sample above the release
#: level preceded the step, and put up to 2 samples early).
GROSS_ERRORS = {}


def _truth_and_traces(name):
    """The replicate traces of one scenario, vectorised: rows of (t, signal),
    the measured v0 of each, and the per-row seeds."""
    model, kind, noise, offset, v0_sd, seed = SCENARIOS[name]
    rng = np.random.default_rng(seed)
    v0 = math.sqrt(2.0 * G * H0)
    res = vi.impact(model, M, v0, g=G)
    tc = float(res.duration)
    pre = 1.5e-3
    n = int(math.ceil((pre + 1.0 / RATE + tc + 2 * tc) * RATE)) + 1
    t = np.arange(n) / RATE
    t_imp = pre + rng.uniform(0.0, 1.0, N_REP) / RATE    # anywhere inside a sample
    tau = t[None, :] - t_imp[:, None]
    F = np.zeros(tau.shape)
    on = tau >= 0
    F[on] = res.force(tau[on])
    sig = F if kind == "force" else G - F / M
    sig = sig + offset + noise * rng.standard_normal(sig.shape)
    v0_meas = v0 + v0_sd * rng.standard_normal(N_REP)
    return t, sig, v0_meas, kind, v0_sd


_CACHE = {}


class Calibration(NamedTuple):
    """One quantity of one scenario."""
    stated: float      #: root mean square of the stated sigma
    observed: float    #: sd of the results within GROSS stated sigma of their median
    gross: int         #: replicates farther than that (gross errors)
    kurtosis: float    #: of those within (3 for Gaussian scatter, 1.8 uniform)
    se: float          #: relative sampling error of stated / observed


def _calibration(name):
    """``{quantity: (stated rms sigma, observed sd)}`` of one scenario (cached)."""
    if name in _CACHE:
        return _CACHE[name]
    t, sig, v0m, kind, v0_sd = _truth_and_traces(name)
    opts = dict(specimen=SPEC, v0_sd=v0_sd, mc_samples=MC)
    stated = {}
    for i in range(N_SIGMA):
        a = analyze_trace(t, sig[i], kind, M, v0=v0m[i], mc_seed=i, **opts)
        for k, u in a.uncertainty.items():
            stated.setdefault(k, []).append(u)
    values = {}
    mp = pytest.MonkeyPatch()

    class _Zero(dict):
        def __missing__(self, key):
            return 0.0
    # the propagation step, where analyze_trace looks it up (the module that
    # holds it has moved once: analysis._propagate -> propagation.propagate)
    step = "propagate" if hasattr(analysis, "propagate") else "_propagate"
    mp.setattr(analysis, step, lambda *a, **k: (_Zero(), {}, _Zero()))
    try:
        for i in range(N_REP):
            a = analyze_trace(t, sig[i], kind, M, v0=v0m[i], **opts)
            for k in stated:
                values.setdefault(k, []).append(a.value(k))
    finally:
        mp.undo()
    out = {}
    for k, u in stated.items():
        x = np.asarray(values[k], float)
        u = np.asarray(u, float)
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(u))):
            out[k] = Calibration(math.nan, math.nan, 0, math.nan, math.nan)   # undefined
            continue
        st = float(np.sqrt(np.mean(u ** 2)))
        far = np.abs(x - np.median(x)) > GROSS * st if st > 0 else np.zeros(x.size, bool)
        core = x[~far]
        sd = float(np.std(core, ddof=1))
        kurt = float(np.mean((core - core.mean()) ** 4) / np.var(core) ** 2) if sd > 0 else 3.0
        # sampling errors: of an sd from n values sqrt((kurtosis - 1)/(4 n)) (1/sqrt(2 n)
        # for Gaussian scatter); of the rms of the stated sigma sd(u^2)/(2 mean(u^2) sqrt(n))
        se_obs = math.sqrt(max(kurt - 1.0, 0.0) / (4.0 * core.size))
        se_st = (float(np.std(u ** 2) / (2.0 * np.mean(u ** 2) * math.sqrt(u.size)))
                 if st > 0 else 0.0)
        out[k] = Calibration(st, sd, int(far.sum()), kurt, math.hypot(se_obs, se_st))
    _CACHE[name] = out
    return out


def _ratio(c):
    return c.stated / c.observed if c.observed > 0 else (1.0 if c.stated == 0 else math.inf)


#: every scalar with an uncertainty (TraceAnalysis fields and LabMetrics), as
#: listed by the analysis of one trace; a new one is calibrated automatically
#: (test_every_uncertain_quantity_is_calibrated) and should be added here.
QUANTITIES = (
    "duration", "restitution", "restitution_impulse", "max_force", "time_of_max_force",
    "max_displacement", "time_of_max_displacement", "displacement_at_separation",
    "velocity_at_separation", "impulse", "energy_initial", "energy_rebound",
    "energy_loss_ratio", "work_gravity", "work_layer", "work_compression", "work_restitution",
    "energy_residual", "E_max", "time_of_E_max", "E_10", "time_of_E_10", "sigma_max",
    "eps_max", "loading_rate_max", "time_of_loading_rate_max", "loading_rate_mean",
    "strain_rate_initial", "strain_rate_mean", "energy_absorbed", "energy_at_max_deflection",
    "energy_returned", "energy_initial_density", "energy_absorbed_density",
    "energy_returned_density", "g_max", "hic", "deflection_at_max_force",
    "energy_to_max_force")
#: defined only when the force falls to half its peak before separation (a
#: puncture, ISO 6603-2): NaN for these rebounds
UNDEFINED_HERE = ("puncture_deflection", "puncture_energy", "puncture_time")


def _params(known):
    out = []
    for name in SCENARIOS:
        for q in QUANTITIES:
            marks = ()
            if (name, q) in known:
                marks = pytest.mark.xfail(strict=True, reason=f"today: {known[name, q]}")
            out.append(pytest.param(name, q, marks=marks, id=f"{name}-{q}"))
    return out


@pytest.mark.parametrize("name,q", _params(MISCALIBRATED))
def test_stated_sigma_matches_the_scatter(name, q):
    """stated / observed in BAND (the observed sd without the gross errors,
    which test_no_gross_errors counts)."""
    c = _calibration(name)[q]
    assert math.isfinite(c.stated) and math.isfinite(c.observed), (q, c)
    r = _ratio(c)
    msg = (f"{q}: stated sigma {c.stated:.4g}, observed scatter {c.observed:.4g} over "
           f"{N_REP - c.gross} replicates: ratio {r:.3f} (sampling error {c.se:.1%}, "
           f"kurtosis {c.kurtosis:.2f})")
    assert BAND[0] <= r <= BAND[1], msg


@pytest.mark.parametrize("name,q", _params(GROSS_ERRORS))
def test_no_gross_errors(name, q):
    """No result farther than GROSS stated sigma from the median of the
    replicates: a scatter that the sigma describes has no such tail."""
    c = _calibration(name)[q]
    assert c.gross == 0, (f"{q}: {c.gross} of {N_REP} replicates farther than {GROSS:g} "
                          f"stated sigma ({c.stated:.4g}) from the median")


@pytest.mark.parametrize("name", list(SCENARIOS))
def test_every_uncertain_quantity_is_calibrated(name):
    """Every key of ``uncertainty`` is one of QUANTITIES (calibrated above) or
    undefined for this impact; a quantity added since is calibrated here."""
    cal = _calibration(name)
    for q in UNDEFINED_HERE:
        assert q in cal and math.isnan(cal[q].stated), q
    new = sorted(set(cal) - set(QUANTITIES) - set(UNDEFINED_HERE))
    bad = {q: (round(_ratio(cal[q]), 3), cal[q].gross) for q in new
           if not BAND[0] <= _ratio(cal[q]) <= BAND[1] or cal[q].gross}
    assert not bad, (f"uncertain quantities not listed in QUANTITIES and miscalibrated "
                     f"(ratio, gross errors): {bad}")
    missing = sorted(set(QUANTITIES) - set(cal))
    assert not missing, f"QUANTITIES the analysis no longer gives an uncertainty for: {missing}"


def test_the_edge_term_is_what_calibrates_the_step_onset():
    """The start edge of the Kelvin--Voigt force step is placed mid-interval;
    its sigma dt/sqrt(12) is most of the sigma of the time of the maximum
    force (measured from the start).  With the impact uniformly inside the
    interval the observed scatter of that time is reproduced, so a resolution
    term that is too large or too small (x 10, x 0.1) fails here even where
    the noise term is right."""
    c = _calibration("kelvin-voigt-force")["time_of_max_force"]
    edge = 1.0 / RATE / math.sqrt(12.0)
    assert edge < c.stated < 2.5 * edge
    assert BAND[0] <= _ratio(c) <= BAND[1] and c.gross == 0
