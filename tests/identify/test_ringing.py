"""The sensor ringing fitted as a nuisance term (identify.ringing).

The ringing term is held to a numerical integration of the damped sensor mode
it stands for; the fits with it to synthetic traces whose ringing and model are
known (identify.recovery: a damped 2.5--4 kHz mode from the contact start plus
AR(1) noise, the level of real records).  Coverage over many replicates is the
study of benchmarks/study_identification.py (docs/identification.md section 8);
here a seeded slice.
"""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from viscoimpact import _accel, identify
from viscoimpact.identify import recovery
from viscoimpact.identify.ringing import (ZETA_BOUNDS, ringing_bounds, ringing_candidates,
                                          ringing_start, ringing_term)


@pytest.mark.parametrize("a, b, f, zeta", [(3.0, -2.0, 3200.0, 0.05), (0.0, 1.5, 800.0, 0.4),
                                           (-1.0, 0.0, 12e3, 0.002)])
def test_ringing_term_is_the_free_response_of_a_damped_mode(a, b, f, zeta):
    """x'' + 2 zeta w x' + w^2 x = 0 from x(0) = a, x'(0) = -zeta w a + w_d b
    (DOP853, rtol 1e-12), started at the shift; zero before it."""
    w = 2 * math.pi * f
    wd = w * math.sqrt(1 - zeta ** 2)
    shift = 1.3e-4
    t = np.linspace(0.0, 6.0 / f, 400) + 1e-5
    sol = solve_ivp(lambda _, y: [y[1], -2 * zeta * w * y[1] - w * w * y[0]],
                    (0.0, t[-1] - shift), [a, -zeta * w * a + wd * b], method="DOP853",
                    rtol=1e-12, atol=1e-14 * max(abs(a), abs(b)), dense_output=True)
    on = t > shift
    expect = np.where(on, sol.sol(np.clip(t - shift, 0, None))[0], 0.0)
    got = ringing_term(t, shift, a, b, f, zeta)
    assert np.max(np.abs(got - expect)) < 1e-9 * max(abs(a), abs(b))
    assert np.all(got[~on] == 0.0)


def test_the_smooth_start_is_the_free_response_times_a_smoothstep_and_continuous():
    """With ``ramp`` the step is 3x^2 - 2x^3 over the ramp centred on the start (the free
    response held at its start value before it), equal to the free response beyond it,
    and the samples change continuously (Lipschitz) with the start: the least squares
    are smooth in the shift."""
    f, zeta, a, b, dt = 3300.0, 0.05, 2.0, -5.0, 2e-5
    t = np.arange(80) * dt
    shift = 10.3 * dt
    got = ringing_term(t, shift, a, b, f, zeta, ramp=2 * dt)
    free = ringing_term(t, shift, a, b, f, zeta)
    x = np.clip((t - shift + dt) / (2 * dt), 0.0, 1.0)
    held = np.where(t > shift, free, a)
    np.testing.assert_allclose(got, held * x * x * (3 - 2 * x), rtol=0, atol=1e-12)
    assert np.all(got[t <= shift - dt] == 0.0)
    np.testing.assert_array_equal(got[t >= shift + dt], free[t >= shift + dt])
    eps = 1e-3 * dt
    jump = np.max(np.abs(ringing_term(t, shift + eps, a, b, f, zeta, ramp=2 * dt) - got))
    assert jump < 10 * eps / dt * math.hypot(a, b)
    hard = np.max(np.abs(ringing_term(t, 10.0 * dt + eps, a, b, f, zeta)
                         - ringing_term(t, 10.0 * dt - eps, a, b, f, zeta)))
    assert hard > 0.5 * abs(a)                         # the hard step jumps by a


def test_ringing_candidates_are_distinct_minima_of_the_grid_best_first():
    t = np.arange(60) / 50e3
    y = ringing_term(t, 0.0, 2.0, -5.0, 3300.0, 0.05) + ringing_term(t, 0.0, 0.0, 1.0,
                                                                      9000.0, 0.05)
    band = ringing_bounds(1.0e-3, 1 / 50e3)
    cands = ringing_candidates(t, y, 0.0, band, 3)
    assert len(cands) == 3 and cands[0] == ringing_start(t, y, 0.0, band)
    fs = [c[2] for c in cands]
    assert abs(math.log(fs[0] / 3300.0)) < 0.05
    assert all(abs(math.log(p / q)) > 0.15 for i, p in enumerate(fs) for q in fs[:i])


def test_ringing_start_finds_a_clean_mode_on_its_grid():
    f, zeta = 3300.0, 0.05
    t = np.arange(60) / 50e3
    y = ringing_term(t, 0.0, 2.0, -5.0, f, zeta)
    band = ringing_bounds(1.0e-3, 1 / 50e3)
    assert band == pytest.approx((1500.0, 22500.0))
    a, b, f0, z0 = ringing_start(t, y, 0.0, band)
    step = (band[1] / band[0]) ** (1 / 159)          # the grid's frequency ratio
    assert abs(math.log(f0 / f)) <= math.log(step)
    assert z0 in (0.01, 0.03, 0.1, 0.3)
    assert math.hypot(a, b) == pytest.approx(math.hypot(2.0, -5.0), rel=0.3)


def test_ringing_bounds_empty_for_a_contact_of_too_few_samples():
    # a contact of 3 samples cannot hold an oscillation faster than its own shape
    assert ringing_bounds(3 / 50e3, 1 / 50e3) is None


@pytest.mark.parametrize("family", ["hunt-crossley", "standard-solid"])
def test_fit_with_ringing_recovers_the_model_and_the_mode(family):
    """Seed 3001 (as the study): without the ringing term the Hunt-Crossley K is
    off by 50x and n by 18 % and their intervals miss the truth; with it every
    parameter is within its 95 % interval, the frequency within 10 % of the
    mode's 2.5--4 kHz, and the residuals carry less correlation (the ringing
    dominated their lag-1 autocorrelation of ~0.8)."""
    an, truth = recovery.synthetic_analysis(family, "ringing", 3001)
    plain = identify.fit(family, an)
    res = identify.fit(family, an, ringing=True)
    assert res.redchi < 0.25 * plain.redchi
    for k, v in truth.items():
        lo, hi = res.intervals[k]
        assert lo <= v <= hi, (k, v, lo, hi)
    f = res.params["ringing_freq[0]"]
    assert 2.5e3 * 0.9 < f < 4e3 * 1.1
    assert ZETA_BOUNDS[0] < res.params["ringing_zeta[0]"] < 0.2
    assert res.diagnostics["rho1"] < plain.diagnostics["rho1"] - 0.3
    # the noise before the impact keeps its AR(1) of lag-1 0.7 (the residuals' AR model
    # does not: the fit absorbed part of it), and the intervals use it
    base = res.diagnostics["baseline_noise"]
    assert base["order"] >= 1 and abs(base["rho1"] - 0.7) < 0.15
    assert set(res.model_params) == set(truth)
    info = res.diagnostics["ringing"]
    assert info["mode"] == "on" and info["fitted"] and info["delta_aicc_ar"] < -10
    # predict() adds the fitted ringing to the model's force; ringing=False leaves it out
    d = res._data[0]
    with_r, without = res.predict(0), res.predict(0, ringing=False)
    expect = ringing_term(d.t, res.params["shift[0]"],
                          *(res.params[f"{k}[0]"] for k in
                            ("ringing_cos", "ringing_sin", "ringing_freq", "ringing_zeta")),
                          ramp=2 * d.dt)
    np.testing.assert_allclose(with_r - without, expect, atol=1e-12 * np.max(np.abs(d.force)))
    if family == "hunt-crossley":
        assert not all(plain.intervals[k][0] <= v <= plain.intervals[k][1]
                       for k, v in truth.items())


def test_auto_keeps_no_ringing_on_white_noise_and_says_why():
    an, truth = recovery.synthetic_analysis("standard-solid", "white", 3001)
    res = identify.fit("standard-solid", an, ringing="auto")
    info = res.diagnostics["ringing"]
    # the ringing lowers the AICc by 2.9 here (a frequency searched over a band fits
    # white noise too): below the evidence of 10 that "auto" asks for
    assert info["mode"] == "auto" and not info["fitted"]
    assert -10 < min(info["delta_aicc"], info["delta_aicc_ar"]) < 0
    assert "not kept" in info["reason"]
    assert not any(k.startswith("ringing") for k in res.params)


def test_select_with_ringing_fits_it_for_every_family():
    """Seed 3002: the ringing is kept for each candidate, the Kelvin-Voigt model
    stays far behind, and the standard solid's reduced chi-square falls to the
    AR noise's level.  (Which of the standard solid and its nested Maxwell is
    named is the study's measurement, docs/identification.md section 8.)"""
    an, _ = recovery.synthetic_analysis("standard-solid", "ringing", 3002)
    models = ["kelvin-voigt", "maxwell", "standard-solid"]
    plain = identify.select(an, models, linearity=False)
    sel = identify.select(an, models, linearity=False, ringing="auto")
    assert sel.best in ("standard-solid", "maxwell")
    assert next(r for r in sel.ranking if r["model"] == "kelvin-voigt")["delta"] > 10
    assert all(sel.fits[m].diagnostics["ringing"]["fitted"] for m in models)
    assert all(r["ringing"] for r in sel.ranking)
    assert sel.fits["standard-solid"].redchi < 0.25 * plain.fits["standard-solid"].redchi


@pytest.mark.parametrize("bad", ["yes", 1.5, None])
def test_bad_ringing_option_is_a_value_error_naming_it(bad):
    an, _ = recovery.synthetic_analysis("kelvin-voigt", "white", 1, params={"k": 3e5, "b": 20.0})
    with pytest.raises(ValueError, match="ringing must be True, False or 'auto'"):
        identify.fit("kelvin-voigt", an, ringing=bad)


def test_ringing_needs_the_force_fitted():
    an, _ = recovery.synthetic_analysis("kelvin-voigt", "white", 1, params={"k": 3e5, "b": 20.0})
    with pytest.raises(ValueError, match="ringing=True needs the force fitted"):
        identify.fit("kelvin-voigt", an, ringing=True, fit_on="displacement")
    res = identify.fit("kelvin-voigt", an, ringing="auto", fit_on="displacement")
    assert "ringing" not in res.diagnostics


def test_the_ringing_starts_smoothly_at_the_model_start_so_the_shift_is_not_stuck():
    """Hunt-Crossley seed 5001 of the study: with the ringing started by a hard step
    at the moving model start the fit stuck at a shift of exactly -4 samples, n = 3.57
    with a 95 % interval of +-0.05 (truth 3).  With the smooth step the shift is not a
    whole number of samples, and the interval of n is no longer a tenth of a unit wide
    (whether such intervals cover is the study's measurement)."""
    an, truth = recovery.synthetic_analysis("hunt-crossley", "ringing", 5001)
    res = identify.fit("hunt-crossley", an, ringing=True)
    d = res._data[0]
    k = res.params["shift[0]"] / d.dt
    assert abs(k - round(k)) > 1e-3
    lo, hi = res.intervals["n"]
    assert hi - lo > 0.15 and lo < truth["n"] < hi
    # the ringing starts at the model's contact start (not a held one)
    assert res._problem.origins is None
    t = d.t
    s = res.params["shift[0]"]
    with_r = res.predict(0) - res.predict(0, ringing=False)
    assert np.all(with_r[t < s - d.dt] == 0.0) and np.any(with_r[t > s + d.dt] != 0.0)


def test_the_fit_with_ringing_finds_the_lower_minimum():
    """Hunt-Crossley seed 4031 of the study: with the ringing's start held at the fit
    without ringing's model start (8 samples after the start the fit with ringing
    chose) the fit ended at n = 4.11, chi-square 73.3, while the fit with n held at the
    truth 3 reached 43.6.  The fit now is at least as low as that one (its ringing
    starts with the model's contact), and n's interval holds the truth."""
    an, truth = recovery.synthetic_analysis("hunt-crossley", "ringing", 4031)
    res = identify.fit("hunt-crossley", an, ringing=True)
    held = identify.fit("hunt-crossley", an, ringing=True, fixed={"n": 3.0})
    assert res.chisqr <= held.chisqr * (1 + 1e-6)
    assert res.chisqr < 43.6
    lo, hi = res.intervals["n"]
    assert lo < truth["n"] < hi


def test_the_restarts_along_the_principal_axis_lower_the_chi_square(monkeypatch):
    """Hunt-Crossley seed 4086 of the study: from its starts alone the fit ends in a
    minimum where n's interval [2.40, 2.75] misses the truth 3; a restart along the
    principal axis of the covariance finds a lower chi-square, and n's interval holds
    the truth."""
    from viscoimpact.identify import fitting
    an, truth = recovery.synthetic_analysis("hunt-crossley", "ringing", 4086)
    res = identify.fit("hunt-crossley", an, ringing=True)
    monkeypatch.setattr(fitting, "HOPS", ())
    bare = identify.fit("hunt-crossley", an, ringing=True)
    assert res.chisqr < bare.chisqr - 0.01
    lo, hi = res.intervals["n"]
    assert lo < truth["n"] < hi


@pytest.mark.skipif(not _accel.enabled(), reason="135 s on the numpy path (6 s with numba); "
                    "CI's numba pass runs it")
def test_the_profile_follows_the_ridge_of_a_correlated_pair():
    """Hunt-Crossley seed 4020: the profile's refits started off the K-n ridge (the
    correlation 0.999) ended in other minima, and the profile of n closed to
    [4.011, 4.027] around the fit's 4.019 (covariance interval [3.02, 5.02]).  Started
    along the ridge it is of the covariance interval's width.  (The profile is the same
    Python code on both paths; only the model's kernel differs.)"""
    an, truth = recovery.synthetic_analysis("hunt-crossley", "ringing", 4020)
    res = identify.fit("hunt-crossley", an, ringing=True)
    cov = res.conf_interval("covariance")["n"]
    prof = res.conf_interval("profile", timeout=120)["n"]
    assert prof[0] < res.params["n"] < prof[1]
    assert prof[1] - prof[0] > 0.5 * (cov[1] - cov[0])


def test_a_failing_ringing_fit_leaves_the_fit_without_it_under_auto(monkeypatch):
    """A ringing fit that raises (a model that cannot be evaluated there): "auto"
    reports the fit without ringing and why; ringing=True raises it."""
    from viscoimpact.identify import fitting

    def boom(res, specs, origins, run, errors):
        raise RuntimeError("the model cannot be evaluated at the ringing fit's start")
    an, truth = recovery.synthetic_analysis("standard-solid", "ringing", 3001)
    plain = identify.fit("standard-solid", an)
    monkeypatch.setattr(fitting, "_hop", boom)
    res = identify.fit("standard-solid", an, ringing="auto")
    info = res.diagnostics["ringing"]
    assert not info["fitted"] and "its fit failed: the model cannot be evaluated" in \
        info["reason"]
    assert res.params == plain.params and not any(k.startswith("ringing") for k in res.params)
    with pytest.raises(RuntimeError, match="cannot be evaluated"):
        identify.fit("standard-solid", an, ringing=True)


def test_profile_ends_where_the_model_cannot_be_evaluated(monkeypatch):
    """QLV seed 5003 of the study with the ringing fitted: the profile's first step
    in A went to A = 0.85 (from 1e13), where the model cannot be evaluated, and
    the ValueError ended the whole interval computation (480 s on the numpy path,
    so reproduced here on a standard solid whose model 'cannot be evaluated'
    below a k0 inside its covariance interval).  The step is halved and the
    interval ends at the last point that could be evaluated, flagged."""
    from viscoimpact.identify import intervals
    an, _ = recovery.synthetic_analysis("standard-solid", "white", 3001)
    res = identify.fit("standard-solid", an)
    k0 = next(k for k, s in enumerate(res._eng.var) if s.name == "k0")
    lo_cov = res.intervals["k0"][0]
    wall = 0.5 * (math.log(res.params["k0"]) + math.log(lo_cov))
    real = intervals._refit

    def refit(res_, prob, u_start, fixed_k=None, fixed_u=None, *a, **kw):
        if fixed_k == k0 and fixed_u < wall:
            raise ValueError("the model cannot be evaluated at the starting values")
        return real(res_, prob, u_start, fixed_k, fixed_u, *a, **kw)
    monkeypatch.setattr(intervals, "_refit", refit)
    iv = res.conf_interval("profile")
    lo, hi = iv["k0"]
    assert math.exp(wall) <= lo < res.params["k0"] < hi and lo > lo_cov
    assert any("cannot be evaluated beyond the lower end" in f for f in res.flags["k0"])
    for k in ("rho", "tau"):
        assert iv[k][0] < res.params[k] < iv[k][1]
